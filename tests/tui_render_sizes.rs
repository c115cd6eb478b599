//! Rendering never panics, at a sampled grid of sizes from 1×1 to 250×80, with and without
//! data, overlays and the time history, in Unicode and ASCII.

mod common;

use common::app_after;
use pendulab::tui::app::{App, AppOptions, Mode};
use pendulab::tui::panes;
use ratatui::backend::TestBackend;
use ratatui::Terminal;

fn sizes() -> Vec<(u16, u16)> {
    let widths = [
        1u16, 2, 3, 5, 8, 13, 21, 34, 47, 48, 49, 55, 60, 75, 76, 89, 109, 110, 144, 200, 250,
    ];
    let heights = [1u16, 2, 3, 4, 5, 8, 13, 15, 16, 17, 20, 24, 30, 40, 55, 80];
    widths
        .iter()
        .flat_map(|w| heights.iter().map(move |h| (*w, *h)))
        .collect()
}

fn render_all(app: &App, t: &mut Terminal<TestBackend>) {
    for (w, h) in sizes() {
        t.backend_mut().resize(w, h);
        t.draw(|f| panes::render(app, f)).unwrap();
    }
}

#[test]
fn any_size_renders() {
    let mut t = Terminal::new(TestBackend::new(1, 1)).unwrap();
    let empty = App::new(common::preset("chaos", &[]), AppOptions::default());
    render_all(&empty, &mut t);
    let mut app = app_after("chaos", &[], 400, AppOptions::default());
    for mode in [
        Mode::Dashboard,
        Mode::Help { scroll: 99 },
        Mode::Picker { index: 3 },
        Mode::Input {
            buffer: "2.0".into(),
        },
    ] {
        app.mode = mode;
        app.show_history = !app.show_history;
        render_all(&app, &mut t);
    }
    let ascii = app_after(
        "chaos",
        &["gamma=1e12"],
        3,
        AppOptions {
            ascii: true,
            ..AppOptions::default()
        },
    );
    render_all(&ascii, &mut t);
}
