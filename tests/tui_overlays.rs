//! The IHB orbit overlay (`o`, `O`) and the analysis popup (`a`): key
//! handling on `App`, the orbit against the RK4 trajectory it is drawn on, and snapshots of
//! deterministic states (the worker driven synchronously, the orbit's thread waited for).

mod common;

use std::time::Duration;

use common::{app_after, insta_settings, screen};
use pendulab::model::wrap_angle;
use pendulab::tui::app::{App, AppOptions};
use pendulab::tui::orbit::OrbitState;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

const PERIOD_TWO: &[&str] = &["gamma=1.9"];
/// Far more than a computation takes (< 50 ms for q = 8): only a hang would reach it.
const WAIT: Duration = Duration::from_secs(30);

fn press(app: &mut App, code: KeyCode) {
    app.handle_key(KeyEvent::new(code, KeyModifiers::NONE));
}

fn key(app: &mut App, c: char) {
    press(app, KeyCode::Char(c));
}

/// The period-2 state of the chaos preset at γ = 1.9 with its IHB orbit computed.
fn period_two_with_orbit(options: AppOptions) -> App {
    let mut app = app_after("chaos", PERIOD_TWO, 1500, options);
    assert_eq!(
        app.live()
            .traces()
            .attractor
            .as_ref()
            .and_then(|a| a.period()),
        Some(2)
    );
    key(&mut app, 'o');
    assert_eq!(app.orbit().order(), Some(2), "q from the classification");
    assert!(app.wait_background(WAIT), "the IHB thread did not answer");
    app
}

#[test]
fn orbit_key_follows_the_classification_and_toggles() {
    let mut app = period_two_with_orbit(AppOptions::default());
    let overlay = app.orbit().overlay().expect("a converged orbit");
    assert!(overlay.stability.is_stable(), "{}", overlay.status());
    assert_eq!(overlay.samples.len(), 24);
    let item = app.orbit().status_item().unwrap();
    assert!(item.contains("p2 stable"), "{item}");
    let msg = app.message().cloned().unwrap();
    assert!(!msg.error && msg.text.contains("IHB period-2"), "{msg:?}");
    // the same key hides it and sends nothing to the worker
    app.take_commands();
    key(&mut app, 'o');
    assert!(matches!(app.orbit(), OrbitState::Off));
    assert!(app.take_commands().is_empty());
}

#[test]
fn shift_o_cycles_the_subharmonic_order() {
    // no snapshot yet: no classification, so `o` would take q = 1 and `O` goes on from there
    let mut app = App::new(common::preset("chaos", PERIOD_TWO), AppOptions::default());
    let mut orders = Vec::new();
    for _ in 0..5 {
        key(&mut app, 'O');
        orders.push(app.orbit().order().unwrap());
    }
    assert_eq!(orders, [2, 4, 8, 1, 2]);
    assert!(app.wait_background(WAIT));
    // from the preset's initial state the period-2 orbit converges
    assert_eq!(
        app.orbit().overlay().map(|o| o.orbit.config.subharmonic),
        Some(2)
    );
}

/// The circles sit on the line: the harmonic-balance orbit and the RK4 trajectory of the
/// dashboard agree along the whole recorded steady state (paper Figure 2), to the accuracy of
/// RK4 at 200 steps per period — not merely to a cell of the screen.
#[test]
fn ihb_orbit_matches_the_rk4_trajectory_it_is_drawn_on() {
    let app = period_two_with_orbit(AppOptions::default());
    let orbit = &app.orbit().overlay().unwrap().orbit;
    let ts = app.section_period();
    let taus: Vec<f64> = app.live().traces().phase_tau.iter().copied().collect();
    let points: Vec<(f64, f64)> = app.live().traces().phase.iter().copied().collect();
    let recent = taus.len() - 400;
    // a period-2 orbit found from a state at an odd section time is the other phase
    let best = (0..2)
        .map(|shift| {
            taus[recent..]
                .iter()
                .zip(&points[recent..])
                .map(|(&t, &(b, v))| {
                    let [bh, vh] = orbit.state(t + shift as f64 * ts);
                    wrap_angle(bh - b).abs().max((vh - v).abs())
                })
                .fold(0.0, f64::max)
        })
        .fold(f64::INFINITY, f64::min);
    assert!(best < 1e-5, "max |x_IHB − x_RK4| = {best:e}");
}

#[test]
fn orbit_is_cleared_when_the_parameters_change() {
    let mut app = period_two_with_orbit(AppOptions::default());
    assert!(app.orbit().overlay().is_some());
    press(&mut app, KeyCode::Right); // γ 1.9 → 1.91
    assert_eq!(app.params().gamma, 1.91);
    assert!(matches!(app.orbit(), OrbitState::Off));
    // a computation still running when the parameters change is dropped, and its result
    // never shows up
    key(&mut app, 'o');
    assert!(matches!(app.orbit(), OrbitState::Computing { .. }));
    press(&mut app, KeyCode::Left);
    assert!(matches!(app.orbit(), OrbitState::Off));
    std::thread::sleep(Duration::from_millis(200));
    app.pump();
    assert!(matches!(app.orbit(), OrbitState::Off));
    // an unchanged value (typed again) is no change: the orbit stays
    key(&mut app, 'o');
    assert!(app.wait_background(WAIT));
    assert!(app.orbit().overlay().is_some());
    press(&mut app, KeyCode::Enter);
    for c in "1.9".chars() {
        key(&mut app, c);
    }
    press(&mut app, KeyCode::Enter);
    assert!(app.orbit().overlay().is_some());
    // a preset load is a change
    key(&mut app, 'n');
    assert!(matches!(app.orbit(), OrbitState::Off));
}

/// A period-8 guess taken from the chaotic attractor of chaos-two-frequencies does not
/// converge: the residual is reported in the status bar and over the phase portrait, nothing
/// is drawn, nothing panics; `o` dismisses it.
#[test]
fn non_convergence_shows_the_residual() {
    let mut app = App::new(
        common::preset("chaos-two-frequencies", &[]),
        AppOptions::default(),
    );
    for _ in 0..3 {
        key(&mut app, 'O');
    }
    assert_eq!(app.orbit().order(), Some(8));
    assert!(app.wait_background(WAIT));
    let failure = app.orbit().failure().expect("no convergence").to_string();
    assert!(failure.contains("||R|| = "), "{failure}");
    assert!(app.orbit().overlay().is_none());
    let msg = app.message().cloned().unwrap();
    assert!(
        msg.error
            && msg
                .text
                .starts_with("IHB period-8: harmonic balance did not converge: ||R|| = "),
        "{msg:?}"
    );
    let s = screen(&app, 120, 40);
    assert!(s.contains("IHB p8 failed"), "{s}");
    // the wrapped box over the phase portrait carries the whole reason
    assert!(s.contains("IHB period-8 failed: harmonic balance"), "{s}");
    assert!(s.contains("||R|| = "), "{s}");
    key(&mut app, 'o');
    assert!(matches!(app.orbit(), OrbitState::Off));
}

#[test]
fn analysis_key_opens_recomputes_and_closes() {
    let mut app = App::new(common::preset("chaos", &["d=0"]), AppOptions::default());
    key(&mut app, 'a');
    let s = app.analysis().unwrap().summary.clone().unwrap();
    assert_eq!(s.gamma, 2.1);
    let g = s.gamma_crit.expect("d = 0: Melnikov applies");
    assert!((g - s.c * s.gamma_over_c_crit.unwrap()).abs() < 1e-12);
    // the dashboard keys still work while it is open, and it follows the parameters
    press(&mut app, KeyCode::Right);
    let s = app.analysis().unwrap().summary.clone().unwrap();
    assert_eq!(s.gamma, 2.11);
    // d ≠ 0: no Melnikov threshold, and the popup says why
    for _ in 0..4 {
        key(&mut app, 'j');
    }
    assert_eq!(app.selected_name(), "d");
    press(&mut app, KeyCode::Right);
    let s = app.analysis().unwrap().summary.clone().unwrap();
    assert!(s.gamma_crit.is_none());
    assert!(
        s.notes.iter().any(|n| n.contains("d must be 0")),
        "{:?}",
        s.notes
    );
    // the same key closes it; Esc closes it before it dismisses the message
    key(&mut app, 'a');
    assert!(app.analysis().is_none());
    key(&mut app, 'a');
    assert!(app.message().is_some());
    press(&mut app, KeyCode::Esc);
    assert!(app.analysis().is_none());
    assert!(
        app.message().is_some(),
        "the first Esc only closes the popup"
    );
    press(&mut app, KeyCode::Esc);
    assert!(app.message().is_none());
}

#[test]
fn snapshot_phase_portrait_with_ihb_orbit() {
    let app = period_two_with_orbit(AppOptions::default());
    let s = screen(&app, 120, 40);
    assert!(s.contains('○'));
    insta_settings().bind(|| insta::assert_snapshot!("ihb_overlay_120x40", s));
    let ascii = period_two_with_orbit(AppOptions {
        ascii: true,
        ..AppOptions::default()
    });
    let s = screen(&ascii, 80, 24);
    assert!(s.is_ascii(), "non-ASCII glyph in --ascii mode");
    assert!(s.contains("o IHB p2 stable"));
    insta_settings().bind(|| insta::assert_snapshot!("ihb_overlay_ascii_80x24", s));
}

#[test]
fn snapshot_analysis_popup() {
    let mut app = app_after("upright-spin", &[], 200, AppOptions::default());
    key(&mut app, 'a');
    let s = screen(&app, 120, 40);
    assert!(s.contains("upright stable"));
    insta_settings().bind(|| insta::assert_snapshot!("analysis_upright_spin_120x40", s));
    // 40 periods of chaos amplify rounding differences by e^(0.22·40·Ts) ≈ 1e11 only: the
    // screen does not depend on the last bits of sin/cos
    let mut app = app_after("chaos", &["d=0"], 40, AppOptions::default());
    key(&mut app, 'a');
    let s = screen(&app, 120, 40);
    assert!(s.contains("γ_crit"));
    insta_settings().bind(|| insta::assert_snapshot!("analysis_chaos_d0_120x40", s));
}
