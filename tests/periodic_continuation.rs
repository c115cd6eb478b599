//! Pseudo-arclength continuation through the folds of a resonance curve:
//! the branch turns back twice, the stability changes at each turning point, and the unstable
//! middle branch is confirmed independently by shooting.

use pendulab::periodic::{
    continue_branch, guess_from_simulation, shoot, ContinuationConfig, EventKind, HarmonicBalance,
    HbConfig, ShootingConfig, Stability,
};
use pendulab::{Model, Params};

/// A lightly damped forced oscillation (spin modulation through j13, no vibration): a softening
/// resonance curve in η with a fold pair near η ≈ 0.81–0.84.
fn resonance(eta: f64) -> Params {
    Params {
        j11: 1.0,
        j22: 1.0,
        j33: 0.2,
        j12: 0.0,
        j13: 0.4,
        j23: 0.0,
        c: 0.05,
        rho: 0.5,
        d: 0.6,
        eta,
        eta_s: eta,
        gamma: 0.0,
    }
}

#[test]
fn continuation_passes_folds_and_stability_changes_there() {
    let model = Model::new(resonance(1.3)).unwrap();
    let cfg = HbConfig::default();
    let (guess, rotation) =
        guess_from_simulation(&model, [std::f64::consts::PI, 0.0], &cfg, 300, 400).unwrap();
    assert_eq!(rotation, 0);
    let start = HarmonicBalance::new(cfg)
        .unwrap()
        .solve(&model, &guess)
        .unwrap();
    let branch = continue_branch(&start, &ContinuationConfig::new("eta", 1.3, 0.5)).unwrap();
    assert!(
        branch.stop_reason.contains("left"),
        "{}",
        branch.stop_reason
    );
    assert_eq!(
        branch.turning_points(),
        2,
        "the resonance curve folds twice"
    );
    let folds: Vec<_> = branch
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Fold)
        .collect();
    assert_eq!(folds.len(), 2, "{:?}", branch.events);
    for f in &folds {
        // a multiplier is +1 at the fold, and the fold is the turning point of η along the arc
        let mu = f.floquet.multipliers;
        assert!((mu[0].re - 1.0).abs() < 1e-6 && mu[0].im == 0.0, "{mu:?}");
        let near =
            &branch.points[f.after.saturating_sub(1)..(f.after + 3).min(branch.points.len())];
        let turning = near
            .windows(2)
            .any(|w| w[0].dparam_ds * w[1].dparam_ds < 0.0);
        assert!(
            turning,
            "fold at eta = {} is not where the branch turns",
            f.param
        );
        // stability flips across the fold
        let before = branch.points[f.after].floquet.stability;
        let after = branch.points[f.after + 1].floquet.stability;
        assert_ne!(before.is_stable(), after.is_stable());
    }
    eprintln!(
        "folds at eta = {:.6}, {:.6}",
        folds[0].param, folds[1].param
    );
    // between the folds the branch is a saddle (μ > 1); check one such point by shooting
    let mid = (folds[0].after + folds[1].after) / 2;
    let pt = &branch.points[mid];
    assert_eq!(pt.floquet.stability, Stability::UnstableSaddle);
    let model = Model::new(pt.orbit.params).unwrap();
    let s = shoot(
        &model,
        pt.orbit.state(0.0),
        0.0,
        pt.orbit.period,
        0,
        &ShootingConfig::default(),
    )
    .unwrap();
    assert!(s.floquet.multipliers[0].re > 1.0);
    assert!((s.floquet.multipliers[0] - pt.floquet.multipliers[0]).norm() < 1e-5);
    // the three coexisting orbits: the branch covers some η three times
    let eta_mid = pt.param;
    let crossings = branch
        .points
        .windows(2)
        .filter(|w| (w[0].param - eta_mid) * (w[1].param - eta_mid) <= 0.0)
        .count();
    assert!(crossings >= 3, "{crossings}");
}

#[test]
fn continuation_starts_on_the_boundary_of_a_parameter_range() {
    // γ = 0 is the edge of γ ≥ 0: the parameter derivative must not step outside and fail.
    // The forced swing about β = π then meets the parametric-resonance tongue of η = 2 and
    // loses stability by period doubling.
    let mut p = resonance(2.0);
    p.j13 = 0.3;
    p.c = 0.2;
    p.d = 0.2;
    let model = Model::new(p).unwrap();
    let cfg = HbConfig::default();
    let (guess, _) = guess_from_simulation(&model, [3.1, 0.0], &cfg, 300, 400).unwrap();
    let start = HarmonicBalance::new(cfg)
        .unwrap()
        .solve(&model, &guess)
        .unwrap();
    let branch = continue_branch(&start, &ContinuationConfig::new("gamma", 0.0, 1.0)).unwrap();
    assert!(
        branch.points.last().unwrap().param >= 1.0,
        "{}",
        branch.stop_reason
    );
    let pd = branch
        .events
        .iter()
        .find(|e| e.kind == EventKind::PeriodDoubling)
        .expect("the parametric resonance tongue");
    assert!(branch.points[pd.after].floquet.stability.is_stable());
    assert_eq!(
        branch.points[pd.after + 1].floquet.stability,
        Stability::UnstableFlip
    );
}
