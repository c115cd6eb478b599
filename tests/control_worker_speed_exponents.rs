//! The dashboard's controlled worker steps the state and its tangent frame once per step and
//! orthonormalises the frame only as often as the law needs (a section period for constant
//! and periodic torque, every few steps in a sliding boundary layer). These checks hold its
//! exponents to independent estimates of the same controlled run: Benettin's method with a QR
//! after every step (the reference the interval must not move), two nearby trajectories (a
//! different method), and for the delay system the leading exponents of a larger frame.

use pendulab::analysis::delay_lyapunov::DelaySpectrum;
use pendulab::analysis::{Benettin, ControlledTwoTrajectory, LyapunovEstimate, TWO_TRAJECTORY_D0};
use pendulab::control::ControlledTrajectory;
use pendulab::preset::Preset;
use pendulab::tui::worker::{Worker, WorkerConfig};

/// The preset with `sets` applied.
fn preset(name: &str, sets: &[&str]) -> Preset {
    let mut p = Preset::load(name).unwrap();
    p.apply_overrides(sets).unwrap();
    p
}

/// The worker's estimate after `settle` settling periods and `periods` accumulated ones.
fn worker_estimate(p: &Preset, settle: usize, periods: usize) -> LyapunovEstimate {
    let config = WorkerConfig {
        settle_periods: settle,
        spectrum_every_periods: Some(1_000_000),
        ..WorkerConfig::default()
    };
    let mut w = Worker::new(p.clone(), config).unwrap();
    assert_eq!(w.step_periods(settle + periods), settle + periods);
    w.take_snapshot().estimate.expect("an estimate")
}

/// The preset's controlled run past `settle` periods.
fn settled(p: &Preset, settle: usize) -> ControlledTrajectory {
    let mut t = p.controlled_trajectory().unwrap();
    t.skip_periods(settle).unwrap();
    t
}

#[test]
fn stateless_laws_match_a_qr_every_step_and_two_trajectories() {
    let (settle, periods) = (20, 400);
    for (name, every) in [
        ("control-torque", 200),
        ("control-periodic", 200),
        ("control-sliding", 0),
    ] {
        let p = preset(name, &["control.start=0"]);
        let traj = settled(&p, settle);
        let interval = traj.qr_interval();
        if every > 0 {
            // no gradient: a QR per section period, as without control
            assert_eq!(interval, every, "{name}");
        } else {
            // the boundary layer contracts at (F + η)/Φ = 20: several QRs a period
            assert!(interval > 1 && interval < 200, "{name}: {interval}");
        }
        let fast = worker_estimate(&p, settle, periods);
        let mut reference = Benettin::with_reorth(traj.clone(), 1);
        for _ in 0..periods {
            reference.advance_period().unwrap();
        }
        let r = reference.estimate();
        assert_eq!(fast.periods, periods, "{name}");
        for i in 0..2 {
            // equal in exact arithmetic (the ln r_ii telescope to each period's end): only
            // round-off may differ
            let d = (fast.exponents[i] - r.exponents[i]).abs();
            assert!(d < 1e-9, "{name}: λ{} {fast:?} vs {r:?}", i + 1);
        }
        // a different method on the same run: λ1 from two trajectories
        let mut two = ControlledTwoTrajectory::new(traj, TWO_TRAJECTORY_D0);
        for _ in 0..periods {
            two.advance_period().unwrap();
        }
        let t = two.estimate();
        let bar = fast.error[0] + t.error[0] + 2e-3;
        assert!(
            (fast.exponents[0] - t.exponents[0]).abs() < bar,
            "{name}: λ1 {fast:?} vs two trajectories {t:?}"
        );
        assert!(
            fast.exponents[0] < 0.0,
            "{name}: controlled onto an orbit, {fast:?}"
        );
    }
}

#[test]
fn the_delay_system_leading_exponents_do_not_depend_on_the_passes() {
    // the tangent functions are stepped with the state in passes of up to four; the leading
    // exponents of a frame do not depend on the vectors after them (Gram–Schmidt in order),
    // so frames of 1 to 6 functions (one pass, or a pass of four and one of one or two) agree
    let p = preset("control-delayed", &["control.start=0"]);
    let traj = settled(&p, 5);
    let periods = 60;
    let run = |k: usize| {
        let mut s = DelaySpectrum::start(traj.clone(), k).unwrap();
        for _ in 0..periods {
            s.advance_period().unwrap();
        }
        s.estimate().exponents
    };
    let all = run(6);
    for k in 1..=5 {
        let e = run(k);
        for (i, (a, b)) in e.iter().zip(&all).enumerate() {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                "k = {k}: λ{} {a} vs {b}",
                i + 1
            );
        }
    }
}

#[test]
fn the_dashboard_delay_exponent_matches_two_trajectories() {
    // Benettin on the discretised history (the dashboard's λ1) against the separation of two
    // runs over the whole history segment, renormalised once a period
    let p = preset("control-delayed", &["control.start=0"]);
    let (settle, periods) = (20, 400);
    let fast = worker_estimate(&p, settle, periods);
    let mut two = ControlledTwoTrajectory::new(settled(&p, settle), TWO_TRAJECTORY_D0);
    for _ in 0..periods {
        two.advance_period().unwrap();
    }
    let t = two.estimate();
    // the dashboard starts its frame once the history holds one delay: a period or two later
    assert!(fast.periods + 3 >= periods, "{fast:?}");
    let bar = fast.error[0] + t.error[0] + 2e-3;
    assert!(
        (fast.exponents[0] - t.exponents[0]).abs() < bar,
        "λ1 {fast:?} vs two trajectories {t:?}"
    );
    assert!(fast.exponents[1] <= fast.exponents[0]);
}

#[test]
fn adaptive_pairs_step_as_single_runs_and_agree_with_benettin() {
    // the dashboard's two adaptive runs take their steps in one pass: each run's states are
    // those it takes alone
    let p = preset("control-adaptive", &["control.start=0"]);
    let traj = settled(&p, 20);
    let mut a = traj.clone();
    let mut b = traj.clone();
    b.displace([1e-6, 1e-6]);
    let (mut a1, mut b1) = (a.clone(), b.clone());
    for _ in 0..30 {
        let x = a
            .advance_pair_period_sampled(&mut b, Some(10), |_, _| {})
            .unwrap();
        assert_eq!(x, a1.advance_period().unwrap());
        assert_eq!(b.state(), b1.advance_period().unwrap());
        assert_eq!((a.mu(), b.mu()), (a1.mu(), b1.mu()));
    }
    assert_eq!(a.effort(), a1.effort());
    // λ1 from two trajectories (the dashboard) against Benettin on the frame of (β, v, μ)
    let periods = 400;
    let fast = worker_estimate(&p, 20, periods);
    let mut s = pendulab::analysis::delay_lyapunov::AdaptiveSpectrum::start(traj, 3).unwrap();
    for _ in 0..periods {
        s.advance_period().unwrap();
    }
    let r = s.estimate();
    let bar = fast.error[0] + r.error[0] + 2e-3;
    assert!(
        (fast.exponents[0] - r.exponents[0]).abs() < bar,
        "λ1 {fast:?} vs Benettin {r:?}"
    );
}
