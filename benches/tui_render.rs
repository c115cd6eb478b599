//! One dashboard frame at 200×60 with 20 000 phase samples and 5 000 section points (the
//! chaotic preset, so the phase lines cover the whole attractor): target < 5 ms.
//! Also: the same frame with eight trajectories in the many-trajectories mode (< 5 ms), and
//! that mode's worker against the bare ensemble (within 80 % per trajectory).
//! `cargo bench --bench tui_render`

use criterion::{criterion_group, criterion_main, Criterion};
use pendulab::preset::Preset;
use pendulab::tui::app::{App, AppOptions};
use pendulab::tui::worker::{Worker, WorkerConfig};
use ratatui::backend::TestBackend;
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::widgets::Widget;
use ratatui::Terminal;

fn loaded_app(ascii: bool) -> App {
    let p = Preset::load("chaos").unwrap();
    let mut w = Worker::new(
        p.clone(),
        WorkerConfig {
            spectrum_every_periods: Some(1000),
            ..WorkerConfig::default()
        },
    )
    .unwrap();
    let mut app = App::new(
        p,
        AppOptions {
            ascii,
            ..AppOptions::default()
        },
    );
    // 20 settling periods, then 5 000 section points; the last 1 000 periods fill the
    // 20 000-sample phase ring
    for _ in 0..10 {
        w.step_periods(502);
        app.apply(w.take_snapshot());
    }
    assert_eq!(app.live().traces().phase.len(), 20_000);
    assert_eq!(app.live().traces().section.len(), 5_000);
    app
}

fn frame(c: &mut Criterion) {
    let app = loaded_app(false);
    let area = Rect::new(0, 0, 200, 60);
    let mut buf = Buffer::empty(area);
    c.bench_function("render 200x60, 20k phase + 5k section points", |b| {
        b.iter(|| {
            buf.reset();
            (&app).render(area, &mut buf);
        })
    });
    let mut t = Terminal::new(TestBackend::new(200, 60)).unwrap();
    c.bench_function("terminal.draw 200x60 (render + diff)", |b| {
        b.iter(|| {
            t.draw(|f| f.render_widget(&app, f.area())).unwrap();
        })
    });
    let ascii = loaded_app(true);
    c.bench_function("render 200x60 --ascii", |b| {
        b.iter(|| {
            buf.reset();
            (&ascii).render(area, &mut buf);
        })
    });
}

/// The worker's own overhead at unlimited speed (replaying 10 of every 320 periods for the
/// display, section points, running exponents, a snapshot every 64 periods) against bare
/// Benettin periods, interleaved by criterion on the same machine.
fn worker_overhead(c: &mut Criterion) {
    use pendulab::analysis::Benettin;
    use pendulab::tui::worker::thread::records_at_unlimited;
    let p = Preset::load("chaos").unwrap();
    let mut g = c.benchmark_group("320 periods, chaos");
    g.sample_size(20);
    let mut b = Benettin::new(p.trajectory().unwrap());
    g.bench_function("headless Benettin", |bench| {
        bench.iter(|| {
            for _ in 0..320 {
                b.advance_period().unwrap();
            }
        })
    });
    let mut w = Worker::new(p.clone(), WorkerConfig::default()).unwrap();
    let mut cycle = 0u64;
    g.bench_function("TUI worker, unlimited-speed policy", |bench| {
        bench.iter(|| {
            for _ in 0..320 {
                w.step_period(records_at_unlimited(cycle));
                cycle += 1;
                if cycle.is_multiple_of(64) {
                    std::hint::black_box(w.take_snapshot());
                }
            }
        })
    });
    g.finish();
}

/// Eight starts spread over the chaotic attractor's box.
fn eight_starts() -> Vec<[f64; 2]> {
    (0..8)
        .map(|k| [-3.0 + 0.8 * k as f64, if k % 2 == 0 { 1.5 } else { -1.5 }])
        .collect()
}

/// The worker in the many-trajectories mode with eight trajectories.
fn multi_worker(p: &Preset) -> Worker {
    use pendulab::tui::protocol::Command;
    let mut w = Worker::new(p.clone(), WorkerConfig::default()).unwrap();
    w.apply(Command::SetMulti(true));
    w.apply(Command::MultiClear);
    for x in eight_starts() {
        w.apply(Command::MultiAdd(x));
    }
    w
}

/// One frame at 200×60 in the many-trajectories mode, eight trajectories with full buffers.
fn multi_frame(c: &mut Criterion) {
    let p = Preset::load("chaos").unwrap();
    let mut w = multi_worker(&p);
    let mut app = App::new(p, AppOptions::default());
    app.handle_key(ratatui::crossterm::event::KeyEvent::new(
        ratatui::crossterm::event::KeyCode::Char('m'),
        ratatui::crossterm::event::KeyModifiers::NONE,
    ));
    app.take_commands();
    for _ in 0..10 {
        w.step_periods(500);
        app.apply(w.take_snapshot());
    }
    let lanes = &app.live().traces().multi.lanes;
    assert_eq!(lanes.len(), 8);
    let area = Rect::new(0, 0, 200, 60);
    let mut buf = Buffer::empty(area);
    c.bench_function("render 200x60, 8 trajectories", |b| {
        b.iter(|| {
            buf.reset();
            (&app).render(area, &mut buf);
        })
    });
}

/// Eight trajectories for 320 periods: the bare ensemble against the worker's
/// many-trajectories mode at the unlimited-speed policy (display replays, section points, λ1
/// by shadow lanes, a snapshot every 64 periods), interleaved by criterion.
fn multi_worker_speed(c: &mut Criterion) {
    use pendulab::integrate::ensemble::Ensemble;
    use pendulab::model::Model;
    use pendulab::tui::worker::thread::records_at_unlimited;
    let p = Preset::load("chaos").unwrap();
    let mut g = c.benchmark_group("320 periods, 8 trajectories, chaos");
    g.sample_size(20);
    let models = vec![Model::new(p.params).unwrap(); 8];
    let mut e = Ensemble::new(
        &models,
        &eight_starts(),
        p.run.section,
        p.run.steps_per_period,
        p.run.tau0,
    )
    .unwrap();
    g.bench_function("headless ensemble", |bench| {
        bench.iter(|| {
            for _ in 0..320 {
                e.advance_period();
            }
        })
    });
    let mut w = multi_worker(&p);
    let mut cycle = 0u64;
    g.bench_function("TUI worker, many-trajectories mode", |bench| {
        bench.iter(|| {
            for _ in 0..320 {
                w.step_period(records_at_unlimited(cycle));
                cycle += 1;
                if cycle.is_multiple_of(64) {
                    std::hint::black_box(w.take_snapshot());
                }
            }
        })
    });
    g.finish();
}

criterion_group!(
    benches,
    frame,
    worker_overhead,
    multi_frame,
    multi_worker_speed
);
criterion_main!(benches);
