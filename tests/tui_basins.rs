//! The basins view (`B`): key handling on `App`, the background computation, zooms, Enter
//! starting the live panes from a cell, and deterministic snapshots of a small completed map.
//!
//! The map of the snapshots is the known split of docs/model.md §4 (docs/basins.md): γ = d = 0,
//! ρ = 1.5, c = 3 — the hanging position is unstable, every cell goes to one of the two tilted
//! equilibria cos β* = −1/(a ρ²), β* = ±2.1598, half the window each.

mod common;

use std::time::Duration;

use common::{insta_settings, screen};
use pendulab::basins::{compute_basins, BasinMap, Grid, Timing, SINK};
use pendulab::preset::Preset;
use pendulab::tui::app::{App, AppOptions, Mode};
use pendulab::tui::basins_map::{cell_of_pixel, layout, settings, MapKey};
use pendulab::tui::basins_view::render::colour;
use pendulab::tui::basins_view::Status;
use pendulab::tui::protocol::Command;
use pendulab::tui::worker::Worker;
use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::layout::Rect;
use ratatui::Terminal;

const SPLIT: &[&str] = &["gamma=0", "d=0", "c=3", "rho=1.5"];

fn split_preset() -> Preset {
    common::preset("chaos", SPLIT)
}

/// The view's own settings on the full window at `grid`, computed synchronously. The wall
/// times are zeroed so the screens are deterministic.
fn split_map(grid: Grid) -> BasinMap {
    let p = split_preset();
    let key = MapKey::new(&p, p.params);
    let full = key.full_window();
    let s = settings(full, full, grid, p.run.steps_per_period);
    let mut map = compute_basins(&key.rk4().unwrap(), p.run.section, &s).unwrap();
    map.timing = Timing::default();
    map
}

/// The dashboard of the split parameters with the basin map already computed (so `B` shows
/// it at once), as a 48×16 screen (small grids for the zooms).
fn app_with_map(grid: Grid, options: AppOptions) -> App {
    let p = split_preset();
    let mut app = App::new(p.clone(), options);
    app.resize(48, 16);
    app.basins_mut().show_map(&p, p.params, split_map(grid));
    app
}

fn press(app: &mut App, code: KeyCode) {
    app.handle_key(KeyEvent::new(code, KeyModifiers::NONE));
}

fn ready(app: &App) -> Option<&BasinMap> {
    match app.basins().status() {
        Status::Ready(m) => Some(m),
        _ => None,
    }
}

#[test]
fn enter_and_leave() {
    let mut app = app_with_map(
        Grid {
            n_beta: 40,
            n_v: 30,
        },
        AppOptions::default(),
    );
    press(&mut app, KeyCode::Char('B'));
    assert_eq!(app.mode(), Mode::Basins);
    // the same parameters: the cached map, nothing recomputed
    assert!(!app.basins().is_computing());
    assert_eq!(ready(&app).unwrap().attractors.len(), 2);
    press(&mut app, KeyCode::Esc);
    assert_eq!(app.mode(), Mode::Dashboard);
    press(&mut app, KeyCode::Char('B'));
    assert_eq!(app.mode(), Mode::Basins);
    press(&mut app, KeyCode::Char('B'));
    assert_eq!(app.mode(), Mode::Dashboard);
    // dashboard keys do nothing in the view: ← moves the cursor, not γ
    press(&mut app, KeyCode::Char('B'));
    let gamma = app.params().gamma;
    press(&mut app, KeyCode::Left);
    assert_eq!(app.params().gamma, gamma);
    assert!(app.take_commands().is_empty());
    press(&mut app, KeyCode::Char('q'));
    assert!(app.should_quit());
}

#[test]
fn cursor_moves_by_display_pixels_and_stays_inside() {
    let mut app = app_with_map(
        Grid {
            n_beta: 40,
            n_v: 30,
        },
        AppOptions::default(),
    );
    press(&mut app, KeyCode::Char('B'));
    let (i0, j0) = app.basins().cursor();
    press(&mut app, KeyCode::Right);
    press(&mut app, KeyCode::Up);
    let (i1, j1) = app.basins().cursor();
    assert!(i1 > i0 && j1 > j0, "{:?} -> {:?}", (i0, j0), (i1, j1));
    press(&mut app, KeyCode::Left);
    press(&mut app, KeyCode::Down);
    assert_eq!(app.basins().cursor(), (i0, j0));
    for _ in 0..200 {
        press(&mut app, KeyCode::Left);
        app.handle_key(KeyEvent::new(KeyCode::Down, KeyModifiers::SHIFT));
    }
    let (i, j) = app.basins().cursor();
    assert!(i <= 1 && j <= 1, "{i}, {j}");
    for _ in 0..200 {
        press(&mut app, KeyCode::Char('L'));
        press(&mut app, KeyCode::Char('K'));
    }
    let (i, j) = app.basins().cursor();
    assert!(i >= 38 && j >= 28 && i < 40 && j < 30, "{i}, {j}");
}

/// Enter sends the cursor cell's centre to the worker, which starts there and ends on the
/// attractor the map gives that cell.
#[test]
fn enter_starts_the_live_panes_from_the_cell() {
    let mut app = app_with_map(
        Grid {
            n_beta: 40,
            n_v: 30,
        },
        AppOptions::default(),
    );
    press(&mut app, KeyCode::Char('B'));
    // a cell well inside the basin of β* > 0: right of the centre, above v = 0
    for _ in 0..6 {
        press(&mut app, KeyCode::Right);
    }
    press(&mut app, KeyCode::Up);
    let (i, j) = app.basins().cursor();
    let map = ready(&app).unwrap().clone();
    let label = map.label_at(i, j);
    assert!(
        !map.boundary()[j * map.grid.n_beta + i],
        "pick a cell off the boundary"
    );
    let x = map.cell_centre(i, j);
    press(&mut app, KeyCode::Enter);
    assert_eq!(app.mode(), Mode::Dashboard);
    let cmds = app.take_commands();
    assert_eq!(cmds, vec![Command::ResetTo(x)]);
    assert_eq!(*app.params(), split_preset().params, "parameters kept");
    assert!(!cmds.iter().any(|c| matches!(c, Command::SetParams(_))));

    let mut w = Worker::new(split_preset(), common::config()).unwrap();
    w.step_periods(3);
    assert!(w.apply(Command::ResetTo(x)));
    let s = w.take_snapshot();
    assert_eq!(s.state, x);
    w.step_periods(300);
    let end = w.take_snapshot().state;
    let target = map.attractors[label as usize].points[0];
    let d = pendulab::analysis::classify::section_distance(end, target);
    assert!(
        d < 1e-3,
        "from {x:?} the trajectory ends at {end:?}, not on {target:?}"
    );
}

#[test]
fn zoom_in_out_and_back() {
    let mut app = app_with_map(
        Grid {
            n_beta: 40,
            n_v: 30,
        },
        AppOptions::default(),
    );
    press(&mut app, KeyCode::Char('B'));
    let full = app.basins().window();
    for _ in 0..5 {
        press(&mut app, KeyCode::Right);
    }
    let point = app.basins().cursor_state();
    press(&mut app, KeyCode::Char('+'));
    let w = app.basins().window();
    assert!((w.beta_max - w.beta_min - 0.5 * (full.beta_max - full.beta_min)).abs() < 1e-12);
    assert!((w.v_max - w.v_min - 0.5 * (full.v_max - full.v_min)).abs() < 1e-12);
    assert!(w.beta_min >= full.beta_min && w.beta_max <= full.beta_max);
    assert!(w.v_min >= full.v_min && w.v_max <= full.v_max);
    assert!((0.5 * (w.beta_min + w.beta_max) - point[0]).abs() < 1e-12);
    assert!(app.basins().is_computing());
    assert!(
        app.wait_background(Duration::from_secs(120)),
        "zoom never finished"
    );
    let zoomed = ready(&app).expect("zoom computed").clone();
    assert_eq!(zoomed.window, w);
    // the zoom's attractors carry the full map's labels (same colours on screen)
    let full_map = app.basins().full_map().unwrap().clone();
    for (a, b) in zoomed.attractors.iter().zip(&full_map.attractors) {
        assert_eq!(a.name(), b.name());
        let d = pendulab::analysis::classify::section_distance(a.points[0], b.points[0]);
        assert!(d < 1e-3);
    }
    // the cursor's point keeps its basin at the finer resolution (it is off the boundary)
    let (i, j) = app.basins().cursor();
    let c = full_map.cell_of(app.basins().cursor_state()).unwrap();
    assert_eq!(zoomed.label_at(i, j), full_map.label_at(c.0, c.1));
    // = zooms again (a quarter), - back out to a half, - to the full map without recomputing
    press(&mut app, KeyCode::Char('='));
    let w4 = app.basins().window();
    assert!((w4.beta_max - w4.beta_min - 0.25 * (full.beta_max - full.beta_min)).abs() < 1e-12);
    press(&mut app, KeyCode::Char('-'));
    let w2 = app.basins().window();
    assert!((w2.beta_max - w2.beta_min - 0.5 * (full.beta_max - full.beta_min)).abs() < 1e-12);
    press(&mut app, KeyCode::Char('-'));
    assert_eq!(app.basins().window(), full);
    assert!(!app.basins().is_computing());
    assert_eq!(ready(&app).unwrap().window, full);
    // 0 from a zoom: the full map at once
    press(&mut app, KeyCode::Char('+'));
    assert_ne!(app.basins().window(), full);
    press(&mut app, KeyCode::Char('0'));
    assert_eq!(app.basins().window(), full);
    assert!(ready(&app).is_some());
    assert!(app.wait_background(Duration::from_secs(120)));
}

/// `B` on fresh parameters computes on a background thread; the view says so meanwhile, a
/// zoom waits for the full map, and the map arrives through `poll`.
#[test]
fn computes_in_the_background() {
    let p = split_preset();
    let mut app = App::new(p, AppOptions::default());
    app.resize(48, 16);
    press(&mut app, KeyCode::Char('B'));
    assert_eq!(app.mode(), Mode::Basins);
    assert!(matches!(app.basins().status(), Status::Computing(_)));
    let grid = app.basins().grid();
    insta_settings().bind(|| {
        insta::assert_snapshot!("basins_computing_80x24", screen(&app, 80, 24));
    });
    let window = app.basins().window();
    press(&mut app, KeyCode::Char('+'));
    assert_eq!(app.basins().window(), window);
    assert!(app.basins().note().unwrap().contains("full map"));
    assert!(
        app.wait_background(Duration::from_secs(120)),
        "never finished"
    );
    let map = ready(&app).expect("map computed");
    assert_eq!(map.grid, grid);
    assert_eq!(map.attractors.len(), 2);
    let beta_star = (-1.0f64 / (0.8 * 1.5 * 1.5)).acos();
    for a in &map.attractors {
        assert_eq!(a.period(), Some(1));
        assert!(
            (a.points[0][0].abs() - beta_star).abs() < 1e-3,
            "{:?}",
            a.points
        );
        assert!((a.basin_fraction - 0.5).abs() < 0.02);
    }
    // leaving and coming back with the same parameters keeps the map
    press(&mut app, KeyCode::Esc);
    press(&mut app, KeyCode::Char('B'));
    assert!(ready(&app).is_some());
    // a parameter change recomputes
    press(&mut app, KeyCode::Esc);
    press(&mut app, KeyCode::Char('j')); // eta
    press(&mut app, KeyCode::Char('j')); // c
    press(&mut app, KeyCode::Right);
    press(&mut app, KeyCode::Char('B'));
    assert!(app.basins().is_computing());
    assert!(app.wait_background(Duration::from_secs(120)));
}

/// The colour of each half of every map character is the colour of the cell it shows.
fn assert_map_colours(app: &App, width: u16, height: u16) {
    let mut t = Terminal::new(TestBackend::new(width, height)).unwrap();
    t.draw(|f| f.render_widget(app, f.area())).unwrap();
    let buf = t.backend().buffer();
    let l = layout(Rect::new(0, 0, width, height));
    let map = ready(app).unwrap();
    let (w, h) = (l.map.width as usize, 2 * l.map.height as usize);
    let mut seen = std::collections::BTreeSet::new();
    for cy in 0..l.map.height {
        for cx in 0..l.map.width {
            let cell = &buf[(l.map.x + cx, l.map.y + cy)];
            if cell.symbol() != "▀" {
                continue; // section point or cursor
            }
            for (py, got) in [(2 * cy as usize, cell.fg), (2 * cy as usize + 1, cell.bg)] {
                let i = cell_of_pixel(cx as usize, w, map.grid.n_beta);
                let j = cell_of_pixel(h - 1 - py, h, map.grid.n_v);
                let label = map.label_at(i, j);
                assert_eq!(got, colour(label), "pixel ({cx}, {py})");
                seen.insert(label);
            }
        }
    }
    assert_eq!(seen.into_iter().collect::<Vec<_>>(), vec![0, 1]);
    assert!(!map.labels.contains(&SINK));
}

#[test]
fn snapshots_of_a_completed_map() {
    let mut app = app_with_map(
        Grid {
            n_beta: 40,
            n_v: 30,
        },
        AppOptions::default(),
    );
    press(&mut app, KeyCode::Char('B'));
    let s80 = screen(&app, 80, 24);
    let s120 = screen(&app, 120, 40);
    // both tilted equilibria are marked, and nothing else
    assert_eq!(
        s80.matches('◆').count(),
        2 + 1,
        "two points and the legend's key"
    );
    assert_eq!(s120.matches('◆').count(), 2 + 1);
    assert!(s120.contains("period-1"));
    assert_map_colours(&app, 80, 24);
    assert_map_colours(&app, 120, 40);
    insta_settings().bind(|| {
        insta::assert_snapshot!("basins_80x24", s80);
        insta::assert_snapshot!("basins_120x40", s120);
    });
    let mut ascii = app_with_map(
        Grid {
            n_beta: 40,
            n_v: 30,
        },
        AppOptions {
            ascii: true,
            ..AppOptions::default()
        },
    );
    press(&mut ascii, KeyCode::Char('B'));
    let s = screen(&ascii, 80, 24);
    assert!(s.is_ascii(), "non-ASCII glyph in --ascii mode");
    assert!(s.contains('A') && s.contains('B') && s.matches('@').count() == 2 + 1);
    insta_settings().bind(|| insta::assert_snapshot!("basins_ascii_80x24", s));
}
