//! Branch switching q → 2q at a period doubling, and harmonic balance with η_s ≠ η on the
//! common period (η_s/η rational).

use pendulab::analysis::classify::section_distance;
use pendulab::periodic::ihb::common_period_multiple;
use pendulab::periodic::{
    continue_branch, floquet_hb, guess_from_simulation, shoot, switch_period_doubling,
    ContinuationConfig, EventKind, HarmonicBalance, HbConfig, HbOrbit, ShootingConfig, Stability,
};
use pendulab::preset::Preset;
use pendulab::Model;

/// The rotating period-1 orbit of the chaos parameters at γ = 1.9 (unstable there: it has
/// doubled), by IHB from a simulated guess, with its preset, model and configuration.
fn period_one_at_gamma_1_9() -> (Preset, Model, HbConfig, HbOrbit) {
    let mut p = Preset::load("chaos").unwrap();
    p.params.gamma = 1.9;
    let model = Model::new(p.params).unwrap();
    let mut cfg = HbConfig {
        harmonics: 12,
        ..HbConfig::default()
    };
    let (g, r) = guess_from_simulation(&model, p.x0, &cfg, 300, 400).unwrap();
    cfg.rotation = r;
    let p1 = HarmonicBalance::new(cfg)
        .unwrap()
        .solve(&model, &g)
        .unwrap();
    (p, model, cfg, p1)
}

#[test]
fn switching_at_the_period_doubling_reaches_the_simulated_period_two_orbit() {
    let (p, model, _, p1) = period_one_at_gamma_1_9();
    let branch = continue_branch(&p1, &ContinuationConfig::new("gamma", 1.9, 1.4)).unwrap();
    let pd = branch
        .events
        .iter()
        .find(|e| e.kind == EventKind::PeriodDoubling)
        .expect("a period doubling on the rotating period-1 branch");
    let p2 = switch_period_doubling(pd, "gamma", &[1e-3, -1e-3]).unwrap();
    assert_eq!(p2.config.subharmonic, 2);
    assert_eq!(p2.config.rotation, 2);
    let g2 = p2.params.gamma;
    assert!((g2 - pd.param).abs() < 2e-3);
    // just past a supercritical doubling the new orbit is stable, the old one not
    let f2 = floquet_hb(&Model::new(p2.params).unwrap(), &p2, 1000);
    assert_eq!(f2.stability, Stability::Stable, "{:?}", f2.multipliers);
    // follow the period-2 branch up to γ = 1.9: it ends on the orbit simulation finds there
    let b2 = continue_branch(&p2, &ContinuationConfig::new("gamma", g2, 1.9)).unwrap();
    let last = b2.points.last().unwrap();
    assert!(last.param >= 1.9);
    let mut cfg2 = HbConfig {
        harmonics: 24,
        subharmonic: 2,
        ..HbConfig::default()
    };
    let (g, r2) = guess_from_simulation(&model, p.x0, &cfg2, 300, 400).unwrap();
    cfg2.rotation = r2;
    let sim = HarmonicBalance::new(cfg2)
        .unwrap()
        .solve(&model, &g)
        .unwrap();
    // re-solve the branch end exactly at 1.9
    let end = HarmonicBalance::new(last.orbit.config)
        .unwrap()
        .solve(&model, &last.orbit.coeffs)
        .unwrap();
    // the same orbit up to the half-period shift of a period-2 orbit (two section points)
    let d0 = section_distance(end.state(0.0), sim.state(0.0));
    let d1 = section_distance(end.state(0.0), sim.state(sim.period / 2.0));
    assert!(d0.min(d1) < 1e-8, "{d0} {d1}");
}

#[test]
fn rational_frequency_ratio_uses_the_common_period() {
    // spin modulated at half the vibration frequency: the drive repeats after 2 Ts
    let mut p = Preset::load("chaos").unwrap();
    p.params.gamma = 0.5;
    p.params.eta_s = 1.0;
    p.params.j13 = 0.3;
    assert_eq!(common_period_multiple(&p.params).unwrap(), 2);
    let model = Model::new(p.params).unwrap();
    let mut cfg = HbConfig {
        harmonics: 24,
        ..HbConfig::default()
    };
    let (g, r) =
        guess_from_simulation(&model, [std::f64::consts::PI, 0.0], &cfg, 300, 400).unwrap();
    cfg.rotation = r;
    let orbit = HarmonicBalance::new(cfg)
        .unwrap()
        .solve(&model, &g)
        .unwrap();
    assert!((orbit.period - 2.0 * model.drive_period()).abs() < 1e-12);
    let x_hb = orbit.state(0.0);
    let s = shoot(
        &model,
        [x_hb[0] + 1e-3, x_hb[1] + 1e-3],
        0.0,
        orbit.period,
        r,
        &ShootingConfig::default(),
    )
    .unwrap();
    let dx = section_distance(s.x0, orbit.state(0.0));
    let f = floquet_hb(&model, &orbit, 1000);
    let dmu = (s.floquet.multipliers[0] - f.multipliers[0]).norm();
    eprintln!(
        "eta_s = eta/2: |dx| = {dx:.2e}, |dmu| = {dmu:.2e}, {:?}",
        f.multipliers
    );
    assert!(dx < 1e-7 && dmu < 1e-6);
    // the shorter period Ts is not a period of this orbit: shooting over Ts gives another
    // fixed point or none, never this orbit's state with a zero residual
    let p_ts = pendulab::periodic::shooting::flow_with_monodromy(
        &model,
        orbit.state(0.0),
        0.0,
        model.drive_period(),
        &ShootingConfig::default().dopri,
    )
    .unwrap()
    .0;
    assert!(section_distance(p_ts, orbit.state(0.0)) > 1e-4);
}

#[test]
fn a_period_one_orbit_solved_as_period_two_reports_its_least_period() {
    let (p, model, cfg, p1) = period_one_at_gamma_1_9();
    assert_eq!(p1.least_subharmonic(), 1);
    let cfg2 = HbConfig {
        harmonics: 24,
        subharmonic: 2,
        rotation: 2 * cfg.rotation,
        ..cfg
    };
    let as_p2 = HarmonicBalance::new(cfg2)
        .unwrap()
        .solve(&model, &p1.doubled_coeffs(24))
        .unwrap();
    assert_eq!(as_p2.least_subharmonic(), 1);
    // the multipliers over 2Ts are the squares of those over Ts
    let f1 = floquet_hb(&model, &p1, 1000);
    let f2 = floquet_hb(&model, &as_p2, 1000);
    for i in 0..2 {
        assert!((f2.multipliers[i] - f1.multipliers[i] * f1.multipliers[i]).norm() < 1e-8);
    }
    // the genuine period-2 orbit is not mistaken for period 1
    let mut cfg_sim = cfg2;
    let (g2, r2) = guess_from_simulation(&model, p.x0, &cfg_sim, 300, 400).unwrap();
    cfg_sim.rotation = r2;
    let sim = HarmonicBalance::new(cfg_sim)
        .unwrap()
        .solve(&model, &g2)
        .unwrap();
    assert_eq!(sim.least_subharmonic(), 2);
}
