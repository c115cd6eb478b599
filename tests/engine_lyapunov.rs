//! Lyapunov exponents and classification of every bundled preset, checked against invariants
//! and against independent computations.

use pendulab::analysis::{largest_lyapunov_two_trajectory, lyapunov_spectrum, Attractor};
use pendulab::cli::lyapunov::lyapunov_report;
use pendulab::cli::IntegratorArg;
use pendulab::preset::{bundled_presets, Preset};

/// The bundled presets without a control scheme (the control presets are tested in
/// tests/control_*.rs).
fn uncontrolled_presets() -> Vec<Preset> {
    let all: Vec<Preset> = bundled_presets().unwrap();
    let plain: Vec<Preset> = all.into_iter().filter(|p| !p.control.is_active()).collect();
    assert!(plain.len() >= 6);
    plain
}

#[test]
fn exponents_sum_to_minus_c_for_every_preset() {
    for p in uncontrolled_presets() {
        let (est, _) = lyapunov_spectrum(p.rk4().unwrap(), p.x0, 200, 1000).unwrap();
        let sum = est.exponents[0] + est.exponents[1];
        assert!(
            (sum + p.params.c).abs() < 1e-5,
            "{}: lambda1 + lambda2 = {sum}, expected {}",
            p.name,
            -p.params.c
        );
    }
}

/// The classification each bundled preset promises in its description.
fn expected(name: &str, a: &Attractor, lambda1: f64, err: f64) {
    match name {
        "chaos" | "chaos-two-frequencies" => {
            assert_eq!(*a, Attractor::Chaotic, "{name}");
            assert!(
                lambda1 > 0.02 && err < 0.25 * lambda1,
                "{name}: {lambda1} ± {err}"
            );
        }
        "period-doubling" => {
            let p = a.period().unwrap_or(0);
            assert!(p == 4 || p == 8, "{name}: {a:?}");
            assert!(lambda1 < 0.0, "{name}: {lambda1}");
        }
        "upright-spin" | "period-one" | "heavy-damping" => {
            assert_eq!(a.period(), Some(1), "{name}: {a:?}");
            assert!(lambda1 < 0.0, "{name}: {lambda1}");
        }
        "basins-coexisting" => {
            // five coexisting periodic attractors; this initial state lies in a basin of one
            assert!(a.period().is_some(), "{name}: {a:?}");
            assert!(lambda1 < 0.0, "{name}: {lambda1}");
        }
        other => panic!("no expectation written for preset {other}"),
    }
}

#[test]
fn every_preset_classified_and_confirmed_by_the_adaptive_reference() {
    for p in uncontrolled_presets() {
        let rk4 = lyapunov_report(&p, IntegratorArg::Rk4, false).unwrap();
        let (est, a) = (&rk4.benettin, &rk4.attractor);
        expected(&p.name, a, est.exponents[0], est.error[0]);
        // independent long run with Dormand–Prince (a different trajectory on a chaotic
        // attractor, the same exponents within the error bars)
        let dopri = lyapunov_report(&p, IntegratorArg::Dopri, false).unwrap();
        let reference = &dopri.benettin;
        assert_eq!(dopri.attractor.label(), a.label(), "{}", p.name);
        for i in 0..2 {
            let tol = 2.0 * (est.error[i] + reference.error[i]) + 2e-3;
            assert!(
                (est.exponents[i] - reference.exponents[i]).abs() < tol,
                "{}: lambda{} RK4 {} vs DOPRI {} (tol {tol})",
                p.name,
                i + 1,
                est.exponents[i],
                reference.exponents[i]
            );
        }
    }
}

#[test]
fn benettin_and_two_trajectory_agree_on_chaos() {
    let p = Preset::bundled("chaos").unwrap();
    let (b, _) = lyapunov_spectrum(p.rk4().unwrap(), p.x0, 500, 3000).unwrap();
    let w = largest_lyapunov_two_trajectory(p.rk4().unwrap(), p.x0, 500, 3000).unwrap();
    let diff = (b.exponents[0] - w.exponents[0]).abs();
    assert!(
        diff < b.error[0] + w.error[0],
        "Benettin {} ± {} vs two-trajectory {} ± {}",
        b.exponents[0],
        b.error[0],
        w.exponents[0],
        w.error[0]
    );
    assert!(b.exponents[0] > 0.1);
}

#[test]
fn kaplan_yorke_dimension_of_chaos_is_fractional() {
    let p = Preset::bundled("chaos").unwrap();
    let (b, _) = lyapunov_spectrum(p.rk4().unwrap(), p.x0, 300, 1500).unwrap();
    let d = b.kaplan_yorke_flow();
    assert!(d > 2.0 && d < 3.0, "D_KY = {d}");
    assert!((b.kaplan_yorke_map() - (d - 1.0)).abs() < 1e-12);
}

/// Largest |β| (wrapped) over `periods` section periods, sampled every step.
fn max_excursion_from_upright(p: &Preset, periods: usize) -> f64 {
    let mut traj = p.trajectory().unwrap();
    let mut m = 0.0f64;
    for _ in 0..periods * p.run.steps_per_period {
        traj.advance(1).unwrap();
        m = m.max(pendulab::model::wrap_angle(traj.x[0]).abs());
    }
    m
}

#[test]
fn upright_spin_is_stable_above_critical_spin_and_not_below() {
    let p = Preset::bundled("upright-spin").unwrap();
    let a = p.params.a();
    assert!(p.params.j23 == 0.0 && -a * p.params.rho.powi(2) > 1.0);
    let rho_star = 1.0 / (-a).sqrt();
    let mut small = p.clone();
    small.x0 = [0.05, 0.0];
    let mut above = small.clone();
    above.params.rho = 1.05 * rho_star;
    let mut below = small.clone();
    below.params.rho = 0.95 * rho_star;
    for q in [&small, &above] {
        let m = max_excursion_from_upright(q, 200);
        assert!(m <= 0.05 + 1e-9, "rho = {}: excursion {m}", q.params.rho);
    }
    let m = max_excursion_from_upright(&below, 200);
    assert!(
        m > 1.0,
        "rho = {} below rho*: excursion only {m}",
        below.params.rho
    );
}

#[test]
fn two_trajectory_keeps_precision_on_a_long_rotation() {
    // period-doubling is a rotation: β grows by 2π a period, to ~2·10⁴ over the run
    let p = Preset::bundled("period-doubling").unwrap();
    let (b, pts) = lyapunov_spectrum(p.rk4().unwrap(), p.x0, 500, 3000).unwrap();
    assert!(pts.last().unwrap()[0].abs() > 1e4);
    let w = largest_lyapunov_two_trajectory(p.rk4().unwrap(), p.x0, 500, 3000).unwrap();
    assert!(
        (b.exponents[0] - w.exponents[0]).abs() < 2e-4,
        "Benettin {} vs two-trajectory {}",
        b.exponents[0],
        w.exponents[0]
    );
}
