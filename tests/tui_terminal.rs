//! The dashboard gives the terminal back: run in a pseudo-terminal, stopped by `q` or killed by
//! SIGTERM, SIGHUP or SIGQUIT, it leaves the terminal in canonical mode with echo, off the
//! alternate screen and with the cursor shown; `TERM=dumb` is refused before anything starts;
//! a delay whose history would not fit is a message in the panel, not an abort.
#![cfg(unix)]

mod common;

use common::pty::{
    assert_restored, find, started, started_with, stderr_of, wait_exit, wait_for, Pty,
    ENTER_ALTERNATE, PATIENCE,
};
use pendulab::control::{Delay, SchemeKind};
use pendulab::tui::app::{App, AppOptions, Mode};
use pendulab::tui::protocol::Command as WorkerCommand;
use pendulab::tui::worker::Worker;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

#[test]
fn each_stop_signal_restores_the_terminal() {
    for (signo, name) in [
        (libc::SIGTERM, "SIGTERM"),
        (libc::SIGHUP, "SIGHUP"),
        (libc::SIGQUIT, "SIGQUIT"),
    ] {
        let (pty, mut child, mut out) = started();
        // SAFETY: signalling our own child.
        assert_eq!(unsafe { libc::kill(child.id() as i32, signo) }, 0);
        let status = wait_exit(&pty, &mut child, &mut out)
            .unwrap_or_else(|| panic!("{name}: the dashboard did not stop within {PATIENCE:?}"));
        let err = stderr_of(&mut child);
        assert_eq!(status.code(), Some(1), "{name}: {status:?} {err}");
        assert_eq!(err.trim_end(), format!("pendulab: stopped by {name}"));
        assert_restored(&pty, &out, name);
    }
}

#[test]
fn quitting_with_q_restores_the_terminal() {
    let (pty, mut child, mut out) = started();
    pty.write(b"q");
    let status = wait_exit(&pty, &mut child, &mut out)
        .unwrap_or_else(|| panic!("q: the dashboard did not stop within {PATIENCE:?}"));
    let err = stderr_of(&mut child);
    assert!(status.success(), "{status:?} {err}");
    assert_restored(&pty, &out, "q");
}

#[test]
fn a_dumb_terminal_is_refused_with_one_line() {
    let pty = Pty::open();
    let mut child = pty.spawn(&["tui", "--preset", "chaos"], "dumb");
    let mut out = Vec::new();
    let status = wait_exit(&pty, &mut child, &mut out).expect("TERM=dumb: no exit");
    let err = stderr_of(&mut child);
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.starts_with("pendulab: TERM=dumb"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        find(&out, ENTER_ALTERNATE).is_none(),
        "the dashboard started"
    );
    assert!(pty.canonical_with_echo());
}

fn press(app: &mut App, code: KeyCode) {
    app.handle_key(KeyEvent::new(code, KeyModifiers::NONE));
}

#[test]
fn a_delay_too_long_typed_in_the_panel_is_refused_and_the_run_goes_on() {
    let mut a = App::new(
        common::preset("control-delayed", &[]),
        AppOptions::default(),
    );
    for _ in 0..40 {
        if a.editor().selected_control_key() == Some("tau_d") {
            break;
        }
        press(&mut a, KeyCode::Down);
    }
    assert_eq!(a.editor().selected_control_key(), Some("tau_d"));
    let before = a.editor().control().clone();
    press(&mut a, KeyCode::Enter);
    for c in "1e9".chars() {
        press(&mut a, KeyCode::Char(c));
    }
    press(&mut a, KeyCode::Enter);
    let m = a.message().cloned().unwrap();
    assert!(m.error, "{}", m.text);
    assert!(
        m.text.contains("control.tau_d must be at most") && m.text.contains("nothing changed"),
        "{}",
        m.text
    );
    assert_eq!(a.mode(), Mode::Input);
    assert_eq!(*a.editor().control(), before);
    assert!(a.take_commands().is_empty());
    // the same delay in periods, and switching the scheme on with it, are refused too
    press(&mut a, KeyCode::Esc);
    press(&mut a, KeyCode::Enter);
    for c in "1e6T".chars() {
        press(&mut a, KeyCode::Char(c));
    }
    press(&mut a, KeyCode::Enter);
    assert!(a.message().unwrap().error);
    assert_eq!(*a.editor().control(), before);
    // a model parameter that would shrink the step under a long delay in τ units is refused
    press(&mut a, KeyCode::Esc);
    press(&mut a, KeyCode::Enter);
    for c in "200000".chars() {
        press(&mut a, KeyCode::Char(c));
    }
    press(&mut a, KeyCode::Enter);
    assert_eq!(a.editor().control().tau_d, Delay::Time(2e5));
    let params = *a.editor().params();
    a.set_param("eta", params.eta * 10.0);
    let m = a.message().cloned().unwrap();
    assert!(m.error && m.text.contains("control.tau_d"), "{}", m.text);
    assert_eq!(*a.editor().params(), params);
}

#[test]
fn the_worker_reports_a_delay_too_long_and_keeps_its_control() {
    let p = common::preset("control-delayed", &[]);
    let mut w = Worker::new(p.clone(), common::config()).unwrap();
    w.step_periods(3);
    let _ = w.take_snapshot();
    let mut spec = p.control.clone();
    spec.tau_d = Delay::Time(1e9);
    assert!(w.apply(WorkerCommand::SetControl(Box::new(spec))));
    let s = w.take_snapshot();
    let r = s.rejected.expect("the worker refuses the delay");
    assert!(r.starts_with("control.tau_d must be at most"), "{r}");
    // the last good control runs on
    assert_eq!(s.control.unwrap().scheme, SchemeKind::Delayed);
    w.step_periods(2);
    let s = w.take_snapshot();
    assert_eq!(s.periods_total, 5);
    assert!(s.state.iter().all(|x| x.is_finite()));
}

#[test]
fn an_integrator_panic_is_shown_and_q_still_restores_the_terminal() {
    let (pty, mut child, mut out) = started_with(
        &["tui", "--preset", "chaos"],
        &[(pendulab::tui::worker::PANIC_HOOK, "1")],
    );
    // the dashboard goes on and says what happened
    assert!(
        wait_for(&pty, &mut out, b"panicked"),
        "the panic is not on screen: {}",
        String::from_utf8_lossy(&out[out.len().saturating_sub(2000)..])
    );
    let l = pty.lflag();
    assert!(
        l & libc::ICANON == 0 && l & libc::ECHO == 0,
        "still raw after the panic"
    );
    assert!(child.try_wait().unwrap().is_none(), "the dashboard ended");
    pty.write(b"q");
    let status = wait_exit(&pty, &mut child, &mut out)
        .unwrap_or_else(|| panic!("q after the panic: no exit within {PATIENCE:?}"));
    let err = stderr_of(&mut child);
    assert_eq!(status.code(), Some(1), "{status:?} {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    // the panic's location, then its message
    assert!(
        err.starts_with("pendulab: the integrator thread panicked: ")
            && err.contains("PENDULAB_TEST_WORKER_PANIC=1 asked the integrator to panic"),
        "{err}"
    );
    assert_restored(&pty, &out, "q after the integrator panicked");
}
