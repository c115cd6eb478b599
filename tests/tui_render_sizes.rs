//! Rendering never panics, at a sampled grid of sizes from 1×1 to 250×80, with and without
//! data, overlays and the time history, in Unicode and ASCII.

mod common;

use common::app_after;
use pendulab::tui::app::{App, AppOptions, Mode};
use pendulab::tui::panes;
use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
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
    basins_view_renders(&mut t);
}

/// The basins view (`B`): a completed map (unicode and ASCII, zoomed, the cursor in a corner),
/// the computing state and a failed computation.
fn basins_view_renders(t: &mut Terminal<TestBackend>) {
    use pendulab::basins::{compute_basins, Grid};
    use pendulab::tui::basins_view::{settings, MapKey};
    let p = common::preset("chaos", &["gamma=0", "d=0", "c=3", "rho=1.5"]);
    let key = MapKey::new(&p, p.params);
    let full = key.full_window();
    let grid = Grid {
        n_beta: 24,
        n_v: 16,
    };
    let s = settings(full, full, grid, p.run.steps_per_period);
    let map = compute_basins(&key.rk4().unwrap(), p.run.section, &s).unwrap();
    for ascii in [false, true] {
        let mut app = App::new(
            p.clone(),
            AppOptions {
                ascii,
                ..AppOptions::default()
            },
        );
        app.basins.show_map(&p, p.params, map.clone());
        app.mode = Mode::Basins;
        render_all(&app, t);
        app.basins.cursor = (grid.n_beta - 1, grid.n_v - 1);
        render_all(&app, t);
    }
    // computing (a zoom on a 1×1 screen has no grid: the view says so instead)
    let mut app = App::new(p.clone(), AppOptions::default());
    app.basins
        .note_screen(ratatui::layout::Rect::new(0, 0, 48, 16));
    app.handle_key(ratatui::crossterm::event::KeyEvent::new(
        ratatui::crossterm::event::KeyCode::Char('B'),
        ratatui::crossterm::event::KeyModifiers::NONE,
    ));
    render_all(&app, t);
    // parameters the section map cannot use (eta_s ≠ eta with d ≠ 0): an error in the view
    let bad = common::preset("chaos", &["eta_s=3"]);
    let mut app = App::new(bad.clone(), AppOptions::default());
    app.basins
        .note_screen(ratatui::layout::Rect::new(0, 0, 48, 16));
    app.basins.open(&bad, bad.params);
    app.mode = Mode::Basins;
    assert!(app.basins.wait(std::time::Duration::from_secs(60)));
    assert!(matches!(
        app.basins.status(),
        pendulab::tui::basins_view::Status::Failed(_)
    ));
    render_all(&app, t);
}

#[test]
fn bifurcation_view_renders_at_any_size() {
    use pendulab::analysis::bifurcation::{run_sweep, Column, Direction};
    let mut t = Terminal::new(TestBackend::new(1, 1)).unwrap();
    let mut app = App::new(
        common::preset("period-doubling", &[]),
        AppOptions {
            background_sweeps: false,
            ..AppOptions::default()
        },
    );
    app.handle_key(KeyEvent::new(KeyCode::Char('D'), KeyModifiers::NONE));
    assert_eq!(app.mode, Mode::Bifurcation);
    // empty, then with every column, then with a column of non-finite points
    render_all(&app, &mut t);
    let spec = app.bifurcation.as_ref().unwrap().spec.clone().unwrap();
    let cols = std::sync::Mutex::new(Vec::new());
    run_sweep(&spec, |c| cols.lock().unwrap().push(c.clone()), None).unwrap();
    let view = app.bifurcation.as_mut().unwrap();
    for c in cols.into_inner().unwrap() {
        view.accept(&c);
    }
    view.accept(&Column {
        index: 3,
        value: view.values[3],
        direction: Direction::Up,
        points: vec![[f64::NAN, 1.0], [1.0, f64::INFINITY], [0.5, 0.5]],
        lambda1: None,
        attractor: None,
        diverged: None,
    });
    for obs in [
        pendulab::plot::Observable::Beta,
        pendulab::plot::Observable::V,
    ] {
        app.bifurcation.as_mut().unwrap().observable = obs;
        app.options.ascii = !app.options.ascii;
        render_all(&app, &mut t);
    }
    // a range that cannot be swept shows the reason, at any size too
    let mut bad = App::new(common::preset("chaos", &[]), AppOptions::default());
    bad.bifurcation = Some(pendulab::tui::bifurcation::BifurcationView::start(
        &bad.preset,
        &bad.params,
        "d",
        5.0,
        pendulab::plot::Observable::Beta,
        false,
    ));
    bad.mode = Mode::Bifurcation;
    render_all(&bad, &mut t);
}
