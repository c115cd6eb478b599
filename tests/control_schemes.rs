//! Each control scheme on its bundled preset: without control the motion is chaotic (λ1 > 0),
//! with control it settles on a periodic attractor of the asserted period with λ1 < 0
//! (docs/model.md §5: "a control is judged by what it does").

use pendulab::analysis::controlled_lyapunov;
use pendulab::analysis::lyapunov_spectrum;
use pendulab::control::SchemeKind;
use pendulab::preset::Preset;

fn preset(name: &str, periods: usize) -> Preset {
    let mut p = Preset::bundled(name).unwrap();
    p.run.periods = periods;
    p
}

/// Controlled: period `p`, λ1 < 0 beyond its error bar. Uncontrolled (same preset, scheme
/// none): chaotic, λ1 > 0.
fn check_scheme(name: &str, period: usize) -> f64 {
    let p = preset(name, 800);
    let on = controlled_lyapunov(&p).unwrap();
    assert_eq!(
        on.attractor.period(),
        Some(period),
        "{name}: controlled attractor {:?}",
        on.attractor
    );
    let l = on.lambda1.exponents[0];
    assert!(
        l < 0.0 && l + 2.0 * on.lambda1.error[0] < 0.0,
        "{name}: λ1 = {l}"
    );

    let mut off = p.clone();
    off.control.scheme = SchemeKind::None;
    let free = controlled_lyapunov(&off).unwrap();
    assert_eq!(free.attractor.label(), "chaotic", "{name} without control");
    assert!(
        free.lambda1.exponents[0] > 0.1,
        "{name}: uncontrolled λ1 = {}",
        free.lambda1.exponents[0]
    );
    l
}

#[test]
fn constant_torque_gives_period_8() {
    check_scheme("control-torque", 8);
    // the effort of a constant torque is the torque itself
    let p = preset("control-torque", 100);
    let r = controlled_lyapunov(&p).unwrap();
    assert!((r.effort.rms - 0.69).abs() < 1e-12 && (r.effort.max - 0.69).abs() < 1e-12);
}

#[test]
fn second_periodic_torque_gives_period_2() {
    check_scheme("control-periodic", 2);
    // rms of γ2 sin(3τ) over whole periods of π is γ2/√2
    let p = preset("control-periodic", 100);
    let r = controlled_lyapunov(&p).unwrap();
    assert!(
        (r.effort.rms - 3.0 / 2f64.sqrt()).abs() < 1e-3,
        "rms {}",
        r.effort.rms
    );
    assert!((r.effort.max - 3.0).abs() < 1e-3, "max {}", r.effort.max);
}

#[test]
fn delayed_feedback_gives_period_1() {
    check_scheme("control-delayed", 1);
}

#[test]
fn adaptive_control_gives_period_2() {
    check_scheme("control-adaptive", 2);
}

#[test]
fn sliding_mode_gives_period_2_with_lambda1_minus_lambda() {
    // on the sliding surface e' = −λe: the largest exponent of the controlled flow is −λ, up
    // to the coupling through f − f̂ inside the boundary layer (below one per cent here)
    let l = check_scheme("control-sliding", 2);
    assert!((l + 2.0).abs() < 0.02, "λ1 = {l}, expected −λ = −2");
}

#[test]
fn two_trajectory_without_control_agrees_with_benettin() {
    let mut p = preset("chaos", 2000);
    p.control.scheme = SchemeKind::None;
    let two = controlled_lyapunov(&p).unwrap();
    let (ben, _) =
        lyapunov_spectrum(p.rk4().unwrap(), p.x0, p.run.transient, p.run.periods).unwrap();
    let tol = 2.0 * (two.lambda1.error[0] + ben.error[0]) + 0.01;
    assert!(
        (two.lambda1.exponents[0] - ben.exponents[0]).abs() < tol,
        "two-trajectory {} vs Benettin {}",
        two.lambda1.exponents[0],
        ben.exponents[0]
    );
}

#[test]
fn control_is_off_before_start() {
    // before `start` the controlled run is the uncontrolled one, step for step
    let p = Preset::bundled("control-torque").unwrap();
    let mut on = p.controlled_trajectory().unwrap();
    let mut free = p.trajectory().unwrap();
    // the last whole period that ends before `start` (a stage at τ = start already has u on)
    let before = (p.control.start / on.rk.period).floor() as usize - 1;
    on.skip_periods(before).unwrap();
    free.skip_periods(before).unwrap();
    assert_eq!(on.state(), free.x);
    assert!(!on.is_on());
    on.skip_periods(2).unwrap();
    free.skip_periods(2).unwrap();
    assert!(on.is_on());
    assert_ne!(on.state(), free.x);
}

#[test]
fn benettin_with_the_control_jacobian_agrees_with_two_trajectories() {
    // stateless schemes: the full spectrum from the variational equation of the controlled
    // flow; λ1 + λ2 equals the mean divergence (−c for torques, −c + ⟨∂u/∂v⟩ for sliding) and
    // λ1 agrees with the two-trajectory estimate
    for name in ["control-torque", "control-periodic", "control-sliding"] {
        let p = preset(name, 800);
        let s = pendulab::analysis::controlled_lyapunov_spectrum(&p)
            .unwrap()
            .unwrap();
        let e = &s.estimate;
        let sum = e.exponents[0] + e.exponents[1];
        assert!(
            (sum - s.mean_divergence).abs() < 1e-3 * s.mean_divergence.abs().max(1.0),
            "{name}: λ1 + λ2 = {sum}, mean divergence {}",
            s.mean_divergence
        );
        if name != "control-sliding" {
            assert!((s.mean_divergence + p.params.c).abs() < 1e-12);
        }
        let two = controlled_lyapunov(&p).unwrap();
        let tol = 2.0 * (e.error[0] + two.lambda1.error[0]) + 0.01;
        assert!(
            (e.exponents[0] - two.lambda1.exponents[0]).abs() < tol,
            "{name}: Benettin {} vs two-trajectory {}",
            e.exponents[0],
            two.lambda1.exponents[0]
        );
    }
    let p = preset("control-delayed", 10);
    assert!(pendulab::analysis::controlled_lyapunov_spectrum(&p)
        .unwrap()
        .is_none());
}

#[test]
fn control_scan_rows_match_single_runs_in_order() {
    use pendulab::analysis::control_scan::{control_scan, scan_values};
    let mut base = preset("chaos", 300);
    base.run.transient = 300;
    let values = scan_values(0.1, 0.3, 3).unwrap();
    assert_eq!(values.len(), 3);
    assert!((values[0] - 0.1).abs() < 1e-15 && (values[2] - 0.3).abs() < 1e-15);
    let rows = control_scan(&base, SchemeKind::Torque, "T0", &values).unwrap();
    for (row, &v) in rows.iter().zip(&values) {
        // the scan runs its values in SIMD lanes: a value's row is the same alone or beside
        // others (in order, whatever the batch), and agrees with the scalar controlled run
        let alone = control_scan(&base, SchemeKind::Torque, "T0", &[v]).unwrap();
        assert_eq!(
            row.lambda1, alone[0].lambda1,
            "batched run differs at T0 = {v}"
        );
        assert_eq!(row.classification, alone[0].classification);
        let mut p = base.clone();
        p.control.scheme = SchemeKind::Torque;
        p.control.t0 = v;
        let r = controlled_lyapunov(&p).unwrap();
        assert_eq!(row.value, v);
        assert_eq!(row.classification, r.attractor.label());
        // two estimates of a chaotic λ1 from differently rounded runs spread by more than one
        // run's error bar: three times the two bars (tight on the regular orbits)
        let tol = 3.0 * (row.lambda1_error + r.lambda1.error[0]) + 1e-6;
        assert!(
            (row.lambda1 - r.lambda1.exponents[0]).abs() <= tol,
            "lanes vs scalar at T0 = {v}: {} vs {} ± {}",
            row.lambda1,
            r.lambda1.exponents[0],
            r.lambda1.error[0]
        );
        assert_eq!(row.max_u, v);
    }
    assert!(control_scan(&base, SchemeKind::Torque, "K", &values).is_err());
}

#[test]
fn sliding_scan_rows_match_single_runs_in_order() {
    use pendulab::analysis::control_scan::control_scan;
    // sliding mode runs in SIMD lanes too: the same checks as for the torque, tracking the
    // preset's recorded period-2 orbit with the law on from τ = 30 T
    let mut base = preset("control-sliding", 300);
    base.run.transient = 40;
    base.control.start = 30.0 * std::f64::consts::PI;
    let values = [1.5, 2.0, 3.0];
    let rows = control_scan(&base, SchemeKind::Sliding, "lambda", &values).unwrap();
    assert_eq!(rows.len(), values.len());
    for (row, &v) in rows.iter().zip(&values) {
        let alone = control_scan(&base, SchemeKind::Sliding, "lambda", &[v]).unwrap();
        assert_eq!(
            row.lambda1, alone[0].lambda1,
            "batched run differs at λ = {v}"
        );
        assert_eq!(row.classification, alone[0].classification);
        let mut p = base.clone();
        p.control.lambda = v;
        let r = controlled_lyapunov(&p).unwrap();
        assert_eq!(row.value, v);
        assert_eq!(row.classification, r.attractor.label());
        assert_eq!(r.attractor.period(), Some(2), "λ = {v}: {:?}", r.attractor);
        let tol = 3.0 * (row.lambda1_error + r.lambda1.error[0]) + 1e-6;
        assert!(
            (row.lambda1 - r.lambda1.exponents[0]).abs() <= tol,
            "lanes vs scalar at λ = {v}: {} vs {} ± {}",
            row.lambda1,
            r.lambda1.exponents[0],
            r.lambda1.error[0]
        );
        assert!((row.max_u - r.effort.max).abs() <= 1e-9 * r.effort.max);
        assert!((row.rms_u - r.effort.rms).abs() <= 1e-9 * r.effort.rms);
    }
}
