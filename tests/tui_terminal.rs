//! The dashboard gives the terminal back: run in a pseudo-terminal, stopped by `q` or killed by
//! SIGTERM, SIGHUP or SIGQUIT, it leaves the terminal in canonical mode with echo, off the
//! alternate screen and with the cursor shown; `TERM=dumb` is refused before anything starts;
//! a delay whose history would not fit is a message in the panel, not an abort.
#![cfg(unix)]

mod common;

use std::io::Read;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use pendulab::control::{Delay, SchemeKind};
use pendulab::tui::app::{App, AppOptions, Mode};
use pendulab::tui::protocol::Command as WorkerCommand;
use pendulab::tui::worker::Worker;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// How long the dashboard may take to start or to stop on a loaded machine.
const PATIENCE: Duration = Duration::from_secs(20);

const ENTER_ALTERNATE: &[u8] = b"\x1b[?1049h";
const LEAVE_ALTERNATE: &[u8] = b"\x1b[?1049l";
const SHOW_CURSOR: &[u8] = b"\x1b[?25h";

/// A pseudo-terminal: the master side the test reads, the slave side the dashboard runs on.
struct Pty {
    master: OwnedFd,
    slave: OwnedFd,
}

impl Pty {
    fn open() -> Pty {
        let (mut master, mut slave) = (-1, -1);
        let size = libc::winsize {
            ws_row: 40,
            ws_col: 120,
            ws_xpixel: 0,
            ws_ypixel: 0,
        };
        // SAFETY: openpty writes two descriptors we then own.
        let rc = unsafe {
            libc::openpty(
                &mut master,
                &mut slave,
                std::ptr::null_mut(),
                std::ptr::null(),
                &size,
            )
        };
        assert_eq!(rc, 0, "openpty: {}", std::io::Error::last_os_error());
        // SAFETY: both descriptors were just opened and are owned by nobody else.
        let (master, slave) =
            unsafe { (OwnedFd::from_raw_fd(master), OwnedFd::from_raw_fd(slave)) };
        // SAFETY: fcntl on a descriptor we own.
        unsafe {
            let flags = libc::fcntl(master.as_raw_fd(), libc::F_GETFL);
            libc::fcntl(master.as_raw_fd(), libc::F_SETFL, flags | libc::O_NONBLOCK);
        }
        Pty { master, slave }
    }

    /// The slave's local modes (c_lflag).
    fn lflag(&self) -> libc::tcflag_t {
        // SAFETY: tcgetattr fills the zeroed struct for a descriptor we own.
        unsafe {
            let mut t: libc::termios = std::mem::zeroed();
            assert_eq!(libc::tcgetattr(self.slave.as_raw_fd(), &mut t), 0);
            t.c_lflag
        }
    }

    fn canonical_with_echo(&self) -> bool {
        let l = self.lflag();
        l & libc::ICANON != 0 && l & libc::ECHO != 0
    }

    /// Everything the dashboard wrote so far, appended to `out`.
    fn drain(&self, out: &mut Vec<u8>) {
        let mut f = std::fs::File::from(self.master.try_clone().unwrap());
        let mut buf = [0u8; 65536];
        loop {
            match f.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => out.extend_from_slice(&buf[..n]),
                // EAGAIN: nothing more for now (EIO: the other side is closed)
                Err(_) => break,
            }
        }
    }

    fn write(&self, bytes: &[u8]) {
        let mut f = std::fs::File::from(self.master.try_clone().unwrap());
        std::io::Write::write_all(&mut f, bytes).unwrap();
    }

    /// `pendulab ARGS` on the slave as its controlling terminal (stderr piped apart).
    fn spawn(&self, args: &[&str], term: &str) -> Child {
        let slave = || Stdio::from(self.slave.try_clone().unwrap());
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_pendulab"));
        cmd.args(args)
            .env("TERM", term)
            .env("LANG", "C.UTF-8")
            .env_remove("LC_ALL")
            .env_remove("LC_CTYPE")
            .stdin(slave())
            .stdout(slave())
            .stderr(Stdio::piped());
        // SAFETY: setsid and ioctl are async-signal-safe, as pre_exec requires.
        unsafe {
            cmd.pre_exec(|| {
                if libc::setsid() < 0 || libc::ioctl(0, libc::TIOCSCTTY as _, 0) < 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        cmd.spawn().unwrap()
    }
}

fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

fn rfind(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).rposition(|w| w == needle)
}

/// Read until the output holds `needle` (false after [`PATIENCE`]).
fn wait_for(pty: &Pty, out: &mut Vec<u8>, needle: &[u8]) -> bool {
    let t = Instant::now();
    while t.elapsed() < PATIENCE {
        pty.drain(out);
        if find(out, needle).is_some() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

/// Wait for the child to end, reading its output meanwhile; killed after [`PATIENCE`].
fn wait_exit(pty: &Pty, child: &mut Child, out: &mut Vec<u8>) -> Option<std::process::ExitStatus> {
    let t = Instant::now();
    while t.elapsed() < PATIENCE {
        pty.drain(out);
        if let Some(status) = child.try_wait().unwrap() {
            pty.drain(out);
            return Some(status);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

fn stderr_of(child: &mut Child) -> String {
    let mut s = String::new();
    child.stderr.take().unwrap().read_to_string(&mut s).unwrap();
    s
}

/// The dashboard started in a fresh pty, shown on the alternate screen in raw mode.
fn started() -> (Pty, Child, Vec<u8>) {
    let pty = Pty::open();
    assert!(
        pty.canonical_with_echo(),
        "a new pty is canonical with echo"
    );
    let mut child = pty.spawn(&["tui", "--preset", "chaos"], "xterm-256color");
    let mut out = Vec::new();
    if !wait_for(&pty, &mut out, ENTER_ALTERNATE) {
        let _ = child.kill();
        let _ = child.wait();
        panic!(
            "the dashboard did not start within {PATIENCE:?}: {}",
            stderr_of(&mut child)
        );
    }
    // a frame drawn after it: the event loop runs
    let entered = find(&out, ENTER_ALTERNATE).unwrap();
    let t = Instant::now();
    while out.len() < entered + 200 && t.elapsed() < PATIENCE {
        std::thread::sleep(Duration::from_millis(20));
        pty.drain(&mut out);
    }
    let l = pty.lflag();
    assert!(
        l & libc::ICANON == 0 && l & libc::ECHO == 0,
        "raw while running"
    );
    (pty, child, out)
}

/// The terminal is given back: canonical with echo, the output ending off the alternate screen
/// with the cursor shown.
fn assert_restored(pty: &Pty, out: &[u8], what: &str) {
    assert!(pty.canonical_with_echo(), "{what}: termios not restored");
    let entered = rfind(out, ENTER_ALTERNATE).unwrap();
    let left = rfind(out, LEAVE_ALTERNATE)
        .unwrap_or_else(|| panic!("{what}: the alternate screen was not left"));
    assert!(
        left > entered,
        "{what}: left the alternate screen before entering it"
    );
    assert!(
        out.ends_with(SHOW_CURSOR),
        "{what}: the output does not end with show-cursor: {:?}",
        String::from_utf8_lossy(&out[left..])
    );
}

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
