//! Known basin splits of the spinning pendulum without vibration (docs/model.md §4): with
//! a ρ² < 1 the hanging position β = π is the only stable equilibrium, with a ρ² > 1 it is
//! unstable and the two tilted equilibria cos β* = −1/(a ρ²) are stable. Heavy damping makes
//! every other motion decay onto them.

mod basins_common;

use basins_common::*;
use pendulab::basins::{check_against_brute_force, CaptureSettings, SINK};

/// a ρ² = 0.2: every cell goes to the hanging equilibrium, which sits on the β = ±π seam and
/// must be found once, not once per side.
#[test]
fn slow_spin_everything_hangs() {
    let rk = spinning_equilibria(0.5, 3.0);
    let map = full_map(&rk, 40);
    assert_eq!(map.attractors.len(), 1, "{:?}", map.attractors);
    let a = &map.attractors[0];
    assert_eq!(a.period(), Some(1));
    assert!(a.rotation.abs() < 1e-12);
    let x = a.points[0];
    assert!((x[0].abs() - std::f64::consts::PI).abs() < 1e-8, "{x:?}");
    assert!(x[1].abs() < 1e-8, "{x:?}");
    assert!(map.labels.iter().all(|&l| l == 0), "every cell hangs");
    assert_eq!(map.sink_fraction, 0.0);
}

/// a ρ² = 1.8: two tilted equilibria ±β*, mirror images under (β, v) → (−β, −v); the basin
/// map must be mirror-symmetric cell by cell and agree with direct integration everywhere.
#[test]
fn fast_spin_splits_between_tilted_equilibria() {
    let (a, rho): (f64, f64) = (0.8, 1.5);
    let beta_star = (-1.0 / (a * rho * rho)).acos();
    let rk = spinning_equilibria(rho, 3.0);
    let n = 40;
    let map = full_map(&rk, n);
    assert_eq!(map.attractors.len(), 2, "{:?}", map.attractors);
    let mut found: Vec<f64> = map.attractors.iter().map(|a| a.points[0][0]).collect();
    found.sort_by(f64::total_cmp);
    assert!(
        (found[0] + beta_star).abs() < 1e-6,
        "{found:?} vs ±{beta_star}"
    );
    assert!(
        (found[1] - beta_star).abs() < 1e-6,
        "{found:?} vs ±{beta_star}"
    );
    for at in &map.attractors {
        assert_eq!(at.period(), Some(1));
        assert!(at.points[0][1].abs() < 1e-6);
    }
    // the mirror image of cell (i, j) is (n−1−i, n−1−j) on this symmetric window
    for j in 0..n {
        for i in 0..n {
            let l = map.label_at(i, j);
            let m = map.label_at(n - 1 - i, n - 1 - j);
            assert_ne!(l, SINK);
            assert_ne!(
                l, m,
                "cell ({i},{j}) and its mirror image have the same basin"
            );
        }
    }
    let check =
        check_against_brute_force(&rk, &map, n * n, 7, &CaptureSettings::default()).unwrap();
    assert_eq!(check.unsettled, 0);
    assert_eq!(check.away_agree, check.away_total, "{check:?}");
    assert!(check.boundary_fraction() >= 0.95, "{check:?}");
}
