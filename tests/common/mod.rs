//! Shared helpers of the TUI tests: a deterministic dashboard state from the worker's
//! synchronous step function, and rendering into a `TestBackend`.
#![allow(dead_code)]

#[cfg(unix)]
pub mod pty;

use pendulab::preset::Preset;
use pendulab::tui::app::{App, AppOptions};
use pendulab::tui::worker::{Worker, WorkerConfig};
use ratatui::backend::TestBackend;
use ratatui::Terminal;

/// Worker settings for tests: a spectrum every 300 periods (no wall clock involved).
pub fn config() -> WorkerConfig {
    WorkerConfig {
        spectrum_every_periods: Some(300),
        ..WorkerConfig::default()
    }
}

/// The preset with `sets` applied.
pub fn preset(name: &str, sets: &[&str]) -> Preset {
    let mut p = Preset::load(name).unwrap();
    p.apply_overrides(sets).unwrap();
    p
}

/// An App fed by a worker driven synchronously for `periods` section periods.
pub fn app_after(name: &str, sets: &[&str], periods: usize, options: AppOptions) -> App {
    let p = preset(name, sets);
    let mut w = Worker::new(p.clone(), config()).unwrap();
    let mut app = App::new(p, options);
    // several snapshots, as the thread would send them
    let chunks = 5;
    for i in 0..chunks {
        w.step_periods(periods / chunks + if i == 0 { periods % chunks } else { 0 });
        app.apply(w.take_snapshot());
    }
    app
}

/// The screen as text, one line per row.
pub fn screen(app: &App, width: u16, height: u16) -> String {
    let mut t = Terminal::new(TestBackend::new(width, height)).unwrap();
    t.draw(|f| f.render_widget(app, f.area())).unwrap();
    buffer_text(t.backend().buffer())
}

/// A buffer's symbols as text, one line per row (what a terminal without colour shows).
pub fn buffer_text(buf: &ratatui::buffer::Buffer) -> String {
    let mut out = String::new();
    for y in 0..buf.area.height {
        for x in 0..buf.area.width {
            out.push_str(buf[(x, y)].symbol());
        }
        out.push('\n');
    }
    out
}

/// insta settings writing into the top-level `snapshots/` directory.
pub fn insta_settings() -> insta::Settings {
    let mut s = insta::Settings::clone_current();
    s.set_snapshot_path(concat!(env!("CARGO_MANIFEST_DIR"), "/snapshots"));
    s.set_prepend_module_to_snapshot(false);
    s
}
