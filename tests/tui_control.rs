//! Chaos control on the dashboard: the scheme keys and the control parameters on `App` (no
//! terminal, no thread), and the worker integrating the controlled system, driven
//! synchronously.

mod common;

use pendulab::analysis::Attractor;
use pendulab::control::{ControlSpec, SchemeKind};
use pendulab::tui::app::{App, AppOptions, Mode};
use pendulab::tui::protocol::Command;
use pendulab::tui::worker::Worker;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

fn press(app: &mut App, code: KeyCode) {
    app.handle_key(KeyEvent::new(code, KeyModifiers::NONE));
}

fn chars(app: &mut App, s: &str) {
    for c in s.chars() {
        press(app, KeyCode::Char(c));
    }
}

fn last_control(cmds: &[Command]) -> Option<ControlSpec> {
    cmds.iter().rev().find_map(|c| match c {
        Command::SetControl(s) => Some((**s).clone()),
        _ => None,
    })
}

/// Select the control key `key` by moving down from the first model parameter.
fn select_control_key(app: &mut App, key: &str) {
    for _ in 0..40 {
        if app.editor().selected_control_key() == Some(key) {
            return;
        }
        press(app, KeyCode::Down);
    }
    panic!(
        "control key {key} not reachable; keys {:?}",
        app.editor().control_keys()
    );
}

#[test]
fn scheme_keys_select_and_toggle() {
    let mut a = App::new(common::preset("chaos", &[]), AppOptions::default());
    assert!(!a.editor().control().is_active());
    // t with nothing selected says what to do and sends nothing
    press(&mut a, KeyCode::Char('t'));
    assert!(a.message().unwrap().error);
    assert!(a.take_commands().is_empty());
    // 2 = constant torque, on at once
    press(&mut a, KeyCode::Char('2'));
    let spec = last_control(&a.take_commands()).expect("a SetControl command");
    assert_eq!(spec.scheme, SchemeKind::Torque);
    assert!(a.editor().control_on());
    // t switches it off (the worker gets scheme none, the panel keeps torque's values) and on
    press(&mut a, KeyCode::Char('t'));
    assert_eq!(
        last_control(&a.take_commands()).unwrap().scheme,
        SchemeKind::None
    );
    assert_eq!(a.editor().control().scheme, SchemeKind::Torque);
    press(&mut a, KeyCode::Char('t'));
    assert_eq!(
        last_control(&a.take_commands()).unwrap().scheme,
        SchemeKind::Torque
    );
    // 5 = adaptive gets a level target so it can run; 1 = none switches off
    press(&mut a, KeyCode::Char('5'));
    let spec = last_control(&a.take_commands()).unwrap();
    assert_eq!(spec.scheme, SchemeKind::Adaptive);
    assert!(spec.validate().is_ok());
    press(&mut a, KeyCode::Char('1'));
    assert_eq!(
        last_control(&a.take_commands()).unwrap().scheme,
        SchemeKind::None
    );
    assert!(!a.editor().control_on());
}

#[test]
fn control_parameters_are_edited_like_model_parameters() {
    let mut a = App::new(common::preset("control-torque", &[]), AppOptions::default());
    // the preset starts with its control
    assert_eq!(a.editor().control().scheme, SchemeKind::Torque);
    assert!(a.editor().control_on());
    assert_eq!(a.editor().control_keys(), vec!["start", "T0"]);
    select_control_key(&mut a, "T0");
    assert_eq!(a.editor().selected_label(), "control.T0");
    let t0 = a.editor().control().t0;
    // → adds one step (0.01), ] makes the step larger
    press(&mut a, KeyCode::Right);
    assert!((a.editor().control().t0 - (t0 + 0.01)).abs() < 1e-12);
    assert_eq!(
        last_control(&a.take_commands()).unwrap().t0,
        a.editor().control().t0
    );
    press(&mut a, KeyCode::Char(']'));
    assert_eq!(a.editor().control_step("T0"), 0.1);
    // Enter, type a value, Enter
    press(&mut a, KeyCode::Enter);
    chars(&mut a, "0.5");
    press(&mut a, KeyCode::Enter);
    assert_eq!(a.mode(), Mode::Dashboard);
    assert_eq!(a.editor().control().t0, 0.5);
    assert_eq!(last_control(&a.take_commands()).unwrap().t0, 0.5);
    // the selection wraps from the last control key to the first model parameter
    press(&mut a, KeyCode::Down);
    assert_eq!(a.editor().selected_control_key(), None);
    assert_eq!(a.selected_name(), "gamma");
}

#[test]
fn bad_control_values_change_nothing() {
    let mut a = App::new(
        common::preset("control-delayed", &[]),
        AppOptions::default(),
    );
    select_control_key(&mut a, "tau_d");
    let before = a.editor().control().clone();
    // τd = 0 is refused with the field named, and the typing stays open
    press(&mut a, KeyCode::Enter);
    chars(&mut a, "0");
    press(&mut a, KeyCode::Enter);
    let m = a.message().cloned().unwrap();
    assert!(m.error && m.text.contains("tau_d"), "{}", m.text);
    assert!(a.mode() == Mode::Input);
    assert_eq!(*a.editor().control(), before);
    assert!(a.take_commands().is_empty());
    // a word is fine for τd: 2T
    press(&mut a, KeyCode::Esc);
    press(&mut a, KeyCode::Enter);
    chars(&mut a, "2T");
    press(&mut a, KeyCode::Enter);
    assert_eq!(
        a.editor().control().tau_d,
        pendulab::control::Delay::Periods(2.0)
    );
    // K = nan is refused
    select_control_key(&mut a, "K");
    let before = a.editor().control().clone();
    press(&mut a, KeyCode::Enter);
    chars(&mut a, "nan");
    press(&mut a, KeyCode::Enter);
    assert!(a.message().unwrap().error);
    assert_eq!(*a.editor().control(), before);
}

#[test]
fn loading_a_control_preset_starts_with_its_control() {
    // started on the preset listed just before control-sliding, `n` loads it
    let names = pendulab::preset::bundled_names();
    let i = names.iter().position(|n| *n == "control-sliding").unwrap();
    let mut a = App::new(common::preset(names[i - 1], &[]), AppOptions::default());
    assert_eq!(a.picker().current(), i - 1);
    press(&mut a, KeyCode::Char('n'));
    assert_eq!(a.preset().name, "control-sliding");
    assert_eq!(a.editor().control().scheme, SchemeKind::Sliding);
    assert!(a.editor().control_on());
    let load = a.take_commands().into_iter().find_map(|c| match c {
        Command::LoadPreset(p) => Some(p),
        _ => None,
    });
    assert_eq!(load.unwrap().control.scheme, SchemeKind::Sliding);
}

/// The classification the App makes of the worker's last `periods` periods.
fn classify_after(w: &mut Worker, app: &mut App, periods: usize) -> Option<Attractor> {
    for _ in 0..5 {
        w.step_periods(periods / 5);
        app.apply(w.take_snapshot());
    }
    app.live().traces().attractor.clone()
}

#[test]
fn torque_switched_on_turns_chaos_periodic() {
    // control-torque without its control: the chaotic attractor
    let p = common::preset("control-torque", &[]);
    let mut uncontrolled = p.clone();
    uncontrolled.control = ControlSpec::default();
    let mut w = Worker::new(uncontrolled.clone(), common::config()).unwrap();
    let mut app = App::new(uncontrolled, AppOptions::default());
    let before = classify_after(&mut w, &mut app, 600);
    assert_eq!(
        before,
        Some(Attractor::Chaotic),
        "{:?}",
        app.live().traces().estimate
    );
    assert!(app.live().traces().estimate.clone().unwrap().exponents[0] > 0.05);
    // the torque scheme of the preset, switched on at the current state
    w.apply(Command::SetControl(Box::new(p.control.clone())));
    let status = w.take_snapshot().control.expect("control status");
    assert!(status.on && status.scheme == SchemeKind::Torque);
    let after = classify_after(&mut w, &mut app, 800);
    let e = app.live().traces().estimate.clone().unwrap();
    assert!(
        matches!(after, Some(Attractor::Periodic { .. })),
        "{after:?} {e:?}"
    );
    assert!(e.exponents[0] < 0.0 && e.exponents[1] < 0.0, "{e:?}");
    // with a constant torque ∂u/∂v = 0: λ1 + λ2 = −c
    let s = app.live().control_status().cloned().unwrap();
    let c = p.params.c;
    assert!((s.mean_divergence.unwrap() + c).abs() < 1e-12);
    assert!((e.exponents[0] + e.exponents[1] + c).abs() < 1e-3, "{e:?}");
    // the effort is the constant torque itself
    assert!((s.effort.rms - p.control.t0).abs() < 1e-12);
    assert_eq!(s.effort.max, p.control.t0);
}

#[test]
fn sliding_mode_sum_follows_the_controlled_divergence() {
    // inside the boundary layer ∂u/∂v = ĉ − λ − (F + η)/Φ: the sum is far from −c
    let p = common::preset("control-sliding", &["control.start=0"]);
    let mut w = Worker::new(p.clone(), common::config()).unwrap();
    let mut app = App::new(p.clone(), AppOptions::default());
    classify_after(&mut w, &mut app, 300);
    let e = app.live().traces().estimate.clone().unwrap();
    let d = app
        .live()
        .control_status()
        .cloned()
        .unwrap()
        .mean_divergence
        .unwrap();
    assert!(d < -p.params.c - 1.0, "divergence {d}");
    // to RK4's own error on the stiff direction: λ2 h ≈ −0.3 per step, R(λ2 h) differs from
    // e^{λ2 h} by ~4e-5, 2.6e-3 per unit τ (the sum without the law's Jacobian would be −c)
    assert!(
        (e.exponents[0] + e.exponents[1] - d).abs() < 1e-3 * d.abs(),
        "{e:?} vs {d}"
    );
}

#[test]
fn delayed_feedback_reports_two_exponents_of_the_delay_system() {
    let p = common::preset("control-delayed", &[]);
    let mut w = Worker::new(p.clone(), common::config()).unwrap();
    let mut app = App::new(p, AppOptions::default());
    classify_after(&mut w, &mut app, 400);
    let e = app.live().traces().estimate.clone().unwrap();
    // Benettin on the discretised history: λ1 and λ2, both finite with error bars
    assert!(e.exponents[0].is_finite() && e.exponents[1].is_finite());
    assert!(e.error[0].is_finite() && e.error[1].is_finite());
    assert!(
        !app.live().traces().lyapunov.lambda2.is_empty()
            && !app.live().traces().lyapunov.lambda1.is_empty()
    );
    let s = app.live().control_status().cloned().unwrap();
    // on at τ = start (100 periods in), marked inside the accumulated range
    let marked = s.on_at_period.expect("switch-on marked");
    assert!(marked > 50 && marked < 100, "{marked}");
    assert!(s.mean_divergence.is_none());
}

#[test]
fn controlled_screens() {
    use common::{app_after, insta_settings, screen};
    // control on from τ = 0: no chaotic transient, so the screens are reproducible
    let torque = app_after(
        "control-torque",
        &["control.start=0"],
        600,
        AppOptions::default(),
    );
    assert!(matches!(
        torque.live().traces().attractor,
        Some(Attractor::Periodic { .. })
    ));
    let delayed = app_after(
        "control-delayed",
        &["control.start=0"],
        600,
        AppOptions::default(),
    );
    let s = screen(&delayed, 120, 40);
    assert!(
        s.contains("largest exponent") && s.contains("of the delay system"),
        "{s}"
    );
    insta_settings().bind(|| {
        insta::assert_snapshot!("control_torque_120x40", screen(&torque, 120, 40));
        insta::assert_snapshot!("control_torque_80x24", screen(&torque, 80, 24));
        insta::assert_snapshot!("control_delayed_120x40", s);
    });
}

#[test]
fn parameter_change_under_control_keeps_the_control_and_its_mark() {
    let p = common::preset("control-torque", &["control.start=0"]);
    let mut w = Worker::new(p.clone(), common::config()).unwrap();
    w.step_periods(30);
    let s = w.take_snapshot();
    assert_eq!(s.control.as_ref().unwrap().on_at_period, Some(0));
    let mut q = p.params;
    q.gamma = 2.05;
    w.apply(Command::SetParams(q));
    w.step_periods(30);
    let s = w.take_snapshot();
    let c = s.control.expect("still controlled");
    assert!(c.on && c.scheme == SchemeKind::Torque);
    // the control came on in an earlier epoch: no mark in this one
    assert_eq!(c.on_at_period, None);
    assert_eq!(s.params.gamma, 2.05);
    // back to no control: the uncontrolled path, state kept
    let before = s.state;
    w.apply(Command::SetControl(Box::default()));
    let s = w.take_snapshot();
    assert!(s.control.is_none());
    assert_eq!(s.state, before);
}
