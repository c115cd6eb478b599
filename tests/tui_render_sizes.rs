//! Rendering never panics, at a sampled grid of sizes from 1×1 to 250×80, with and without
//! data, overlays and the time history, in Unicode and ASCII.

mod common;

use common::app_after;
use pendulab::tui::app::{App, AppOptions, Mode};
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

fn press(app: &mut App, code: KeyCode) {
    app.handle_key(KeyEvent::new(code, KeyModifiers::NONE));
}

fn render_all(app: &App, t: &mut Terminal<TestBackend>) {
    for (w, h) in sizes() {
        t.backend_mut().resize(w, h);
        t.draw(|f| f.render_widget(app, f.area())).unwrap();
    }
}

#[test]
fn any_size_renders() {
    let mut t = Terminal::new(TestBackend::new(1, 1)).unwrap();
    let empty = App::new(common::preset("chaos", &[]), AppOptions::default());
    render_all(&empty, &mut t);
    let mut app = app_after("chaos", &[], 400, AppOptions::default());
    // the dashboard with the time history, the help scrolled to its end without it, the
    // picker three entries down with it, typing "2.0" without it
    press(&mut app, KeyCode::Char('b'));
    assert!(app.dashboard().show_history());
    render_all(&app, &mut t);
    press(&mut app, KeyCode::Char('b'));
    press(&mut app, KeyCode::Char('?'));
    for _ in 0..pendulab::tui::help::lines().len() {
        press(&mut app, KeyCode::Down);
    }
    // scrolling stops at the last line (before any resize the help knows no screen height)
    let last = pendulab::tui::help::lines().len() - 1;
    assert_eq!((app.mode(), app.help().scroll()), (Mode::Help, last));
    render_all(&app, &mut t);
    press(&mut app, KeyCode::Esc);
    press(&mut app, KeyCode::Char('b'));
    press(&mut app, KeyCode::Char('p'));
    for _ in 0..3 {
        press(&mut app, KeyCode::Down);
    }
    assert_eq!(app.mode(), Mode::Picker);
    render_all(&app, &mut t);
    press(&mut app, KeyCode::Esc);
    press(&mut app, KeyCode::Char('b'));
    press(&mut app, KeyCode::Enter);
    for c in "2.0".chars() {
        press(&mut app, KeyCode::Char(c));
    }
    assert_eq!(app.mode(), Mode::Input);
    assert_eq!(app.editor().typing(), Some("2.0"));
    assert!(!app.dashboard().show_history());
    render_all(&app, &mut t);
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
    use pendulab::tui::basins_map::{settings, MapKey};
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
        app.basins_mut().show_map(&p, p.params, map.clone());
        press(&mut app, KeyCode::Char('B'));
        assert_eq!(app.mode(), Mode::Basins);
        assert!(
            !app.basins().is_computing(),
            "the map shown is of these parameters"
        );
        render_all(&app, t);
        app.basins_mut().set_cursor((grid.n_beta - 1, grid.n_v - 1));
        render_all(&app, t);
    }
    // computing (a zoom on a 1×1 screen has no grid: the view says so instead)
    let mut app = App::new(p.clone(), AppOptions::default());
    app.resize(48, 16);
    press(&mut app, KeyCode::Char('B'));
    render_all(&app, t);
    // parameters the section map cannot use (eta_s ≠ eta with d ≠ 0): an error in the view
    let bad = common::preset("chaos", &["eta_s=3"]);
    let mut app = App::new(bad.clone(), AppOptions::default());
    app.resize(48, 16);
    press(&mut app, KeyCode::Char('B'));
    assert_eq!(app.mode(), Mode::Basins);
    assert!(app.wait_background(std::time::Duration::from_secs(60)));
    assert!(matches!(
        app.basins().status(),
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
    press(&mut app, KeyCode::Char('D'));
    assert_eq!(app.mode(), Mode::Bifurcation);
    // empty, then with every column, then with a column of non-finite points
    render_all(&app, &mut t);
    let spec = app.bifurcation().unwrap().spec().cloned().unwrap();
    let cols = std::sync::Mutex::new(Vec::new());
    run_sweep(&spec, |c| cols.lock().unwrap().push(c.clone()), None).unwrap();
    let view = app.bifurcation_mut().unwrap();
    for c in cols.into_inner().unwrap() {
        view.accept(&c);
    }
    view.accept(&Column {
        index: 3,
        value: view.values()[3],
        direction: Direction::Up,
        points: vec![[f64::NAN, 1.0], [1.0, f64::INFINITY], [0.5, 0.5]],
        lambda1: None,
        attractor: None,
        diverged: None,
    });
    for obs in [
        pendulab::analysis::Observable::Beta,
        pendulab::analysis::Observable::V,
    ] {
        if app.bifurcation().unwrap().observable() != obs {
            press(&mut app, KeyCode::Char('o'));
        }
        assert_eq!(app.bifurcation().unwrap().observable(), obs);
        app.set_ascii(!app.options().ascii);
        render_all(&app, &mut t);
    }
    // a range that cannot be swept shows the reason, at any size too: d = 0.2, its range
    // widened until neither side stays in 0 ≤ d < 1
    let mut bad = App::new(
        common::preset("chaos", &[]),
        AppOptions {
            background_sweeps: false,
            ..AppOptions::default()
        },
    );
    for _ in 0..4 {
        press(&mut bad, KeyCode::Down);
    }
    assert_eq!(bad.selected_name(), "d");
    press(&mut bad, KeyCode::Char('D'));
    for _ in 0..20 {
        if matches!(
            bad.bifurcation().unwrap().status(),
            pendulab::tui::bifurcation::SweepStatus::Failed(_)
        ) {
            break;
        }
        press(&mut bad, KeyCode::Char('-'));
    }
    assert!(matches!(
        bad.bifurcation().unwrap().status(),
        pendulab::tui::bifurcation::SweepStatus::Failed(_)
    ));
    assert_eq!(bad.mode(), Mode::Bifurcation);
    render_all(&bad, &mut t);
}
