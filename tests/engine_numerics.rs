//! Numerical properties of the core engine that can fail: RK4's order, the Jacobian, the
//! conservation of the Jacobi integral, the adaptive reference's dense output.

use pendulab::integrate::{dopri5, state_rhs, DopriOptions, Rk4, Section, Trajectory};
use pendulab::model::{Drive, Model};
use pendulab::preset::Preset;

fn tight() -> DopriOptions {
    DopriOptions {
        rtol: 1e-13,
        atol: 1e-15,
        ..Default::default()
    }
}

/// Global error of RK4 at τ = 4 Ts against the adaptive reference, for n steps per period.
fn rk4_error(p: &Preset, n: usize) -> f64 {
    let model = p.model().unwrap();
    let rk = Rk4::new(model, Section::Eta, n, 0.0);
    let periods = 4;
    let mut traj = Trajectory::new(rk.clone(), p.x0);
    traj.skip_periods(periods).unwrap();
    let reference = dopri5(
        state_rhs(&model),
        0.0,
        p.x0,
        periods as f64 * rk.period,
        &tight(),
        |_| {},
    )
    .unwrap();
    (traj.x[0] - reference[0]).hypot(traj.x[1] - reference[1])
}

#[test]
fn rk4_global_error_is_fourth_order() {
    // all terms of the model active
    let p = Preset::bundled("period-one").unwrap();
    let mut p = p;
    p.params.gamma = 1.5;
    p.x0 = [2.0, 0.5];
    let errors: Vec<f64> = [25, 50, 100].iter().map(|&n| rk4_error(&p, n)).collect();
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (13.0..19.0).contains(&ratio),
            "error ratio on halving h = {ratio} (errors {errors:?}), expected ≈ 16"
        );
    }
}

#[test]
fn jacobian_matches_central_differences() {
    let p = Preset::bundled("period-one").unwrap();
    let model = p.model().unwrap();
    let h = 1e-5;
    for i in 0..200 {
        let tau = 0.37 * i as f64;
        let beta = -4.0 + 0.041 * i as f64;
        let v = 1.3 * (i as f64).sin();
        let fd_beta = (model.f(tau, beta + h, v) - model.f(tau, beta - h, v)) / (2.0 * h);
        let fd_v = (model.f(tau, beta, v + h) - model.f(tau, beta, v - h)) / (2.0 * h);
        let j = model.jacobian(tau, beta);
        assert!(
            (j[1][0] - fd_beta).abs() < 1e-6,
            "df/dbeta at tau={tau} beta={beta}: {} vs {fd_beta}",
            j[1][0]
        );
        assert!((j[1][1] - fd_v).abs() < 1e-6);
        assert_eq!(j[0], [0.0, 1.0]);
    }
}

/// Largest |V(τ) − V(0)| over τ ∈ [0, 1000] for the undamped, unforced system.
fn jacobi_drift(steps_per_period: usize) -> f64 {
    let mut p = Preset::bundled("period-one").unwrap();
    p.params.c = 0.0;
    p.params.gamma = 0.0;
    p.params.d = 0.0;
    p.params.j23 = 0.0; // so the hanging equilibrium is exactly beta = pi
    p.params.eta = 2.0; // Ts = pi, h = pi / steps_per_period
    p.params.eta_s = 2.0;
    p.x0 = [std::f64::consts::PI - 1.5, 0.0];
    let model = p.model().unwrap();
    let rk = Rk4::new(model, Section::Eta, steps_per_period, 0.0);
    let steps = (1000.0 / rk.h).round() as usize;
    let mut traj = Trajectory::new(rk, p.x0);
    let v0 = model.jacobi_integral(p.x0[0], p.x0[1]);
    let mut drift = 0.0f64;
    for _ in 0..steps {
        traj.advance(1).unwrap();
        drift = drift.max((model.jacobi_integral(traj.x[0], traj.x[1]) - v0).abs());
    }
    drift
}

#[test]
fn jacobi_integral_is_conserved_undamped_unforced() {
    let coarse = jacobi_drift(200);
    let fine = jacobi_drift(400);
    assert!(
        coarse < 1e-7,
        "drift {coarse} over tau = 1000 at h = pi/200"
    );
    let ratio = coarse / fine;
    assert!(
        (24.0..40.0).contains(&ratio),
        "drift ratio {ratio} on halving h ({coarse:e} -> {fine:e}), expected ≈ 32"
    );
}

#[test]
fn tabulated_drive_equals_direct_evaluation() {
    // the table path (eta_s = eta) and the direct path (eta_s irrational) share Model::drive
    let p = Preset::bundled("period-one").unwrap();
    let model = p.model().unwrap();
    let rk = Rk4::new(model, Section::Eta, 64, 0.3);
    for k in [0u64, 1, 63, 64, 1000, 12345] {
        let d = rk.drives(k);
        let t = rk.tau(k);
        let direct: [Drive; 3] = [
            model.drive(t),
            model.drive(t + 0.5 * rk.h),
            model.drive(t + rk.h),
        ];
        for (a, b) in d.iter().zip(&direct) {
            assert!(
                (a.g - b.g).abs() < 1e-9 && (a.m - b.m).abs() < 1e-9 && (a.z - b.z).abs() < 1e-9
            );
        }
    }
}

#[test]
fn two_frequency_section_uses_its_own_period() {
    let p = Preset::bundled("chaos-two-frequencies").unwrap();
    let rk = p.rk4().unwrap();
    assert!((rk.period - std::f64::consts::TAU / p.params.eta_s).abs() < 1e-15);
    let m = Model::new(p.params).unwrap();
    // the drive is 2π/η_s periodic: f at τ and τ + Ts agree
    for i in 0..20 {
        let t = 0.77 * i as f64;
        assert!((m.f(t, 1.0, 0.3) - m.f(t + rk.period, 1.0, 0.3)).abs() < 1e-12);
    }
}
