//! Running one atlas entry with its standard output and standard error caught: the entry's
//! command writes through the process's file descriptors 1 and 2 (its JSON, its `wrote PATH`
//! lines, its own progress bars), so the atlas points them at two files for the length of the
//! entry ([`Redirect`]) and draws its own bar on a copy of the terminal it was started on
//! ([`Terminal`]). With standard error a file, the entry's own bars stay hidden (they draw only
//! on a terminal).

use std::fs::File;
use std::io::{self, Write};
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd, RawFd};
use std::sync::Mutex;

use crate::error::{Error, Result};

/// A duplicate of descriptor `fd`, owned.
fn duplicate(fd: RawFd, what: &str) -> Result<OwnedFd> {
    // SAFETY: dup has no memory effects; a non-negative result is a new descriptor we own.
    let copy = unsafe { libc::dup(fd) };
    if copy < 0 {
        return Err(Error::io(
            format!("cannot duplicate {what}"),
            io::Error::last_os_error(),
        ));
    }
    // SAFETY: `copy` is a fresh descriptor nobody else owns.
    Ok(unsafe { OwnedFd::from_raw_fd(copy) })
}

/// Point descriptor `target` at the file open as `source`.
fn point(source: RawFd, target: RawFd, what: &str) -> Result<()> {
    // SAFETY: dup2 on two open descriptors; it closes `target`'s old file atomically.
    if unsafe { libc::dup2(source, target) } < 0 {
        return Err(Error::io(
            format!("cannot redirect {what}"),
            io::Error::last_os_error(),
        ));
    }
    Ok(())
}

/// Standard output and standard error pointed at two files until dropped, when both get their
/// files back (flushed first, so no byte lands on the wrong side).
pub struct Redirect {
    stdout: OwnedFd,
    stderr: OwnedFd,
}

impl Redirect {
    /// Send standard output to `out` and standard error to `err`.
    pub fn begin(out: &File, err: &File) -> Result<Redirect> {
        flush_std();
        let r = Redirect {
            stdout: duplicate(1, "standard output")?,
            stderr: duplicate(2, "standard error")?,
        };
        point(out.as_raw_fd(), 1, "standard output")?;
        point(err.as_raw_fd(), 2, "standard error")?;
        Ok(r)
    }
}

impl Drop for Redirect {
    fn drop(&mut self) {
        flush_std();
        // a failure here leaves the descriptor on the entry's file: nothing better to do
        let _ = point(self.stdout.as_raw_fd(), 1, "standard output");
        let _ = point(self.stderr.as_raw_fd(), 2, "standard error");
    }
}

fn flush_std() {
    let _ = io::stdout().flush();
    let _ = io::stderr().flush();
}

/// The terminal the atlas was started on (a copy of its standard error), for the atlas's own
/// progress bar while the entries' standard error goes to a file.
#[derive(Debug)]
pub struct Terminal {
    file: Mutex<File>,
}

impl Terminal {
    /// A copy of standard error, or `None` when it is not a terminal.
    pub fn stderr() -> Option<Terminal> {
        // SAFETY: isatty only reads the descriptor's state.
        if unsafe { libc::isatty(2) } != 1 {
            return None;
        }
        let fd = duplicate(2, "standard error").ok()?;
        Some(Terminal {
            file: Mutex::new(File::from(fd)),
        })
    }

    fn write(&self, text: &str) -> io::Result<()> {
        let mut f = self.file.lock().map_err(|_| io::Error::other("poisoned"))?;
        f.write_all(text.as_bytes())
    }

    /// The terminal's (columns, rows), 80×24 when it does not say.
    fn size(&self) -> (u16, u16) {
        let Ok(f) = self.file.lock() else {
            return (80, 24);
        };
        // SAFETY: TIOCGWINSZ fills the winsize it is given and nothing else.
        let mut ws: libc::winsize = unsafe { std::mem::zeroed() };
        let ok = unsafe { libc::ioctl(f.as_raw_fd(), libc::TIOCGWINSZ, &mut ws) } == 0;
        if ok && ws.ws_col > 0 && ws.ws_row > 0 {
            (ws.ws_col, ws.ws_row)
        } else {
            (80, 24)
        }
    }
}

/// The few ANSI sequences indicatif draws a bar with.
impl indicatif::TermLike for Terminal {
    fn width(&self) -> u16 {
        self.size().0
    }

    fn height(&self) -> u16 {
        self.size().1
    }

    fn move_cursor_up(&self, n: usize) -> io::Result<()> {
        if n == 0 {
            return Ok(());
        }
        self.write(&format!("\x1b[{n}A"))
    }

    fn move_cursor_down(&self, n: usize) -> io::Result<()> {
        if n == 0 {
            return Ok(());
        }
        self.write(&format!("\x1b[{n}B"))
    }

    fn move_cursor_right(&self, n: usize) -> io::Result<()> {
        if n == 0 {
            return Ok(());
        }
        self.write(&format!("\x1b[{n}C"))
    }

    fn move_cursor_left(&self, n: usize) -> io::Result<()> {
        if n == 0 {
            return Ok(());
        }
        self.write(&format!("\x1b[{n}D"))
    }

    fn write_line(&self, s: &str) -> io::Result<()> {
        self.write(&format!("{s}\n"))
    }

    fn write_str(&self, s: &str) -> io::Result<()> {
        self.write(s)
    }

    fn clear_line(&self) -> io::Result<()> {
        self.write("\r\x1b[2K")
    }

    fn flush(&self) -> io::Result<()> {
        let mut f = self.file.lock().map_err(|_| io::Error::other("poisoned"))?;
        f.flush()
    }
}
