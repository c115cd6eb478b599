//! Whole-screen snapshots of the dashboard for deterministic states: the worker's step
//! function driven synchronously, no wall-clock values (rates and fps are only measured by the
//! event loop, so they render as "–" here). The main state is γ = 1.9, a stable period-2
//! rotation: it does not amplify rounding differences between machines the way a chaotic
//! trajectory would.

mod common;

use common::{app_after, insta_settings, screen};
use pendulab::tui::app::{App, AppOptions, Mode};
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

fn press(app: &mut App, code: KeyCode) {
    app.handle_key(KeyEvent::new(code, KeyModifiers::NONE));
}

const PERIOD_TWO: &[&str] = &["gamma=1.9"];

#[test]
fn dashboard_at_three_sizes() {
    let app = app_after("chaos", PERIOD_TWO, 1500, AppOptions::default());
    // the state is what the frames claim: classified period-2 from the section points
    assert_eq!(
        app.live()
            .traces()
            .attractor
            .as_ref()
            .and_then(|a| a.period()),
        Some(2)
    );
    insta_settings().bind(|| {
        insta::assert_snapshot!("dashboard_120x40", screen(&app, 120, 40));
        insta::assert_snapshot!("dashboard_80x24", screen(&app, 80, 24));
        insta::assert_snapshot!("dashboard_60x20", screen(&app, 60, 20));
    });
}

#[test]
fn help_overlay_and_time_history() {
    let mut app = app_after("chaos", PERIOD_TWO, 600, AppOptions::default());
    press(&mut app, KeyCode::Char('?'));
    assert_eq!(app.mode(), Mode::Help);
    insta_settings().bind(|| {
        insta::assert_snapshot!("help_overlay_120x40", screen(&app, 120, 40));
    });
    press(&mut app, KeyCode::Esc);
    assert_eq!(app.mode(), Mode::Dashboard);
    press(&mut app, KeyCode::Char('b'));
    assert!(app.dashboard().show_history());
    insta_settings().bind(|| {
        insta::assert_snapshot!("time_history_120x40", screen(&app, 120, 40));
    });
}

#[test]
fn too_small_message() {
    let app = app_after("chaos", PERIOD_TWO, 10, AppOptions::default());
    let s = screen(&app, 40, 12);
    assert!(s.contains("terminal too small"));
    insta_settings().bind(|| insta::assert_snapshot!("too_small_40x12", s));
}

#[test]
fn divergence_message() {
    // a support acceleration of 1e12 g: RK4 at 200 steps per period blows up in the first period
    let app = app_after("chaos", &["gamma=1e12"], 5, AppOptions::default());
    assert!(matches!(
        app.live().run_state(),
        pendulab::tui::live::RunState::Diverged(_)
    ));
    insta_settings().bind(|| insta::assert_snapshot!("divergence_80x24", screen(&app, 80, 24)));
}

#[test]
fn ascii_mode_has_no_unicode() {
    let app = app_after(
        "chaos",
        PERIOD_TWO,
        600,
        AppOptions {
            ascii: true,
            ..AppOptions::default()
        },
    );
    let s = screen(&app, 80, 24);
    assert!(s.is_ascii(), "non-ASCII glyph in --ascii mode");
    insta_settings().bind(|| insta::assert_snapshot!("ascii_80x24", s));
}
