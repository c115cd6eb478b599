//! A dashboard pane full screen (F1–F4): its own zoom, the keys that move it, the wheel zooming
//! about the pointer, Esc back; a snapshot of the zoomed phase portrait of a period-2 rotation.

mod common;

use common::{app_after, insta_settings, screen};
use pendulab::tui::app::{AppOptions, Mode};
use pendulab::tui::fullscreen::FullPane;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers, MouseEvent, MouseEventKind};

fn key(code: KeyCode) -> KeyEvent {
    KeyEvent::new(code, KeyModifiers::NONE)
}

#[test]
fn each_pane_full_screen_and_back() {
    let mut app = app_after("chaos", &["gamma=1.9"], 600, AppOptions::default());
    app.resize(120, 40);
    for (n, pane, title) in [
        (1, FullPane::Phase, "Phase portrait"),
        (2, FullPane::Section, "Poincaré map"),
        (3, FullPane::Spectrum, "Spectrum"),
        (4, FullPane::Lyapunov, "λ1"),
    ] {
        app.handle_key(key(KeyCode::F(n)));
        assert_eq!(app.mode(), Mode::Fullscreen);
        assert_eq!(app.dashboard().fullscreen().pane(), pane);
        let s = screen(&app, 120, 40);
        assert!(s.contains(title), "F{n}: {title} missing\n{s}");
        // the pane alone: none of the others' titles
        assert!(!s.contains("Parameters"), "F{n} shows the panel\n{s}");
        app.handle_key(key(KeyCode::Esc));
        assert_eq!(app.mode(), Mode::Dashboard);
    }
}

#[test]
fn zoomed_portrait_snapshot() {
    let mut app = app_after("chaos", &["gamma=1.9"], 1500, AppOptions::default());
    app.resize(120, 40);
    app.handle_key(key(KeyCode::F(1)));
    let plain = screen(&app, 120, 40);
    app.handle_key(key(KeyCode::Char('+')));
    app.handle_key(key(KeyCode::Char('+')));
    let z = app.dashboard().fullscreen().zoom();
    assert!((z.factor - 2.25).abs() < 1e-12);
    let zoomed = screen(&app, 120, 40);
    assert_ne!(plain, zoomed);
    insta_settings().bind(|| insta::assert_snapshot!("fullscreen_phase_zoomed_120x40", zoomed));
    // pan and back: the same view again
    app.handle_key(key(KeyCode::Left));
    app.handle_key(key(KeyCode::Right));
    assert_eq!(screen(&app, 120, 40), zoomed);
    app.handle_key(key(KeyCode::Char('0')));
    assert_eq!(screen(&app, 120, 40), plain);
}

#[test]
fn wheel_zooms_about_the_pointer() {
    let mut app = app_after("chaos", &["gamma=1.9"], 300, AppOptions::default());
    app.resize(120, 40);
    app.handle_key(key(KeyCode::F(1)));
    let wheel = |kind, column, row| MouseEvent {
        kind,
        column,
        row,
        modifiers: KeyModifiers::NONE,
    };
    app.handle_mouse(wheel(MouseEventKind::ScrollUp, 30, 10));
    let z = app.dashboard().fullscreen().zoom();
    assert!(z.factor > 1.0);
    // the pointer was left of and above the centre: the view moved that way
    assert!(z.center[0] < 0.0 && z.center[1] > 0.0, "{z:?}");
    app.handle_mouse(wheel(MouseEventKind::ScrollDown, 30, 10));
    let z = app.dashboard().fullscreen().zoom();
    assert!(
        (z.factor - 1.0).abs() < 1e-12 && z.center[0].abs() < 1e-12,
        "{z:?}"
    );
}

#[test]
fn full_screen_and_many_trajectories_render_at_any_size() {
    let mut app = app_after("chaos", &["gamma=1.9"], 200, AppOptions::default());
    let mut t = ratatui::Terminal::new(ratatui::backend::TestBackend::new(1, 1)).unwrap();
    let sizes = [
        (1u16, 1u16),
        (3, 2),
        (20, 5),
        (47, 15),
        (48, 16),
        (60, 20),
        (120, 40),
        (250, 80),
    ];
    let mut draw_all = |app: &pendulab::tui::app::App| {
        for (w, h) in sizes {
            t.backend_mut().resize(w, h);
            t.draw(|f| f.render_widget(app, f.area())).unwrap();
        }
    };
    for n in 1..=4 {
        app.handle_key(key(KeyCode::F(n)));
        for _ in 0..12 {
            app.handle_key(key(KeyCode::Char('+')));
        }
        draw_all(&app);
        app.handle_key(key(KeyCode::Esc));
    }
    app.handle_key(key(KeyCode::Char('m')));
    app.handle_key(key(KeyCode::Char('M')));
    draw_all(&app);
}
