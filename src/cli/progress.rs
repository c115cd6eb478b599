//! A progress bar on stderr (indicatif) for long runs: drawn only once a run has lasted a
//! second, and never with `--quiet` or when stderr is not a terminal. [`Progress::spinner`] is
//! the form for work that reports no count (it ticks by itself).

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Items (samples) between two position updates of a bar fed from a tight loop.
pub const PROGRESS_STRIDE: usize = 4096;

/// Counts finished work items; shows itself after [`Progress::DELAY`].
pub struct Progress {
    bar: ProgressBar,
    start: Instant,
    enabled: bool,
    /// Made with `--quiet` (what [`transient`] bars under it inherit).
    quiet: bool,
    shown: AtomicBool,
}

impl Progress {
    /// Runs shorter than this draw nothing.
    pub const DELAY: Duration = Duration::from_secs(1);

    /// A bar for `total` items labelled `what`.
    pub fn new(total: u64, what: &str, quiet: bool) -> Self {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
        if let Ok(style) = ProgressStyle::with_template(
            "{msg} {bar:40.cyan/blue} {pos}/{len} {elapsed} (eta {eta})",
        ) {
            bar.set_style(style);
        }
        bar.set_message(what.to_string());
        Progress {
            bar,
            start: Instant::now(),
            enabled: !quiet && std::io::stderr().is_terminal(),
            quiet,
            shown: AtomicBool::new(false),
        }
    }

    /// Whether the bar was made with `--quiet`.
    pub fn quiet(&self) -> bool {
        self.quiet
    }

    /// A spinner with the elapsed time for work of unknown length, labelled `what`; it ticks
    /// on its own thread once [`Progress::DELAY`] has passed (see [`Progress::reveal`]).
    pub fn spinner(what: &str, quiet: bool) -> Self {
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
        if let Ok(style) = ProgressStyle::with_template("{spinner} {msg} {elapsed}") {
            bar.set_style(style);
        }
        bar.set_message(what.to_string());
        let p = Progress {
            bar,
            start: Instant::now(),
            enabled: !quiet && std::io::stderr().is_terminal(),
            quiet,
            shown: AtomicBool::new(false),
        };
        if p.enabled {
            p.bar.enable_steady_tick(Duration::from_millis(200));
            let bar = p.bar.clone();
            // the draw target switches after the delay, from the ticking thread's side
            std::thread::spawn(move || {
                std::thread::sleep(Self::DELAY);
                if !bar.is_finished() {
                    bar.set_draw_target(ProgressDrawTarget::stderr());
                }
            });
            p.shown.store(true, Ordering::Relaxed);
        }
        p
    }

    /// `n` more items done.
    pub fn inc(&self, n: u64) {
        self.bar.inc(n);
        self.reveal();
    }

    /// `pos` items done in all.
    pub fn set_position(&self, pos: u64) {
        self.bar.set_position(pos);
        self.reveal();
    }

    /// Start drawing once the run has lasted [`Progress::DELAY`].
    fn reveal(&self) {
        if self.enabled
            && self.start.elapsed() >= Self::DELAY
            && !self.shown.swap(true, Ordering::Relaxed)
        {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    }

    /// Remove the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// Periods of transient advanced per position update of [`transient`]'s bar.
const TRANSIENT_CHUNK: usize = 64;

/// Advance `periods` transient periods through `advance` (called with at most
/// [`TRANSIENT_CHUNK`] periods at a time, in order, so the result is that of one call) under a
/// bar of their own, drawn once the transient has lasted [`Progress::DELAY`] (never when
/// `quiet`).
pub fn transient(
    periods: usize,
    quiet: bool,
    mut advance: impl FnMut(usize) -> crate::error::Result<()>,
) -> crate::error::Result<()> {
    let bar = Progress::new(periods as u64, "transient", quiet);
    let mut done = 0;
    while done < periods {
        let n = TRANSIENT_CHUNK.min(periods - done);
        advance(n)?;
        done += n;
        bar.set_position(done as u64);
    }
    bar.finish();
    Ok(())
}

impl Drop for Progress {
    /// A run that ends early (an error) clears its bar too.
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
