//! Control that works where the user is: on `chaos`, every scheme switched on from the dashboard
//! (a scheme key, the default tuning) turns the chaotic attractor into a periodic one, with the
//! App driven by keys and a real worker thread at unlimited speed; the gain the tuning scan
//! chooses is checked by an independent, longer run.

mod common;

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use pendulab::analysis::controlled::controlled_lyapunov;
use pendulab::analysis::Attractor;
use pendulab::control::{Delay, SchemeKind};
use pendulab::tui::app::{App, AppOptions};
use pendulab::tui::protocol::Command;
use pendulab::tui::speed::Speed;
use pendulab::tui::tuning;
use pendulab::tui::worker::thread::WorkerHandle;
use pendulab::tui::worker::{Worker, WorkerConfig};
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

fn press(app: &mut App, c: char) {
    app.handle_key(KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE));
}

/// Dashboard time allowed from the key to a periodic attractor with λ1 < 0.
const LIMIT: Duration = Duration::from_secs(60);

/// On `chaos` with a worker at unlimited speed: wait for the chaotic attractor, press `digit`
/// and wait until the dashboard shows the scheme on, a periodic attractor and λ1 < 0.
fn switch_on_from_chaos(digit: char, scheme: SchemeKind) {
    let p = common::preset("chaos", &[]);
    let mut w = Worker::new(p.clone(), WorkerConfig::default()).unwrap();
    w.apply(Command::SetSpeed(Speed::Unlimited));
    let mut app = App::new(p, AppOptions::default());
    app.started_at_speed(Speed::Unlimited);
    let handle = WorkerHandle::spawn(w, app.inbox().sender()).unwrap();
    let begun = Instant::now();
    let mut pressed: Option<Instant> = None;
    let mut tuned_message = String::new();
    // the tuned control restarts the classification: seen once it was cleared after the scan
    let mut restarted = false;
    let mut periods_when_tuned: Option<usize> = None;
    let outcome = loop {
        if let Some(e) = app.inbox().recv_timeout(Duration::from_millis(20)) {
            app.handle_event(e);
        }
        app.pump();
        for c in app.take_commands() {
            assert!(handle.send(c), "the worker thread has gone");
        }
        app.mark_drawn();
        let traces = app.live().traces();
        match pressed {
            None => {
                if traces.attractor == Some(Attractor::Chaotic) {
                    press(&mut app, digit);
                    pressed = Some(Instant::now());
                    let m = app.message().expect("a message").clone();
                    assert!(m.text.starts_with("tuning "), "{}", m.text);
                } else {
                    assert!(
                        begun.elapsed() < LIMIT,
                        "chaos was never classified chaotic"
                    );
                }
            }
            Some(t) => {
                if let Some(m) = app.message().filter(|m| m.text.starts_with("tuned ")) {
                    tuned_message = m.text.clone();
                }
                assert!(
                    !app.message().is_some_and(|m| m.error),
                    "{:?}",
                    app.message()
                );
                let on = app
                    .live()
                    .control_status()
                    .is_some_and(|s| s.on && s.scheme == scheme);
                let periodic = matches!(traces.attractor, Some(Attractor::Periodic { .. }));
                let l1 = traces
                    .estimate
                    .as_ref()
                    .map_or(f64::NAN, |e| e.exponents[0]);
                // the averaged periods drop when the worker restarts the exponents
                let periods = traces.estimate.as_ref().map_or(0, |e| e.periods);
                if !app.tuning().is_running() {
                    let p0 = *periods_when_tuned.get_or_insert(periods);
                    restarted |= p0 == 0 || periods < p0;
                }
                if on && restarted && periodic && l1 < 0.0 {
                    break (t.elapsed(), traces.attractor.clone(), l1);
                }
                assert!(
                    t.elapsed() < LIMIT,
                    "{}: after {:?}: on {on}, {:?}, λ1 {l1}, message {:?}",
                    scheme.name(),
                    t.elapsed(),
                    traces.attractor,
                    app.message()
                );
            }
        }
    };
    handle.shutdown().unwrap();
    assert!(tuned_message.contains("→ period-"), "{tuned_message}");
    eprintln!(
        "{}: {:?} after {:.1} s, λ1 = {:.4}; {tuned_message}",
        scheme.name(),
        outcome.1,
        outcome.0.as_secs_f64(),
        outcome.2
    );
}

#[test]
fn torque_from_chaos() {
    switch_on_from_chaos('2', SchemeKind::Torque);
}

#[test]
fn periodic_from_chaos() {
    switch_on_from_chaos('3', SchemeKind::Periodic);
}

#[test]
fn delayed_from_chaos() {
    switch_on_from_chaos('4', SchemeKind::Delayed);
}

#[test]
fn adaptive_from_chaos() {
    switch_on_from_chaos('5', SchemeKind::Adaptive);
}

#[test]
fn sliding_from_chaos() {
    switch_on_from_chaos('6', SchemeKind::Sliding);
}

#[test]
fn the_chosen_gain_holds_in_a_longer_independent_run() {
    // the tuning scan from the chaos preset's state, then the chosen K checked over 2000
    // periods (5× the scan's) from a third state of the attractor
    let p = common::preset("chaos", &[]);
    let mut spec = p.control.clone();
    spec.scheme = SchemeKind::Delayed;
    let setup = tuning::setup(&p, p.params, &spec, p.run.tau0, p.x0)
        .unwrap()
        .unwrap();
    let rows = tuning::run_scan(&setup, &AtomicBool::new(false), |_, _| {})
        .unwrap()
        .unwrap();
    let choice = tuning::choose(&setup.gain.values, &rows).expect("a gain that locks");
    // the scan also met gains that leave the motion chaotic: they were passed over
    assert!(rows.iter().any(|r| r.iter().any(|r| r.period.is_none())));
    let mut check = p.clone();
    check.control = spec;
    check.control.k = choice.value;
    check.control.start = 0.0;
    let mut traj = check.trajectory().unwrap();
    traj.skip_periods(137).unwrap();
    check.x0 = traj.x;
    check.run.tau0 = traj.tau();
    check.run.transient = 500;
    check.run.periods = 2000;
    let r = controlled_lyapunov(&check).unwrap();
    assert!(
        r.attractor.period().is_some() && r.lambda1.exponents[0] + r.lambda1.error[0] < 0.0,
        "K = {}: {:?} λ1 {:?}",
        choice.value,
        r.attractor,
        r.lambda1
    );
}

#[test]
fn keys_without_a_worker() {
    // a scheme the preset has: its values, no scan
    let mut a = App::new(
        common::preset("control-delayed", &[]),
        AppOptions::default(),
    );
    press(&mut a, '1');
    press(&mut a, '4');
    assert!(!a.tuning().is_running());
    assert!(a.editor().control_on());
    assert_eq!(a.editor().control().k, 0.3);
    let m = a.message().unwrap().text.clone();
    assert!(m.contains("preset's [control]"), "{m}");
    // P: the paper's K = 0.02, τd = 8π, labelled as the paper's
    press(&mut a, 'P');
    assert_eq!(a.editor().control().k, 0.02);
    assert_eq!(
        a.editor().control().tau_d,
        Delay::Time(8.0 * std::f64::consts::PI)
    );
    assert!(a.message().unwrap().text.starts_with("paper's values"));
    // a scheme the preset does not have: the scan starts, the gauge is the message
    press(&mut a, '2');
    assert!(a.tuning().is_running());
    let m = a.message().unwrap().text.clone();
    assert!(m.starts_with("tuning torque: T0 from 0.05 to 1"), "{m}");
    // changing a parameter cancels it
    press(&mut a, 'l');
    assert!(!a.tuning().is_running());
    assert!(a.message().unwrap().text.contains("cancelled"));
    // T tunes the selected scheme again; the control keys are in the help
    press(&mut a, 'T');
    assert!(a.tuning().is_running());
    let help = pendulab::tui::help::groups();
    assert!(help
        .iter()
        .any(|g| g.rows.iter().any(|(k, d)| k == "T" && d.contains("tune"))));
}

/// The status bar and the message line (the bottom two rows) of a 120-column screen.
fn bottom(app: &App) -> String {
    let s = common::screen(app, 120, 40);
    let lines: Vec<&str> = s.lines().collect();
    lines[lines.len() - 2..].join("\n")
}

#[test]
fn gauge_and_tuned_message_snapshots() {
    // the worker driven synchronously (deterministic), then `4`: the gauge at the start, the
    // chosen gain once the scan is done
    let mut app = common::app_after("chaos", &[], 600, AppOptions::default());
    press(&mut app, '4');
    common::insta_settings().bind(|| insta::assert_snapshot!("tune_gauge_120x40", bottom(&app)));
    assert!(app.wait_background(Duration::from_secs(60)));
    assert!(app.message().unwrap().text.starts_with("tuned K = "));
    common::insta_settings().bind(|| insta::assert_snapshot!("tune_tuned_120x40", bottom(&app)));
    let mut ascii = common::app_after(
        "chaos",
        &[],
        600,
        AppOptions {
            ascii: true,
            ..AppOptions::default()
        },
    );
    press(&mut ascii, '5');
    common::insta_settings()
        .bind(|| insta::assert_snapshot!("tune_gauge_ascii_120x40", bottom(&ascii)));
}
