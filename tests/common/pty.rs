//! A pseudo-terminal for the dashboard's tests: the dashboard runs on its slave side as on a
//! real terminal, the test reads what it draws on the master side and looks at the modes.

use std::io::Read;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// How long the dashboard may take to start or to stop on a loaded machine.
pub const PATIENCE: Duration = Duration::from_secs(20);

pub const ENTER_ALTERNATE: &[u8] = b"\x1b[?1049h";
pub const LEAVE_ALTERNATE: &[u8] = b"\x1b[?1049l";
pub const SHOW_CURSOR: &[u8] = b"\x1b[?25h";

/// A pseudo-terminal: the master side the test reads, the slave side the dashboard runs on.
pub struct Pty {
    master: OwnedFd,
    slave: OwnedFd,
}

impl Pty {
    pub fn open() -> Pty {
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
    pub fn lflag(&self) -> libc::tcflag_t {
        // SAFETY: tcgetattr fills the zeroed struct for a descriptor we own.
        unsafe {
            let mut t: libc::termios = std::mem::zeroed();
            assert_eq!(libc::tcgetattr(self.slave.as_raw_fd(), &mut t), 0);
            t.c_lflag
        }
    }

    pub fn canonical_with_echo(&self) -> bool {
        let l = self.lflag();
        l & libc::ICANON != 0 && l & libc::ECHO != 0
    }

    /// Everything the dashboard wrote so far, appended to `out`.
    pub fn drain(&self, out: &mut Vec<u8>) {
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

    pub fn write(&self, bytes: &[u8]) {
        let mut f = std::fs::File::from(self.master.try_clone().unwrap());
        std::io::Write::write_all(&mut f, bytes).unwrap();
    }

    /// `pendulab ARGS` on the slave as its controlling terminal (stderr piped apart).
    pub fn spawn(&self, args: &[&str], term: &str) -> Child {
        self.spawn_with(args, term, &[])
    }

    /// [`Pty::spawn`] with `env` added to the environment.
    pub fn spawn_with(&self, args: &[&str], term: &str, env: &[(&str, &str)]) -> Child {
        let slave = || Stdio::from(self.slave.try_clone().unwrap());
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_pendulab"));
        // an empty configuration, never the user's own (`env` may name another)
        cmd.env("PENDULAB_CONFIG", "/dev/null")
            .args(args)
            .envs(env.iter().copied())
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

pub fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

pub fn rfind(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).rposition(|w| w == needle)
}

/// Read until the output holds `needle` (false after [`PATIENCE`]).
pub fn wait_for(pty: &Pty, out: &mut Vec<u8>, needle: &[u8]) -> bool {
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
pub fn wait_exit(
    pty: &Pty,
    child: &mut Child,
    out: &mut Vec<u8>,
) -> Option<std::process::ExitStatus> {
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

pub fn stderr_of(child: &mut Child) -> String {
    let mut s = String::new();
    child.stderr.take().unwrap().read_to_string(&mut s).unwrap();
    s
}

/// The dashboard on the chaos preset started in a fresh pty, shown on the alternate screen in
/// raw mode.
pub fn started() -> (Pty, Child, Vec<u8>) {
    started_with(&["tui", "--preset", "chaos"], &[])
}

/// `pendulab ARGS` (the dashboard) with `env` added, started in a fresh pty and shown on the
/// alternate screen in raw mode.
pub fn started_with(args: &[&str], env: &[(&str, &str)]) -> (Pty, Child, Vec<u8>) {
    let pty = Pty::open();
    assert!(
        pty.canonical_with_echo(),
        "a new pty is canonical with echo"
    );
    let mut child = pty.spawn_with(args, "xterm-256color", env);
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
pub fn assert_restored(pty: &Pty, out: &[u8], what: &str) {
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
