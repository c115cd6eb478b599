//! Melnikov's method (paper §5, docs/model.md §4) against independent results: the closed-form
//! upright separatrix and its A, the parametrically excited simple pendulum (k = 0), the action
//! ∫|v| dβ by quadrature, and the energy change of a trajectory of the full perturbed model
//! (engine right-hand side, adaptive integrator) along the orbit.

use pendulab::analytic::melnikov::{
    action_integral, homoclinic_orbits, melnikov_function, melnikov_integrals, pendulum_b,
    pendulum_ratio, threshold_curves, upright_a, upright_separatrix, upright_separatrix_arccos,
    Orbit, OrbitKind,
};
use pendulab::analytic::Unperturbed;
use pendulab::integrate::{dopri5, state_rhs, DopriOptions};
use pendulab::model::{Model, Params};
use pendulab::Error;

fn params(j22: f64, j33: f64, j23: f64, rho: f64) -> Params {
    Params {
        j11: 1.0,
        j22,
        j33,
        j12: 0.0,
        j13: 0.0,
        j23,
        c: 0.0,
        rho,
        d: 0.0,
        eta: 1.0,
        eta_s: 1.0,
        gamma: 0.0,
    }
}

/// Parameters with k = aρ² (j22 = 1, j33 = 1 − a, |a| ≤ 0.5 so the inertia stays valid).
fn with_k(k: f64) -> Params {
    let rho: f64 = if k.abs() < 0.5 {
        1.0
    } else {
        (2.0 * k.abs()).sqrt()
    };
    params(1.0, 1.0 - k / (rho * rho), 0.0, rho)
}

fn orbits(p: &Params, dtau: f64) -> Vec<Orbit> {
    homoclinic_orbits(&Unperturbed::from_params(p).unwrap(), dtau).unwrap()
}

fn upright_orbit(os: &[Orbit]) -> &Orbit {
    os.iter()
        .find(|o| o.kind == OrbitKind::Homoclinic && o.from.abs() < 1e-12)
        .expect("the upright saddle's rotation orbit")
}

#[test]
fn numerical_separatrix_matches_the_closed_form() {
    for k in [-0.6, 0.2, 2.5] {
        let os = orbits(&with_k(k), 0.01);
        let o = upright_orbit(&os);
        assert!(o.junction_mismatch < 1e-10, "{}", o.junction_mismatch);
        let mut worst: f64 = 0.0;
        for i in 0..o.v.len() {
            let t = o.tau(i);
            if t.abs() > 12.0 {
                continue;
            }
            let (b, v) = upright_separatrix(k, t);
            worst = worst.max((o.beta[i] - b).abs()).max((o.v[i] - v).abs());
            // the arccos form of the same separatrix is the same curve
            assert!(
                (upright_separatrix_arccos(k, t) - b).abs() < 1e-7,
                "k={k} τ={t}"
            );
        }
        assert!(
            worst < 1e-8,
            "k = {k}: |numerical − closed form| = {worst:e}"
        );
    }
}

#[test]
fn a_matches_the_closed_form_and_the_action_quadrature() {
    for k in [-0.9, -0.3, 0.0, 0.2, 1.0, 3.2] {
        let os = orbits(&with_k(k), 0.01);
        let a = melnikov_integrals(upright_orbit(&os), 1.0).a;
        let exact = upright_a(k);
        assert!(
            (a - exact).abs() < 1e-9 * exact,
            "k = {k}: A = {a}, closed form {exact}"
        );
        if k > 0.0 {
            // the artanh form 4λ + 4 artanh(√k/λ)/√k is the same number
            let lam = (1.0 + k).sqrt();
            let artanh_form = 4.0 * lam + 4.0 * (k.sqrt() / lam).atanh() / k.sqrt();
            assert!((artanh_form - exact).abs() < 1e-12 * exact);
        }
    }
    // every orbit kind, including asymmetric ones (j23 ≠ 0), against ∫|v| dβ
    for p in [
        with_k(3.2),                 // rotation + two loops of the hanging saddle
        params(0.2, 1.0, 0.0, 1.5),  // two heteroclinic orbits between tilted saddles
        params(1.0, 0.2, 0.1, 1.2),  // asymmetric rotation
        params(0.3, 1.2, -0.2, 2.5), // asymmetric, several saddles
    ] {
        let u = Unperturbed::from_params(&p).unwrap();
        for o in orbits(&p, 0.01) {
            let a = melnikov_integrals(&o, 1.0).a;
            let q = action_integral(&u, &o);
            assert!(
                (a - q).abs() < 1e-8 * q,
                "{}: A = {a}, ∫|v|dβ = {q}",
                o.label()
            );
            assert!(o.energy_error < 1e-9, "{}: {}", o.label(), o.energy_error);
        }
    }
}

#[test]
fn k_to_zero_reduces_to_the_parametrically_excited_pendulum() {
    let etas = [0.3, 0.5, 1.0, 2.0, 3.0, 4.5];
    // k = 0 exactly (j22 = j33): A = 8, |B| = 2πη²/sinh(πη/2)
    let t = threshold_curves(&params(1.0, 1.0, 0.0, 1.0), &etas).unwrap();
    assert_eq!(t.orbits.len(), 1);
    for (i, &eta) in etas.iter().enumerate() {
        let p = &t.orbits[0].points[i];
        assert!((p.a - 8.0).abs() < 1e-9, "A = {}", p.a);
        assert!(
            (p.b - pendulum_b(eta)).abs() < 1e-9 * pendulum_b(eta),
            "η = {eta}: {p:?}"
        );
        assert!(p.bc.abs() < 1e-9 * p.b, "symmetric orbit: Bc = {}", p.bc);
        let r = pendulum_ratio(eta);
        assert!(
            (p.ratio - r).abs() < 1e-8 * r,
            "η = {eta}: {} vs {r}",
            p.ratio
        );
    }
    // and the threshold converges to it linearly as k → 0
    let err = |k: f64| {
        let t = threshold_curves(&with_k(k), &[1.5]).unwrap();
        (t.min_ratio[0] - pendulum_ratio(1.5)).abs()
    };
    let (e1, e2) = (err(1e-2), err(1e-3));
    assert!(
        e2 < e1 / 5.0 && e2 < 1e-2,
        "errors {e1} at k = 1e-2, {e2} at k = 1e-3"
    );
}

#[test]
fn integrals_converge_in_the_sample_spacing() {
    let p = params(0.3, 1.2, -0.2, 2.5);
    let (coarse, fine) = (orbits(&p, 0.02), orbits(&p, 0.005));
    assert_eq!(coarse.len(), fine.len());
    for (a, b) in coarse.iter().zip(&fine) {
        for eta in [0.7, 2.0, 5.0] {
            let (m, n) = (melnikov_integrals(a, eta), melnikov_integrals(b, eta));
            for (x, y) in [(m.a, n.a), (m.bs, n.bs), (m.bc, n.bc)] {
                assert!(
                    (x - y).abs() < 1e-9 * (1.0 + m.a),
                    "{}: {x} vs {y}",
                    a.label()
                );
            }
        }
    }
}

/// The energy gained along a trajectory of the full perturbed model (engine right-hand side)
/// that follows the orbit between the samples `k0` and `k1`, started on the orbit at
/// τ = τ0 + τ_k0: to first order in (c, γ) it is the Melnikov integral over that window.
fn energy_change(model: &Model, o: &Orbit, k0: usize, k1: usize, tau0: f64) -> f64 {
    let opts = DopriOptions {
        rtol: 1e-13,
        atol: 1e-15,
        ..Default::default()
    };
    let x0 = [o.beta[k0], o.v[k0]];
    let x1 = dopri5(
        state_rhs(model),
        tau0 + o.tau(k0),
        x0,
        tau0 + o.tau(k1),
        &opts,
        |_| {},
    )
    .unwrap();
    model.jacobi_integral(x1[0], x1[1]) - model.jacobi_integral(x0[0], x0[1])
}

#[test]
fn melnikov_function_predicts_the_energy_change_of_the_perturbed_flow() {
    let eps = 1e-7;
    let eta = 1.3;
    for p in [
        with_k(0.2),                // symmetric rotation orbit of the upright saddle
        params(0.2, 1.0, 0.0, 1.5), // heteroclinic orbits of tilted saddles (sin β_s ≠ 0)
        params(1.0, 0.2, 0.1, 1.2), // asymmetric (j23 ≠ 0)
        with_k(3.2),                // loops of the hanging saddle
    ] {
        let perturbed = Params {
            c: eps,
            gamma: 2.0 * eps,
            eta,
            eta_s: eta,
            ..p
        };
        let model = Model::new(perturbed).unwrap();
        for o in orbits(&p, 0.005) {
            // a window that stays 0.05 away from the saddles, where the first-order theory holds
            let far = |i: usize| {
                (o.beta[i] - o.from).abs() > 0.05
                    && (o.beta[i] - o.beta_end_saddle_unwrapped()).abs() > 0.05
            };
            let k0 = (0..o.v.len()).find(|&i| far(i)).unwrap();
            let k1 = (0..o.v.len()).rev().find(|&i| far(i)).unwrap();
            let m = melnikov_integrals(&o, eta);
            for tau0 in [0.0, 0.9, 2.3] {
                // the definition M = ∫ v0 [−c v0 + γ sin β0 sin η(τ + τ0)] over the window
                let w = |i: usize| if i == k0 || i == k1 { 0.5 } else { 1.0 };
                let term = |i: usize| {
                    let (b, v) = (o.beta[i], o.v[i]);
                    v * (-eps * v + 2.0 * eps * b.sin() * (eta * (o.tau(i) + tau0)).sin())
                };
                let window: f64 = (k0..=k1).map(|i| w(i) * term(i)).sum::<f64>() * o.dtau;
                let dh = energy_change(&model, &o, k0, k1, tau0);
                let scale = eps * (m.a + 2.0 * m.b);
                assert!(
                    (dh - window).abs() < 1e-3 * scale,
                    "{} τ0 = {tau0}: ΔH = {dh:e}, Melnikov window = {window:e}",
                    o.label()
                );
                // the definition over all samples equals −cA + γ(Bs cos ητ0 + Bc sin ητ0)
                let full: f64 = (0..o.v.len())
                    .map(|i| if i == 0 || i + 1 == o.v.len() { 0.5 } else { 1.0 } * term(i))
                    .sum::<f64>()
                    * o.dtau;
                let closed = melnikov_function(&m, eps, 2.0 * eps, tau0);
                assert!((full - closed).abs() < 1e-9 * scale, "{full} vs {closed}");
            }
        }
    }
}

#[test]
fn bad_input_is_explained() {
    // d ≠ 0
    let mut p = with_k(0.2);
    p.d = 0.2;
    match threshold_curves(&p, &[1.0]) {
        Err(Error::InvalidParameter { field, rule, .. }) => {
            assert_eq!(field, "d");
            assert!(rule.contains("constant spin"), "{rule}");
        }
        other => panic!("expected an error on d, got {other:?}"),
    }
    // η ≤ 0
    for eta in [0.0, -1.0, f64::NAN] {
        match threshold_curves(&with_k(0.2), &[1.0, eta]) {
            Err(Error::InvalidParameter { field, .. }) => assert_eq!(field, "eta"),
            other => panic!("expected an error on eta, got {other:?}"),
        }
    }
    // no hyperbolic saddle: at −aρ² = 1 the only maximum of U (the upright) is quartic
    let flat = params(0.5, 1.5, 0.0, 1.0);
    match threshold_curves(&flat, &[1.0]) {
        Err(Error::Input(m)) => assert!(m.contains("no hyperbolic saddle"), "{m}"),
        other => panic!("expected 'no saddle', got {other:?}"),
    }
}

#[test]
fn the_tui_summary_reports_equilibria_and_gamma_crit_at_the_current_eta() {
    let p = Params {
        c: 0.1,
        eta: 1.5,
        eta_s: 1.5,
        gamma: 0.3,
        ..with_k(0.2)
    };
    let s = pendulab::analytic::summary(&p).unwrap();
    assert_eq!(s.equilibria.len(), 2);
    let ratio = threshold_curves(&p, &[1.5]).unwrap().min_ratio[0];
    assert_eq!(s.gamma_over_c_crit, Some(ratio));
    assert_eq!(s.gamma_crit, Some(0.1 * ratio));
    assert!(s.critical_orbit.unwrap().contains("homoclinic"));
    assert_eq!(s.rho_star, None);
    // with d ≠ 0 the equilibria are still those of the autonomous part, the threshold is absent
    let s = pendulab::analytic::summary(&Params { d: 0.2, ..p }).unwrap();
    assert_eq!(s.equilibria.len(), 2);
    assert_eq!(s.gamma_crit, None);
    assert!(
        s.notes.iter().any(|n| n.contains("d must be 0")),
        "{:?}",
        s.notes
    );
}
