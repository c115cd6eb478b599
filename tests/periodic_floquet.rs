//! Floquet stability in the period-doubling regime, shooting against harmonic balance, and the
//! period-doubling point of the rotating period-1 orbit against a direct simulation scan.

use pendulab::analysis::classify::section_distance;
use pendulab::integrate::{Rk4, Section, Trajectory};
use pendulab::periodic::{
    continue_branch, floquet_hb, guess_from_simulation, shoot, ContinuationConfig, EventKind,
    HarmonicBalance, HbConfig, HbOrbit, ShootingConfig, Stability,
};
use pendulab::preset::Preset;
use pendulab::{Model, Params};

/// The chaos parameters (docs/model.md; j33 = 0.2, c = 0.2, ρ = 0.5, d = 0.2, η = η_s = 2) at γ.
fn chaos_at(gamma: f64) -> (Params, [f64; 2]) {
    let mut p = Preset::load("chaos").unwrap();
    p.params.gamma = gamma;
    (p.params, p.x0)
}

/// The q-periodic orbit with N harmonics, started from the simulated attractor.
fn orbit(params: Params, x0: [f64; 2], q: usize, n: usize) -> HbOrbit {
    let model = Model::new(params).unwrap();
    let mut cfg = HbConfig {
        harmonics: n,
        subharmonic: q,
        ..HbConfig::default()
    };
    let (guess, rotation) = guess_from_simulation(&model, x0, &cfg, 300, 400).unwrap();
    cfg.rotation = rotation;
    HarmonicBalance::new(cfg)
        .unwrap()
        .solve(&model, &guess)
        .unwrap()
}

#[test]
fn period_two_is_stable_and_period_one_is_a_flip_saddle() {
    let (p, x0) = chaos_at(1.9);
    let model = Model::new(p).unwrap();
    let p2 = orbit(p, x0, 2, 32);
    let p1 = orbit(p, x0, 1, 16);
    // both run: one turn per drive period
    assert_eq!(p2.config.rotation, 2);
    assert_eq!(p1.config.rotation, 1);
    let f2 = floquet_hb(&model, &p2, 1000);
    let f1 = floquet_hb(&model, &p1, 1000);
    eprintln!("q=2 {:?}\nq=1 {:?}", f2.multipliers, f1.multipliers);
    assert_eq!(f2.stability, Stability::Stable);
    assert_eq!(f1.stability, Stability::UnstableFlip);
    assert!(f1.multipliers[0].re < -1.0 && f1.multipliers[0].im == 0.0);
    // Liouville: μ1 μ2 = e^{−c T}
    assert!(f1.det_error < 1e-8 && f2.det_error < 1e-8);
    // the period-2 orbit is genuinely period 2: its odd harmonics (of Ω = η/2) do not vanish
    assert!(p2.a(1).hypot(p2.b(1)) > 1e-2);
    // and the period-1 orbit is not the period-2 one: distinct states at τ = 0
    assert!(section_distance(p1.state(0.0), p2.state(0.0)) > 1e-2);
}

fn compare_with_shooting(params: Params, orbit: &HbOrbit) {
    let model = Model::new(params).unwrap();
    let fh = floquet_hb(&model, orbit, 2000);
    let x_hb = orbit.state(0.0);
    // start the shooting away from the HB point so it has to find the orbit itself
    let guess = [x_hb[0] + 1e-3, x_hb[1] - 1e-3];
    let s = shoot(
        &model,
        guess,
        0.0,
        orbit.period,
        orbit.config.rotation,
        &ShootingConfig::default(),
    )
    .unwrap();
    let dx = (s.x0[0] - x_hb[0]).abs().max((s.x0[1] - x_hb[1]).abs());
    let dmu = (0..2)
        .map(|i| (s.floquet.multipliers[i] - fh.multipliers[i]).norm())
        .fold(0.0, f64::max);
    eprintln!("shooting vs IHB: |dx0| = {dx:.2e}, |dmu| = {dmu:.2e}");
    assert!(dx < 1e-6, "{:?} vs {:?}", s.x0, x_hb);
    assert!(
        dmu < 1e-6,
        "{:?} vs {:?}",
        s.floquet.multipliers,
        fh.multipliers
    );
}

#[test]
fn shooting_and_harmonic_balance_agree() {
    let (p, x0) = chaos_at(1.9);
    compare_with_shooting(p, &orbit(p, x0, 1, 16));
    compare_with_shooting(p, &orbit(p, x0, 2, 32));
}

/// The simulated attractor started near `x0` at γ: the distance between consecutive section
/// points (0 on a period-1 orbit, the split of the two points on a period-2 orbit).
fn period_two_split(gamma: f64, x0: [f64; 2]) -> f64 {
    let (p, _) = chaos_at(gamma);
    let rk = Rk4::new(Model::new(p).unwrap(), Section::Eta, 200, 0.0);
    let mut traj = Trajectory::new(rk, [x0[0] + 1e-3, x0[1]]);
    traj.skip_periods(1500).unwrap();
    let a = traj.advance_period().unwrap();
    let b = traj.advance_period().unwrap();
    section_distance(a, b)
}

#[test]
fn period_doubling_point_agrees_with_simulation_scan() {
    // continue the rotating period-1 orbit from γ = 1.9 down to 1.4
    let (p, x0) = chaos_at(1.9);
    let p1 = orbit(p, x0, 1, 12);
    let branch = continue_branch(&p1, &ContinuationConfig::new("gamma", 1.9, 1.4)).unwrap();
    let pd: Vec<_> = branch
        .events
        .iter()
        .filter(|e| e.kind == EventKind::PeriodDoubling)
        .collect();
    assert_eq!(pd.len(), 1, "{:?}", branch.events);
    let gamma_pd = pd[0].param;
    assert!((pd[0].floquet.multipliers[0].re + 1.0).abs() < 1e-6);
    // simulation scan: first γ (step 0.005) where the attractor started on the orbit splits
    let x_start = pd[0].orbit.state(0.0);
    let mut gamma_sim = None;
    let mut g = 1.45;
    while g < 1.75 {
        if period_two_split(g, x_start) > 1e-3 {
            gamma_sim = Some(g);
            break;
        }
        g += 0.005;
    }
    let gamma_sim = gamma_sim.expect("the scan finds period 2");
    eprintln!("period doubling: continuation {gamma_pd:.5}, simulation scan {gamma_sim:.3}");
    assert!((gamma_sim - gamma_pd).abs() < 0.01);
}
