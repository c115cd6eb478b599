//! Periodic-orbit timings: one converged N = 16 harmonic-balance orbit from a guess
//! (target < 5 ms), its Floquet multipliers, and a 500-point continuation with multipliers at
//! every point (target < 2 s), and a 200-point period-doubling curve in (γ, d) with the RK4
//! multipliers at every point (target < 2 s). Release, single thread: `cargo bench --bench
//! periodic`.

use criterion::{criterion_group, criterion_main, Criterion};
use pendulab::periodic::bifurcation_curve::{continue_curve, CurveConfig, CurveKind};
use pendulab::periodic::EventKind;
use pendulab::periodic::{
    continue_branch, floquet_hb, guess_from_simulation, ContinuationConfig, HarmonicBalance,
    HbConfig,
};
use pendulab::preset::Preset;
use pendulab::Model;

fn bench(c: &mut Criterion) {
    let mut p = Preset::load("chaos").unwrap();
    p.params.gamma = 1.9;
    let model = Model::new(p.params).unwrap();
    let mut cfg = HbConfig {
        harmonics: 16,
        subharmonic: 1,
        ..HbConfig::default()
    };
    let (guess, r) = guess_from_simulation(&model, p.x0, &cfg, 300, 400).unwrap();
    cfg.rotation = r;
    // the simulated period-2 attractor fitted with q = 1: Newton has to find the unstable
    // period-1 orbit (6 iterations)
    c.bench_function("ihb_solve_n16_from_simulation_guess", |b| {
        b.iter(|| {
            let mut hb = HarmonicBalance::new(cfg).unwrap();
            hb.solve(&model, &guess).unwrap()
        })
    });
    let orbit = HarmonicBalance::new(cfg)
        .unwrap()
        .solve(&model, &guess)
        .unwrap();
    c.bench_function("floquet_hb_n16_1000_steps", |b| {
        b.iter(|| floquet_hb(&model, &orbit, 1000))
    });
    let cfg12 = HbConfig {
        harmonics: 12,
        ..cfg
    };
    let start = HarmonicBalance::new(cfg12)
        .unwrap()
        .solve(&model, &orbit.resized(12))
        .unwrap();
    let mut cc = ContinuationConfig::new("gamma", 1.9, 0.0);
    cc.adaptive = false;
    cc.ds = 1e-3;
    cc.max_points = 500;
    let mut group = c.benchmark_group("continuation");
    group.sample_size(10);
    group.bench_function("gamma_500_points_n12", |b| {
        b.iter(|| {
            let br = continue_branch(&start, &cc).unwrap();
            assert_eq!(br.points.len(), 500);
            br
        })
    });
    // the period doubling of the rotating period-1 orbit (γ = 1.5738 at d = 0.2), followed in
    // d with a constant step: 100 points each way and the start
    let mut down = ContinuationConfig::new("gamma", 1.9, 1.4);
    down.stop_at = Some(EventKind::PeriodDoubling);
    let pd = continue_branch(&start, &down)
        .unwrap()
        .events
        .into_iter()
        .find(|e| e.kind == EventKind::PeriodDoubling)
        .unwrap();
    let mut curve = CurveConfig::new("gamma", "d", 0.0, 0.99);
    curve.adaptive = false;
    curve.ds = 1e-3;
    curve.max_points = 100;
    group.bench_function("pd_curve_200_points_n12", |b| {
        b.iter(|| {
            let c = continue_curve(&pd.orbit, CurveKind::PeriodDoubling, &curve, |_| {}).unwrap();
            assert_eq!(c.points.len(), 201);
            c
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
