//! The dashboard worker with each control scheme on against the uncontrolled worker, on the
//! same preset (control-*, control from τ = 0), at the unlimited-speed policy (10 of every 320
//! periods replayed or sampled for display, a snapshot every 64 periods). The controlled worker
//! integrates the controlled system and its exponents, the state and its tangents in one pass
//! of the stepper: Benettin with the law's Jacobian (torque, periodic, sliding), Benettin on the
//! discretised history with four tangent functions (delayed), two trajectories over (β, v, μ)
//! stepped as a pair (adaptive).

use criterion::{criterion_group, criterion_main, Criterion};
use pendulab::control::ControlSpec;
use pendulab::preset::Preset;
use pendulab::tui::worker::thread::records_at_unlimited;
use pendulab::tui::worker::{Worker, WorkerConfig};

fn run_320(w: &mut Worker, cycle: &mut u64) {
    for _ in 0..320 {
        w.step_period(records_at_unlimited(*cycle));
        *cycle += 1;
        if cycle.is_multiple_of(64) {
            std::hint::black_box(w.take_snapshot());
        }
    }
}

fn controlled_worker(c: &mut Criterion) {
    let mut g = c.benchmark_group("320 periods, TUI worker");
    g.sample_size(10);
    let mut plain = Preset::load("control-torque").unwrap();
    plain.control = ControlSpec::default();
    let mut runs = vec![("uncontrolled (control-torque, none)".to_string(), plain)];
    for scheme in ["torque", "periodic", "delayed", "adaptive", "sliding"] {
        let mut p = Preset::load(&format!("control-{scheme}")).unwrap();
        p.apply_overrides(&["control.start=0"]).unwrap();
        runs.push((format!("control-{scheme}"), p));
    }
    for (name, p) in runs {
        let mut w = Worker::new(p, WorkerConfig::default()).unwrap();
        // past the settling transient, so the exponents accumulate in the measured periods
        w.step_periods(40);
        let mut cycle = 0u64;
        g.bench_function(name, |bench| bench.iter(|| run_320(&mut w, &mut cycle)));
    }
    g.finish();
}

criterion_group!(benches, controlled_worker);
criterion_main!(benches);
