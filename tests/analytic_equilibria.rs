//! Relative equilibria and their stability (paper §3, docs/model.md §4) against independent methods:
//! a brute-force scan of the engine's right-hand side, the linearised eigenvalues, and RK4
//! simulations of the full model near each equilibrium.

use std::f64::consts::PI;

use pendulab::analytic::chart::{stability_chart, Axis};
use pendulab::analytic::equilibria::{relative_equilibria, upright_criterion, Stability};
use pendulab::analytic::Unperturbed;
use pendulab::integrate::{Rk4, Section, Trajectory};
use pendulab::model::{wrap_angle, Model, Params};

fn params(j22: f64, j33: f64, j23: f64, rho: f64, c: f64) -> Params {
    Params {
        j11: 1.0,
        j22,
        j33,
        j12: 0.0,
        j13: 0.0,
        j23,
        c,
        rho,
        d: 0.0,
        eta: 1.0,
        eta_s: 1.0,
        gamma: 0.0,
    }
}

/// Parameter sets covering every regime: |k| < 1, k > 1, k < −1, and three with j23 ≠ 0 (one
/// with j12, j13 ≠ 0, which must not matter for d = 0).
fn cases() -> Vec<Params> {
    let mut with_products = params(1.0, 0.3, 0.3, 1.0, 0.0);
    with_products.j12 = 0.1;
    with_products.j13 = 0.05;
    vec![
        params(1.0, 0.2, 0.0, 0.5, 0.0),  // k = 0.2
        params(1.0, 0.2, 0.0, 2.0, 0.0),  // k = 3.2
        params(0.2, 1.0, 0.0, 1.5, 0.0),  // k = −1.8 (upright stable)
        params(1.0, 0.2, 0.1, 1.2, 0.0),  // j23 ≠ 0
        with_products,                    // j23, j12, j13 ≠ 0
        params(0.3, 1.2, -0.2, 2.5, 0.0), // j23 < 0, strong spin
    ]
}

/// Zeros of the engine's f(τ, β, 0) with d = γ = c = 0 by sign changes on a very fine grid.
fn brute_force_zeros(p: &Params) -> Vec<f64> {
    let model = Model::new(Params { c: 0.0, ..*p }).unwrap();
    let n = 400_000;
    let h = 2.0 * PI / n as f64;
    let x = |i: usize| -PI + 0.123_456 * h + i as f64 * h;
    let f = |i: usize| model.f(0.0, x(i % n), 0.0);
    (0..n)
        .filter(|&i| f(i) * f(i + 1) < 0.0)
        .map(|i| {
            let (a, b) = (f(i), f(i + 1));
            wrap_angle(x(i) + h * a / (a - b))
        })
        .collect()
}

#[test]
fn equilibria_match_a_brute_force_scan_of_the_rhs() {
    for p in cases() {
        let u = Unperturbed::from_params(&p).unwrap();
        let eqs = relative_equilibria(&u);
        let mut scan = brute_force_zeros(&p);
        scan.sort_by(|a, b| a.total_cmp(b));
        assert_eq!(eqs.len(), scan.len(), "{p:?}: {eqs:?} vs scan {scan:?}");
        for e in &eqs {
            let nearest = scan
                .iter()
                .map(|&s| wrap_angle(s - e.beta).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest < 1e-6, "{p:?}: β = {} not in scan {scan:?}", e.beta);
            // and it is a zero of the engine's right-hand side to rounding
            let model = Model::new(p).unwrap();
            assert!(model.f(0.0, e.beta, 0.0).abs() < 1e-13, "{e:?}");
        }
    }
}

#[test]
fn stability_agrees_with_the_linearised_eigenvalues() {
    for c in [0.0, 0.15] {
        for p in cases() {
            let u = Unperturbed::from_params(&Params { c, ..p }).unwrap();
            for e in relative_equilibria(&u) {
                let re_max = e.eigenvalues[0][0].max(e.eigenvalues[1][0]);
                match e.stability {
                    Stability::Stable {
                        asymptotic,
                        degenerate: false,
                    } => {
                        assert_eq!(asymptotic, c > 0.0);
                        if c == 0.0 {
                            assert!(re_max.abs() < 1e-15 && e.eigenvalues[0][1] > 0.0, "{e:?}");
                        } else {
                            assert!(re_max < 0.0, "{e:?}");
                        }
                    }
                    Stability::Saddle => {
                        assert!(re_max > 0.0 && e.eigenvalues[0][1] == 0.0, "{e:?}");
                        // λ+ λ− = U'' < 0 for a saddle
                        let prod = e.eigenvalues[0][0] * e.eigenvalues[1][0];
                        assert!((prod - e.curvature).abs() < 1e-12, "{e:?}");
                    }
                    other => panic!("unexpected degenerate case {other:?} for {p:?}"),
                }
            }
        }
    }
}

/// Largest |β − β*| over `time` and the final |β − β*| of an RK4 run of the full model started
/// at β* + δβ at rest.
fn excursion(p: &Params, beta_star: f64, dbeta: f64, time: f64) -> (f64, f64) {
    let model = Model::new(*p).unwrap();
    let steps = 400;
    let rk = Rk4::new(model, Section::Eta, steps, 0.0);
    let n = (time / rk.h) as usize;
    let mut traj = Trajectory::new(rk, [beta_star + dbeta, 0.0]);
    let mut worst: f64 = 0.0;
    for _ in 0..n / 10 {
        traj.advance(10).unwrap();
        worst = worst.max(wrap_angle(traj.x[0] - beta_star).abs());
        if worst > 1.0 {
            break;
        }
    }
    (worst, wrap_angle(traj.x[0] - beta_star).abs())
}

#[test]
fn stability_agrees_with_simulation() {
    // three regimes, one with j23 ≠ 0; every equilibrium, perturbed on both sides
    let sets = [cases()[1], cases()[2], cases()[3], cases()[5]];
    for p in sets {
        let u = Unperturbed::from_params(&p).unwrap();
        for e in relative_equilibria(&u) {
            for side in [1.0, -1.0] {
                let d0 = 1e-3 * side;
                let (worst, _) = excursion(&p, e.beta, d0, 80.0);
                if e.stability.is_stable() {
                    assert!(worst < 2e-2, "{p:?} β* = {}: left to {worst}", e.beta);
                } else {
                    assert!(worst > 0.3, "{p:?} β* = {}: stayed within {worst}", e.beta);
                }
                if e.stability.is_stable() {
                    // with damping the stable ones attract (asymptotic stability)
                    let damped = Params { c: 0.2, ..p };
                    let (_, last) = excursion(&damped, e.beta, d0, 80.0);
                    assert!(last < 1e-4, "{p:?} β* = {}: damped to {last}", e.beta);
                }
            }
        }
    }
}

#[test]
fn critical_spin_rho_star_separates_stable_and_unstable_upright() {
    // j22 = 0.2, j33 = 1.0: a = −0.8, ρ* = 1/sqrt(0.8)
    let base = params(0.2, 1.0, 0.0, 1.0, 0.0);
    let crit = upright_criterion(&base);
    let rho_star = crit.rho_star.unwrap();
    assert!((rho_star - 1.0 / 0.8f64.sqrt()).abs() < 1e-15);
    for (factor, stable) in [(1.03, true), (0.97, false), (1.5 / rho_star, true)] {
        let p = Params {
            rho: factor * rho_star,
            ..base
        };
        assert_eq!(upright_criterion(&p).upright_stable, Some(stable), "{p:?}");
        let u = Unperturbed::from_params(&p).unwrap();
        let up = relative_equilibria(&u)
            .into_iter()
            .find(|e| e.name == "upright")
            .unwrap();
        assert_eq!(up.stability.is_stable(), stable);
        let (worst, _) = excursion(&p, 0.0, 0.01, 200.0);
        if stable {
            assert!(worst < 0.05, "ρ = {}: upright left to {worst}", p.rho);
        } else {
            assert!(worst > 0.5, "ρ = {}: upright stayed within {worst}", p.rho);
        }
    }
}

#[test]
fn the_borderline_minus_a_rho2_equal_one_is_reported_degenerate_and_unstable() {
    // a = −1, ρ = 1: U = cos β − ¼ cos 2β = ¾ − β⁴/8 + …, a quartic maximum
    let p = params(0.5, 1.5, 0.0, 1.0, 0.0);
    let u = Unperturbed::from_params(&p).unwrap();
    let up = relative_equilibria(&u)
        .into_iter()
        .find(|e| e.name == "upright")
        .unwrap();
    assert_eq!(up.stability, Stability::DegenerateMaximum);
    assert!(up.stability.label().contains("degenerate"));
    assert!(upright_criterion(&p).verdict.contains("borderline"));
    let (worst, _) = excursion(&p, 0.0, 0.05, 200.0);
    assert!(
        worst > 0.5,
        "quartic maximum should be left, stayed within {worst}"
    );
}

#[test]
fn chart_regions_follow_the_closed_form_boundaries() {
    let base = params(1.0, 0.2, 0.0, 0.5, 0.0);
    let x = Axis::parse("rho:0.1:3:30").unwrap();
    let y = Axis::parse("a:-0.95:0.95:20").unwrap();
    let chart = stability_chart(&base, &x, &y).unwrap();
    assert_eq!(chart.cells.len(), 600);
    for cell in &chart.cells {
        assert!(cell.invalid.is_none(), "{cell:?}");
        let k = cell.y * cell.x * cell.x;
        if (k.abs() - 1.0).abs() < 1e-6 {
            continue;
        }
        let (n, upright) = if k < -1.0 {
            (4, true)
        } else if k > 1.0 {
            (4, false)
        } else {
            (2, false)
        };
        assert_eq!(cell.n_equilibria, n, "k = {k}: {cell:?}");
        assert_eq!(cell.n_stable, n / 2, "k = {k}: {cell:?}");
        assert_eq!(cell.stable_above_horizontal, upright, "k = {k}: {cell:?}");
        assert!((cell.minus_a_rho2 + k).abs() < 1e-12);
    }
    // j33 = j22 − a j11 ≤ 0 is not a valid inertia tensor: reported per cell, not a panic
    let y_bad = Axis::parse("a:0.5:1.5:3").unwrap();
    let bad = stability_chart(&base, &x, &y_bad).unwrap();
    assert!(bad
        .cells
        .iter()
        .filter(|c| c.y >= 1.0)
        .all(|c| c.invalid.as_deref().is_some_and(|m| m.contains("inertia"))));
    assert!(Axis::parse("bogus:0:1:3").is_err());
    assert!(Axis::parse("rho:0:1").is_err());
}

#[test]
fn a_saddle_node_double_root_is_found_and_reported_degenerate() {
    // with j23 = 0.2 a pair of equilibria is born in a saddle-node as ρ grows past ≈ 1.3:
    // locate it by bisection on the count, then look at the equilibria right there
    let count = |rho: f64| {
        let u = Unperturbed::from_params(&params(1.0, 0.2, 0.2, rho, 0.0)).unwrap();
        relative_equilibria(&u).len()
    };
    let (mut lo, mut hi) = (1.0, 1.6);
    assert_eq!((count(lo), count(hi)), (2, 4));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if count(mid) >= 3 {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo < 1e-15 {
            break;
        }
    }
    let u = Unperturbed::from_params(&params(1.0, 0.2, 0.2, hi, 0.0)).unwrap();
    let eqs = relative_equilibria(&u);
    let degenerate: Vec<_> = eqs.iter().filter(|e| e.stability.is_degenerate()).collect();
    assert!(!degenerate.is_empty(), "ρ = {hi}: {eqs:?}");
    for e in degenerate {
        assert!(u.force(e.beta).abs() < 1e-9, "{e:?}");
        assert!(e.stability.label().contains("degenerate"), "{e:?}");
        assert!(
            e.stability.is_unstable(),
            "a saddle-node is unstable: {e:?}"
        );
    }
    // and away from it the pair is either absent or two ordinary roots of opposite stability
    assert_eq!(count(hi + 1e-3), 4);
    assert_eq!(count(lo - 1e-3), 2);
}

#[test]
fn chart_png_and_csv_are_written() {
    use pendulab::analytic::chart::chart_csv_rows;
    use pendulab::analytic::plot::stability_chart_png;
    let base = params(1.0, 0.2, 0.0, 0.5, 0.0);
    let chart = stability_chart(
        &base,
        &Axis::parse("rho:0:3:12").unwrap(),
        &Axis::parse("a:-1:0.9:10").unwrap(),
    )
    .unwrap();
    let path = std::env::temp_dir().join(format!("pendulab-chart-{}.png", std::process::id()));
    let path = path.to_str().unwrap();
    stability_chart_png(&chart, path).unwrap();
    let bytes = std::fs::read(path).unwrap();
    std::fs::remove_file(path).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let (header, rows) = chart_csv_rows(&chart);
    assert!(header.starts_with("rho,a,valid,n_equilibria"));
    assert_eq!(rows.len(), 120);
    // an unwritable path is an error naming it, not a panic
    let bad = stability_chart_png(&chart, "/nonexistent-dir/x.png");
    assert!(bad.is_err_and(|e| e.to_string().contains("/nonexistent-dir/x.png")));
}
