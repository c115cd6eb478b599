//! Harmonic balance against the RK4 steady state on a stable period-1 orbit, and the spectral
//! convergence of the truncation.

use pendulab::analysis::classify::section_distance;
use pendulab::integrate::{Rk4, Section, Trajectory};
use pendulab::periodic::{floquet_hb, guess_from_simulation, HarmonicBalance, HbConfig, HbOrbit};
use pendulab::{Model, Params};

/// A stable, clearly non-linear period-1 oscillation about the hanging position: the spin
/// modulation forces it through the product of inertia j13 (b(β) = j13 cos β ≠ 0 at β = π).
fn period_one() -> Params {
    Params {
        j11: 1.0,
        j22: 1.0,
        j33: 0.2,
        j12: 0.0,
        j13: 0.4,
        j23: 0.0,
        c: 0.1,
        rho: 0.5,
        d: 0.6,
        eta: 1.0,
        eta_s: 1.0,
        gamma: 0.3,
    }
}

/// RK4 steady state (long transient, fine steps) sampled at `n` points over one period,
/// compared with the series at the same times: the max over the orbit of |Δβ|, |Δv|.
fn max_error_vs_rk4(model: &Model, orbit: &HbOrbit, transient: usize) -> f64 {
    let steps = 2000;
    let rk = Rk4::new(*model, Section::Eta, steps, 0.0);
    let mut traj = Trajectory::new(rk, [std::f64::consts::PI, 0.0]);
    traj.skip_periods(transient).unwrap();
    let tau_start = traj.tau();
    let mut err: f64 = 0.0;
    for k in 0..steps {
        if k % 10 == 0 {
            let hb = orbit.state(traj.tau() - tau_start);
            err = err.max(section_distance(hb, traj.x));
        }
        traj.advance(1).unwrap();
    }
    err
}

fn solve(model: &Model, n: usize, guess: &[f64]) -> HbOrbit {
    let cfg = HbConfig {
        harmonics: n,
        truncation_tol: f64::INFINITY,
        ..HbConfig::default()
    };
    let mut hb = HarmonicBalance::new(cfg).unwrap();
    let mut g = vec![0.0; cfg.unknowns()];
    let k = g.len().min(guess.len());
    g[..k].copy_from_slice(&guess[..k]);
    hb.solve(model, &g).unwrap()
}

#[test]
fn ihb_matches_rk4_steady_state_and_converges_spectrally() {
    let model = Model::new(period_one()).unwrap();
    let (guess, rotation) = guess_from_simulation(
        &model,
        [std::f64::consts::PI, 0.0],
        &HbConfig::default(),
        200,
        400,
    )
    .unwrap();
    assert_eq!(rotation, 0, "the test orbit oscillates");
    let errors: Vec<f64> = [4, 8, 12]
        .iter()
        .map(|&n| {
            let orbit = solve(&model, n, &guess);
            assert!(orbit.residual < 1e-10);
            let f = floquet_hb(&model, &orbit, 1000);
            assert!(f.stability.is_stable(), "N = {n}: {:?}", f.multipliers);
            max_error_vs_rk4(&model, &orbit, 400)
        })
        .collect();
    eprintln!("max |x_HB - x_RK4| for N = 4, 8, 12: {errors:?}");
    assert!(errors[2] < 1e-6, "N = 12 error {}", errors[2]);
    // spectral (geometric) decrease: each 4 more harmonics gain at least a factor 10
    assert!(errors[1] < errors[0] / 10.0, "{errors:?}");
    assert!(errors[2] < errors[1] / 10.0, "{errors:?}");
}

#[test]
fn newton_converges_quadratically_from_a_nearby_guess() {
    let model = Model::new(period_one()).unwrap();
    let (guess, _) = guess_from_simulation(
        &model,
        [std::f64::consts::PI, 0.0],
        &HbConfig::default(),
        200,
        400,
    )
    .unwrap();
    let orbit = solve(&model, 12, &guess);
    // perturb the solution and track ‖R‖ over Newton steps: the analytic Jacobian gives
    // quadratic convergence (a finite-difference or wrong Jacobian would not)
    let mut hb = HarmonicBalance::new(orbit.config).unwrap();
    let mut c = nalgebra::DVector::from_column_slice(&orbit.coeffs);
    c[1] += 1e-3;
    c[4] -= 1e-3;
    let mut norms = Vec::new();
    for _ in 0..3 {
        let (r, j, _) = hb.residual_jacobian(&model, c.as_slice()).unwrap();
        norms.push(r.norm());
        c -= j.lu().solve(&r).unwrap();
    }
    eprintln!("Newton residuals {norms:?}");
    assert!(norms[1] < 10.0 * norms[0] * norms[0], "{norms:?}");
    assert!(norms[2] < 1e-10, "{norms:?}");
}

#[test]
fn analytic_jacobian_matches_finite_differences_with_rotation() {
    // a running period-2 orbit's neighbourhood (rotation term active, all products of the
    // drive present: d ≠ 0, γ ≠ 0, j12, j13, j23 ≠ 0)
    let mut p = period_one();
    p.j12 = 0.1;
    p.j23 = 0.05;
    let model = Model::new(p).unwrap();
    let cfg = HbConfig {
        harmonics: 6,
        subharmonic: 2,
        rotation: 1,
        ..HbConfig::default()
    };
    let mut hb = HarmonicBalance::new(cfg).unwrap();
    let c: Vec<f64> = (0..cfg.unknowns())
        .map(|i| 0.3 * ((i as f64 * 1.7).sin()) / (1.0 + i as f64))
        .collect();
    let (_, jac, _) = hb.residual_jacobian(&model, &c).unwrap();
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for l in 0..cfg.unknowns() {
        let (mut cp, mut cm) = (c.clone(), c.clone());
        cp[l] += h;
        cm[l] -= h;
        let (rp, _) = hb.residual(&model, &cp).unwrap();
        let (rm, _) = hb.residual(&model, &cm).unwrap();
        let fd = (rp - rm) / (2.0 * h);
        for k in 0..cfg.unknowns() {
            worst = worst.max((fd[k] - jac[(k, l)]).abs());
        }
    }
    assert!(
        worst < 1e-7 * jac.amax().max(1.0),
        "max |J - J_fd| = {worst}"
    );
}
