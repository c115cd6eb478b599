//! Cost per RK4 step of each control scheme against the uncontrolled integration
//! (delayed feedback should stay within 1.5× of the uncontrolled cost). Each iteration integrates one
//! section period (200 steps) on the attractor.
//!
//! `delay_spectrum`: the k = 4 spectrum of the delay system (Benettin on the discretised
//! history, τd = T) over 2000 periods against the two-trajectory λ1 over the same periods
//! (the spectrum should stay within 10× of the two trajectories).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use pendulab::analysis::controlled::{ControlledTwoTrajectory, TWO_TRAJECTORY_D0};
use pendulab::analysis::delay_lyapunov::DelaySpectrum;
use pendulab::control::SchemeKind;
use pendulab::preset::Preset;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("control_step");
    let base = Preset::bundled("chaos").unwrap();
    g.throughput(Throughput::Elements(base.run.steps_per_period as u64));

    let mut free = base.trajectory().unwrap();
    free.skip_periods(50).unwrap();
    g.bench_function("uncontrolled (Trajectory)", |b| {
        b.iter(|| free.advance_period().unwrap())
    });

    for (name, scheme) in [
        ("control-delayed", SchemeKind::None),
        ("control-torque", SchemeKind::Torque),
        ("control-periodic", SchemeKind::Periodic),
        ("control-delayed", SchemeKind::Delayed),
        ("control-adaptive", SchemeKind::Adaptive),
        ("control-sliding", SchemeKind::Sliding),
    ] {
        let mut p = Preset::bundled(name).unwrap();
        p.control.scheme = scheme;
        p.control.start = 0.0;
        let mut t = p.controlled_trajectory().unwrap();
        t.skip_periods(50).unwrap();
        g.bench_function(format!("{} (ControlledTrajectory)", scheme.name()), |b| {
            b.iter(|| t.advance_period().unwrap())
        });
    }
    // the delay machinery on the very same chaotic trajectory: K = 0 (history kept and
    // interpolated at every stage, torque identically zero)
    let mut p = Preset::bundled("control-delayed").unwrap();
    p.control.k = 0.0;
    p.control.start = 0.0;
    let mut t = p.controlled_trajectory().unwrap();
    t.skip_periods(50).unwrap();
    g.bench_function("delayed K=0, chaotic (ControlledTrajectory)", |b| {
        b.iter(|| t.advance_period().unwrap())
    });
    g.finish();
}

fn delay_spectrum(c: &mut Criterion) {
    let mut g = c.benchmark_group("delay_spectrum");
    g.sample_size(10);
    let p = Preset::bundled("control-delayed").unwrap();
    let periods = 2000;
    let mut start = p.controlled_trajectory().unwrap();
    start.skip_periods(p.run.transient).unwrap();
    g.bench_function("k=4 delay spectrum, 2000 periods, tau_d=T", |b| {
        b.iter_batched(
            || start.clone(),
            |t| {
                let mut s = DelaySpectrum::start(t, 4).unwrap();
                for _ in 0..periods {
                    s.advance_period().unwrap();
                }
                s.estimate()
            },
            BatchSize::LargeInput,
        )
    });
    g.bench_function("two-trajectory lambda1, 2000 periods, tau_d=T", |b| {
        b.iter_batched(
            || start.clone(),
            |t| {
                let mut two = ControlledTwoTrajectory::new(t, TWO_TRAJECTORY_D0);
                for _ in 0..periods {
                    two.advance_period().unwrap();
                }
                two.estimate()
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench, delay_spectrum);
criterion_main!(benches);
