//! One dashboard frame at 200×60 with 20 000 phase samples and 5 000 section points (the
//! chaotic preset, so the phase lines cover the whole attractor): target < 5 ms.
//! `cargo bench --bench tui_render`

use criterion::{criterion_group, criterion_main, Criterion};
use pendulab::preset::Preset;
use pendulab::tui::app::{App, AppOptions};
use pendulab::tui::panes;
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
    assert_eq!(app.phase.len(), 20_000);
    assert_eq!(app.section.len(), 5_000);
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
            t.draw(|f| panes::render(&app, f)).unwrap();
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

criterion_group!(benches, frame);
criterion_main!(benches);
