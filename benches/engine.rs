//! Core engine throughput: RK4 steps (state only, state + tangent), single thread, and the
//! whole `lyapunov --preset chaos --periods 2000` computation.
//! Run: cargo bench --bench engine

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use pendulab::analysis::lyapunov_spectrum;
use pendulab::integrate::{NoTorque, Trajectory};
use pendulab::preset::Preset;
use std::hint::black_box;

const STEPS: u64 = 20_000;

fn rk4_steps(c: &mut Criterion) {
    let p = Preset::bundled("chaos").unwrap();
    let rk = p.rk4().unwrap();
    let mut g = c.benchmark_group("rk4");
    g.throughput(Throughput::Elements(STEPS));
    g.bench_function("state", |b| {
        b.iter(|| {
            let mut x = p.x0;
            for k in 0..STEPS {
                x = rk.step(k, x, &NoTorque);
            }
            black_box(x)
        })
    });
    g.bench_function("state+tangent", |b| {
        b.iter(|| {
            let mut x = p.x0;
            let mut w = [[1.0, 0.0], [0.0, 1.0]];
            for k in 0..STEPS {
                (x, w) = rk.step_tangent(k, x, w);
            }
            black_box((x, w))
        })
    });
    g.bench_function("trajectory.advance (checked)", |b| {
        b.iter(|| {
            let mut t = Trajectory::new(rk.clone(), p.x0);
            t.advance(STEPS as usize).unwrap();
            black_box(t.x)
        })
    });
    g.finish();
}

fn lyapunov_chaos(c: &mut Criterion) {
    let p = Preset::bundled("chaos").unwrap();
    let mut g = c.benchmark_group("lyapunov");
    g.sample_size(10);
    g.bench_function("chaos, 500 transient + 2000 periods", |b| {
        b.iter(|| black_box(lyapunov_spectrum(p.rk4().unwrap(), p.x0, 500, 2000).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, rk4_steps, lyapunov_chaos);
criterion_main!(benches);
