//! The stateless control laws in SIMD lanes against the scalar controlled trajectory, lane by
//! lane: states to rounding on regular orbits and over the first periods of chaotic ones, the
//! per-period effort, the switch-on at `start`; and a control scan on the lanes against the
//! scalar two-trajectory λ1 of each value (classification, λ1 within its error bar, effort).
//! Sliding mode likewise: the recorded-orbit and sinusoid targets, wrapped and raw
//! differences, several boundary layers, a controller model off by different amounts; states
//! and per-period effort to rounding while the law tracks (a contracting flow keeps the
//! rounding from growing).

use pendulab::analysis::control_scan::{lane_law, scan_batch, SCAN_BATCH};
use pendulab::analysis::controlled_lyapunov;
use pendulab::control::{EffortMeter, EFFORT_WINDOW};
use pendulab::integrate::controlled_ensemble::{ControlledEnsemble, LaneLaw};
use pendulab::integrate::ensemble::Kernel;
use pendulab::preset::Preset;

/// Presets of `name` with `key` set to each value.
fn presets(name: &str, key: &str, values: &[f64]) -> Vec<Preset> {
    values
        .iter()
        .map(|v| {
            let mut p = Preset::bundled(name).unwrap();
            p.set(key, &v.to_string()).unwrap();
            p
        })
        .collect()
}

/// Largest deviation of lane states and of the per-period effort from the scalar controlled
/// trajectories over `periods` periods, on every kernel this CPU runs.
fn deviation(ps: &[Preset], periods: usize) -> (f64, f64) {
    for p in ps {
        p.controlled_trajectory().expect("a valid controlled run");
    }
    let law = lane_law(ps).expect("a law that runs in lanes");
    let models: Vec<_> = ps.iter().map(|p| p.model().unwrap()).collect();
    let x0: Vec<_> = ps.iter().map(|p| p.x0).collect();
    let run = ps[0].run;
    let (mut dx, mut du) = (0.0f64, 0.0f64);
    for kernel in Kernel::ALL.into_iter().filter(|k| k.is_available()) {
        let mut e = ControlledEnsemble::new(
            &models,
            &x0,
            &law,
            run.section,
            run.steps_per_period,
            run.tau0,
        )
        .unwrap()
        .with_kernel(kernel)
        .unwrap();
        let mut scalar: Vec<_> = ps
            .iter()
            .map(|p| p.controlled_trajectory().unwrap())
            .collect();
        let mut meters = vec![EffortMeter::new(EFFORT_WINDOW); ps.len()];
        for _ in 0..periods {
            e.advance_period();
            for (i, t) in scalar.iter_mut().enumerate() {
                let x = t.advance_period().unwrap();
                let y = e.state(i);
                e.status(i).unwrap();
                dx = dx.max((x[0] - y[0]).abs()).max((x[1] - y[1]).abs());
                meters[i].record_period(e.period_effort(i));
                let (a, b) = (t.effort(), meters[i].effort());
                du = du.max((a.rms - b.rms).abs()).max((a.max - b.max).abs());
                assert_eq!(a.periods, b.periods, "lane {i}: periods of effort");
            }
        }
    }
    (dx, du)
}

#[test]
fn constant_and_periodic_torque_lanes_match_the_scalar_law_on_regular_orbits() {
    // the period-one preset with a weak torque stays on a regular orbit: rounding-level
    // agreement over the whole run; one lane switches the law on mid-period (start = 7.3)
    for (key, values) in [
        ("control.T0", vec![0.0, 0.05, 0.1, -0.1, 0.2]),
        ("control.gamma2", vec![0.0, 0.1, 0.2, 0.3]),
    ] {
        let scheme = if key == "control.T0" {
            "torque"
        } else {
            "periodic"
        };
        let mut ps = presets("period-one", key, &values);
        for (i, p) in ps.iter_mut().enumerate() {
            p.set("control.scheme", scheme).unwrap();
            p.set("control.start", if i == 1 { "7.3" } else { "0" })
                .unwrap();
            if scheme == "periodic" {
                p.set("control.Omega", "1.3").unwrap();
            }
        }
        let (dx, du) = deviation(&ps, 150);
        assert!(dx < 1e-9 && du < 1e-9, "{key}: state {dx:e}, effort {du:e}");
    }
}

#[test]
fn lanes_follow_chaotic_controlled_runs_for_the_first_periods() {
    // the control presets start chaotic; the law switches on at τ = 100 T, beyond these periods,
    // so move it to τ = 5.5 T: both sides of the switch within the 12 periods compared
    let mut ps = presets("control-periodic", "control.gamma2", &[2.0, 3.0, 4.0]);
    ps.extend(presets("control-torque", "control.T0", &[0.3, 0.69]));
    for p in &mut ps {
        let start = (5.5 * std::f64::consts::PI).to_string();
        p.set("control.start", &start).unwrap();
    }
    let (periodic, torque) = ps.split_at(3);
    for group in [periodic, torque] {
        let (dx, du) = deviation(group, 12);
        assert!(dx < 1e-7 && du < 1e-7, "state {dx:e}, effort {du:e}");
    }
}

/// The presets' own run (500 periods of transient, 2000 averaged): long enough for the error
/// bar of a chaotic λ1 to mean something.
fn short(ps: Vec<Preset>) -> Vec<Preset> {
    ps
}

#[test]
fn a_scan_on_the_lanes_agrees_with_the_scalar_two_trajectory_exponent() {
    let cases = [
        short(presets(
            "control-periodic",
            "control.gamma2",
            &[1.0, 2.0, 3.0, 4.0, 5.0],
        )),
        short(presets("control-torque", "control.T0", &[0.0, 0.4, 0.69])),
    ];
    for ps in cases {
        assert!(ps.len() <= SCAN_BATCH);
        let values: Vec<f64> = (0..ps.len()).map(|i| i as f64).collect();
        let rows = scan_batch(&ps, &values).unwrap();
        for (p, row) in ps.iter().zip(&rows) {
            let r = controlled_lyapunov(p).unwrap();
            let (l, e) = (r.lambda1.exponents[0], r.lambda1.error[0]);
            let what = format!("{} = {:?}", row.value, row);
            if r.attractor.period().is_some() {
                // a regular orbit (reached after a chaotic transient, which the lanes' rounding
                // changes): the same orbit, λ1 within the error bars
                assert_eq!(r.attractor.label(), row.classification, "{what}");
                let bar = e + row.lambda1_error;
                assert!(
                    (l - row.lambda1).abs() <= bar,
                    "{what}: scalar λ1 {l} ± {e}"
                );
                assert!((r.effort.rms - row.rms_u).abs() < 1e-9, "{what}");
                assert!((r.effort.max - row.max_u).abs() < 1e-9, "{what}");
            } else {
                // chaos: the lanes' rounding makes a second, independent sample of the
                // attractor; the engine's bar (the last quarter's spread of the running value)
                // understates the spread of such samples over 2000 periods about threefold
                let bar = (3.0 * (e + row.lambda1_error)).max(0.1 * l.abs());
                assert_eq!(row.classification, "chaotic", "{what}");
                assert!((l - row.lambda1).abs() <= bar, "{what}: scalar {l} ± {e}");
                assert!(
                    (r.effort.rms - row.rms_u).abs() <= 0.05 * r.effort.rms,
                    "{what}"
                );
            }
        }
    }
}

#[test]
fn a_lane_law_needs_one_value_per_trajectory() {
    let p = Preset::bundled("control-torque").unwrap();
    let m = p.model().unwrap();
    let law = LaneLaw::Constant {
        t0: vec![0.1; 2],
        start: vec![0.0; 3],
    };
    let r = ControlledEnsemble::new(&[m; 3], &[p.x0; 3], &law, p.run.section, 100, 0.0);
    assert!(r.is_err());
}

/// The sliding preset with the control on from τ = 5.5 T and each lane's own settings.
fn sliding_presets(settings: &[&[(&str, &str)]]) -> Vec<Preset> {
    settings
        .iter()
        .map(|kv| {
            let mut p = Preset::bundled("control-sliding").unwrap();
            p.set("control.start", &(5.5 * std::f64::consts::PI).to_string())
                .unwrap();
            for (k, v) in kv.iter() {
                p.set(k, v).unwrap();
            }
            p
        })
        .collect()
}

#[test]
fn sliding_lanes_match_the_scalar_law_lane_by_lane() {
    // the preset's recorded period-2 orbit with several slopes, layers and model errors, a
    // sinusoid target, the raw difference; the chaotic start is 5 periods short
    let ps = sliding_presets(&[
        &[],
        &[("control.lambda", "1.0")],
        &[("control.lambda", "3.5"), ("control.phi", "0.2")],
        &[("control.model_error", "0.0")],
        &[("control.model_error", "-0.2"), ("control.eta", "1.0")],
    ]);
    let (dx, du) = deviation(&ps, 40);
    assert!(
        dx < 1e-10 && du < 1e-10,
        "orbit target: state {dx:e}, effort {du:e}"
    );
    let sinusoid: &[(&str, &str)] = &[
        ("control.target", "sinusoid"),
        ("control.amplitude", "0.8"),
        ("control.phase", "0.3"),
        ("control.offset", "0.1"),
    ];
    let mut ps = sliding_presets(&[sinusoid, sinusoid]);
    ps[1].set("control.amplitude", "1.5").unwrap();
    let (dx, du) = deviation(&ps, 40);
    assert!(
        dx < 1e-10 && du < 1e-10,
        "sinusoid target: state {dx:e}, effort {du:e}"
    );
    let raw_difference: &[(&str, &str)] = &[("control.difference", "raw")];
    let mut raw = sliding_presets(&[raw_difference, raw_difference]);
    raw[1].set("control.lambda", "2.5").unwrap();
    let (dx, du) = deviation(&raw, 40);
    assert!(
        dx < 1e-10 && du < 1e-10,
        "raw difference: state {dx:e}, effort {du:e}"
    );
}

#[test]
fn a_sliding_scan_batch_agrees_with_the_scalar_two_trajectory_exponent() {
    let mut ps = sliding_presets(&[
        &[("control.lambda", "1.0")],
        &[("control.lambda", "2.0")],
        &[("control.lambda", "3.0"), ("control.phi", "0.0")],
    ]);
    for p in &mut ps {
        p.run.transient = 20;
        p.run.periods = 200;
    }
    assert!(ps.len() <= SCAN_BATCH);
    let values: Vec<f64> = (0..ps.len()).map(|i| i as f64).collect();
    let rows = scan_batch(&ps, &values).unwrap();
    for (p, row) in ps.iter().zip(&rows) {
        let r = controlled_lyapunov(p).unwrap();
        let (l, e) = (r.lambda1.exponents[0], r.lambda1.error[0]);
        let what = format!("{row:?}: scalar λ1 {l} ± {e}");
        assert_eq!(r.attractor.label(), row.classification, "{what}");
        // two estimates from differently rounded runs: within three times the two bars
        assert!(
            (l - row.lambda1).abs() <= 3.0 * (e + row.lambda1_error) + 1e-6,
            "{what}"
        );
        // on a regular orbit the effort agrees to rounding; on chaos (and under sgn switching,
        // which chatters) the lanes' run is a second sample of the same motion
        let tol = if r.attractor.period().is_some() && p.control.phi > 0.0 {
            1e-9
        } else {
            0.05
        };
        assert!(
            (r.effort.rms - row.rms_u).abs() <= tol * r.effort.rms,
            "{what}"
        );
        assert!(
            (r.effort.max - row.max_u).abs() <= tol * r.effort.max,
            "{what}"
        );
    }
}
