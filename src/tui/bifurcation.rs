//! The dashboard's Bifurcation view: a sweep of the selected parameter around its current
//! value ([`crate::analysis::bifurcation`], fresh seeding, the SIMD ensemble), run on a thread of
//! its own and drawn as its columns arrive.
//!
//! - [`SweepThread`]: `run_sweep` on a dedicated thread (with its own rayon pool, one core less
//!   than the machine has, so the live integrator keeps a core), columns sent over an mpsc
//!   channel, stopped through the sweep's cancel flag when dropped;
//! - [`BifurcationView`]: the view's state — the range, the columns received so far (non-finite
//!   points filtered), the cursor, the observable — with no terminal in it. The App owns it; the
//!   pane `panes/bifurcation.rs` draws it.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, TryRecvError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Instant;

use crate::analysis::bifurcation::{
    paper_symbol, run_sweep, Column, Seeding, SweepOptions, SweepSpec, DEFAULT_SWEEP_PERIODS,
};
use crate::analysis::Attractor;
use crate::analysis::Observable;
use crate::error::Result;
use crate::model::{wrap_angle, Params};
use crate::preset::Preset;

/// Values of a sweep in the view.
pub const SWEEP_COLUMNS: usize = 200;
/// Half-width of the default range, relative to |value| (±10 %).
pub const DEFAULT_RELATIVE_HALF_WIDTH: f64 = 0.1;
/// Half-width used for a parameter whose value is 0 (j12, j13, j23 of a symmetric body).
pub const ZERO_VALUE_HALF_WIDTH: f64 = 0.1;
/// Name of the sweep thread.
pub const SWEEP_THREAD_NAME: &str = "pendulab-tui-sweep";

/// What the sweep thread sends.
#[derive(Debug, Clone)]
pub enum SweepEvent {
    Column(Column),
    /// The sweep ended: ran to completion, was cancelled, or failed.
    Finished {
        complete: bool,
        error: Option<String>,
    },
}

/// `run_sweep` on its own thread. Dropping it raises the cancel flag (the thread stops after
/// the batch of columns it is integrating) without waiting for it.
#[derive(Debug)]
pub struct SweepThread {
    cancel: Arc<AtomicBool>,
    rx: Receiver<SweepEvent>,
    handle: Option<JoinHandle<()>>,
}

/// What [`SweepThread::wait`] found after the thread ended.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SweepOutcome {
    /// Columns sent and not yet received.
    pub columns: usize,
    /// The sweep's end: completed (true) or cancelled / failed (false); None if not sent.
    pub complete: Option<bool>,
}

/// Rayon threads of the sweep: all cores but one (the live integrator's), at least one.
pub fn sweep_pool_threads() -> usize {
    std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .saturating_sub(1)
        .max(1)
}

impl SweepThread {
    /// Start `spec` on a new thread with a rayon pool of `threads` threads.
    pub fn spawn(spec: SweepSpec, threads: usize) -> std::io::Result<Self> {
        let cancel = Arc::new(AtomicBool::new(false));
        let (tx, rx) = channel();
        let flag = Arc::clone(&cancel);
        let handle = std::thread::Builder::new()
            .name(SWEEP_THREAD_NAME.into())
            .spawn(move || {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads.max(1))
                    .thread_name(|i| format!("{SWEEP_THREAD_NAME}-{i}"))
                    .build();
                let on_column = |c: &Column| {
                    // the receiver is gone only when the view was dropped: stop then too
                    if tx.send(SweepEvent::Column(c.clone())).is_err() {
                        flag.store(true, Ordering::Relaxed);
                    }
                };
                let outcome = match pool {
                    Ok(pool) => pool.install(|| run_sweep(&spec, on_column, Some(&flag))),
                    Err(e) => Err(crate::error::Error::Io(format!(
                        "cannot start the sweep's thread pool: {e}"
                    ))),
                };
                let finished = match outcome {
                    Ok(d) => SweepEvent::Finished {
                        complete: d.complete,
                        error: None,
                    },
                    Err(e) => SweepEvent::Finished {
                        complete: false,
                        error: Some(e.to_string()),
                    },
                };
                let _ = tx.send(finished);
            })?;
        Ok(SweepThread {
            cancel,
            rx,
            handle: Some(handle),
        })
    }

    /// Raise the cancel flag.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// The cancel flag (for tests and the event loop).
    pub fn cancel_flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.cancel)
    }

    /// Has the thread ended?
    pub fn is_finished(&self) -> bool {
        self.handle.as_ref().is_none_or(JoinHandle::is_finished)
    }

    /// Wait for the thread to end and read what it sent that was not received yet: the
    /// columns and whether the sweep completed. Err with the panic message if it panicked.
    pub fn wait(mut self) -> std::result::Result<SweepOutcome, String> {
        if let Some(h) = self.handle.take() {
            h.join().map_err(|p| {
                p.downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "the sweep thread panicked".into())
            })?;
        }
        let mut out = SweepOutcome::default();
        while let Ok(ev) = self.rx.try_recv() {
            match ev {
                SweepEvent::Column(_) => out.columns += 1,
                SweepEvent::Finished { complete, .. } => out.complete = Some(complete),
            }
        }
        Ok(out)
    }

    fn try_recv(&self) -> std::result::Result<SweepEvent, TryRecvError> {
        self.rx.try_recv()
    }
}

impl Drop for SweepThread {
    fn drop(&mut self) {
        self.cancel();
    }
}

/// One finished column as the view draws it: the observables of its finite section points.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewColumn {
    pub value: f64,
    /// β of each finite section point, wrapped to (−π, π].
    pub beta: Vec<f64>,
    /// v of each finite section point.
    pub v: Vec<f64>,
    pub attractor: Option<Attractor>,
    pub diverged: Option<String>,
}

impl ViewColumn {
    /// Keep the finite points of `c`.
    pub fn from_column(c: &Column) -> Self {
        let (beta, v) = c
            .points
            .iter()
            .filter(|p| p[0].is_finite() && p[1].is_finite())
            .map(|p| (wrap_angle(p[0]), p[1]))
            .unzip();
        ViewColumn {
            value: c.value,
            beta,
            v,
            attractor: c.attractor.clone(),
            diverged: c.diverged.clone(),
        }
    }

    /// The values of `obs`.
    pub fn of(&self, obs: Observable) -> &[f64] {
        match obs {
            Observable::Beta => &self.beta,
            Observable::V => &self.v,
        }
    }

    /// `period-4 · 100 points`, `not periodic · 100 points`, `diverged`.
    pub fn describe(&self) -> String {
        if let Some(d) = &self.diverged {
            return format!("diverged: {d}");
        }
        let kind = match &self.attractor {
            Some(Attractor::Periodic { period, rotation }) if *rotation != 0.0 => {
                format!("period-{period} (rotating {rotation:+})")
            }
            Some(a) => a.label(),
            None => "not periodic".into(),
        };
        format!("{kind} · {} points", self.beta.len())
    }
}

/// Where the sweep is.
#[derive(Debug, Clone, PartialEq)]
pub enum SweepStatus {
    Running,
    Complete {
        seconds: f64,
    },
    Cancelled,
    /// The range could not be swept (the reason) or the sweep failed.
    Failed(String),
}

/// The Bifurcation view's state.
#[derive(Debug)]
pub struct BifurcationView {
    /// docs/model.md name of the swept parameter.
    pub param: &'static str,
    /// Its value when the sweep started (marked by a vertical line).
    pub current: f64,
    /// Half-width of the range around `current`.
    pub half_width: f64,
    /// The swept values (empty when the range could not be swept).
    pub values: Vec<f64>,
    /// Column `i` once it has arrived.
    pub columns: Vec<Option<ViewColumn>>,
    pub received: usize,
    /// Index into `values`.
    pub cursor: usize,
    pub observable: Observable,
    pub status: SweepStatus,
    /// The sweep (None for a sweep fed by hand, as the tests do, or after it ended).
    pub thread: Option<SweepThread>,
    /// The validated sweep this view shows (None when the range could not be swept).
    pub spec: Option<SweepSpec>,
    started: Instant,
    /// The sweep starts every value from the live state (else from the preset's x0).
    pub from_live_state: bool,
    /// Run by the thread (rates are shown) rather than fed by hand.
    timed: bool,
}

/// The default half-width of the range around `value`: ±10 %, or ±0.1 around 0.
pub fn default_half_width(value: f64) -> f64 {
    if value == 0.0 || !value.is_finite() {
        ZERO_VALUE_HALF_WIDTH
    } else {
        DEFAULT_RELATIVE_HALF_WIDTH * value.abs()
    }
}

/// The sweep of `param` over `current ± half_width` on `base` with the live parameters: the
/// whole range if every value gives a valid model, else the valid side (e.g. d just below 1:
/// `current − h … current`); the error of the whole range when neither side is valid.
pub fn sweep_around(
    base: &Preset,
    params: &Params,
    param: &str,
    current: f64,
    half_width: f64,
) -> Result<SweepSpec> {
    let mut preset = base.clone();
    preset.params = *params;
    preset.run.periods = DEFAULT_SWEEP_PERIODS;
    let options = SweepOptions {
        seeding: Seeding::Fresh,
        both_ways: false,
        lyapunov: false,
    };
    let ranges = [
        (current - half_width, current + half_width),
        (current, current + half_width),
        (current - half_width, current),
    ];
    let mut first_error = None;
    for (from, to) in ranges {
        match SweepSpec::new(preset.clone(), param, (from, to, SWEEP_COLUMNS), options) {
            Ok(s) => return Ok(s),
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    Err(first_error.expect("three ranges were tried"))
}

impl BifurcationView {
    /// The view of a sweep of `param` around its value in `params`; `background` starts the
    /// sweep thread (otherwise columns are fed through [`BifurcationView::accept`]).
    pub fn start(
        base: &Preset,
        params: &Params,
        param: &'static str,
        half_width: f64,
        observable: Observable,
        background: bool,
    ) -> Self {
        let current = params.get(param).unwrap_or(f64::NAN);
        let mut view = BifurcationView {
            param,
            current,
            half_width,
            values: Vec::new(),
            columns: Vec::new(),
            received: 0,
            cursor: 0,
            observable,
            status: SweepStatus::Running,
            thread: None,
            spec: None,
            started: Instant::now(),
            timed: background,
            from_live_state: false,
        };
        match sweep_around(base, params, param, current, half_width) {
            Ok(spec) => {
                view.values = spec.values.clone();
                view.columns = vec![None; spec.values.len()];
                view.cursor = view.nearest_index(current);
                if background {
                    match SweepThread::spawn(spec.clone(), sweep_pool_threads()) {
                        Ok(t) => view.thread = Some(t),
                        Err(e) => {
                            view.status =
                                SweepStatus::Failed(format!("cannot start the sweep thread: {e}"))
                        }
                    }
                }
                view.spec = Some(spec);
            }
            Err(e) => {
                view.status = SweepStatus::Failed(format!(
                    "{} cannot be swept around {}: {e}",
                    paper_symbol(param),
                    crate::tui::app::fmt_value(current)
                ))
            }
        }
        view
    }

    /// Index of the swept value nearest `x`.
    pub fn nearest_index(&self, x: f64) -> usize {
        let mut best = 0;
        for (i, v) in self.values.iter().enumerate() {
            if (v - x).abs() < (self.values[best] - x).abs() {
                best = i;
            }
        }
        best
    }

    /// Take in one column (from the thread or a test).
    pub fn accept(&mut self, c: &Column) {
        if let Some(slot) = self.columns.get_mut(c.index) {
            if slot.is_none() {
                self.received += 1;
            }
            *slot = Some(ViewColumn::from_column(c));
        }
    }

    /// The sweep ended (`complete` false: cancelled or stopped by `error`).
    pub fn finish(&mut self, complete: bool, error: Option<String>) {
        self.status = match error {
            Some(e) => SweepStatus::Failed(e),
            None if complete => SweepStatus::Complete {
                seconds: self.started.elapsed().as_secs_f64(),
            },
            None => SweepStatus::Cancelled,
        };
    }

    /// Drain the sweep thread's channel; true when anything arrived.
    pub fn poll(&mut self) -> bool {
        let mut changed = false;
        loop {
            let ev = match &self.thread {
                Some(t) => t.try_recv(),
                None => return changed,
            };
            match ev {
                Ok(SweepEvent::Column(c)) => self.accept(&c),
                Ok(SweepEvent::Finished { complete, error }) => {
                    self.finish(complete, error);
                    self.thread = None;
                }
                Err(TryRecvError::Empty) => return changed,
                Err(TryRecvError::Disconnected) => {
                    self.finish(false, Some("the sweep thread stopped unexpectedly".into()));
                    self.thread = None;
                }
            }
            changed = true;
        }
    }

    /// Stop the sweep (the thread ends after its current batch); returns the thread so a caller
    /// can wait for it.
    pub fn cancel(&mut self) -> Option<SweepThread> {
        let t = self.thread.take();
        if let Some(t) = &t {
            t.cancel();
        }
        if self.status == SweepStatus::Running {
            self.status = SweepStatus::Cancelled;
        }
        t
    }

    /// Fraction of the columns received.
    pub fn progress(&self) -> f64 {
        if self.values.is_empty() {
            return 0.0;
        }
        self.received as f64 / self.values.len() as f64
    }

    /// Columns per second since the sweep started: None before the first column and for a
    /// sweep fed by hand (no clock: the test snapshots stay deterministic).
    pub fn columns_per_second(&self) -> Option<f64> {
        if self.received == 0 || !self.timed {
            return None;
        }
        let secs = match self.status {
            SweepStatus::Complete { seconds } => seconds,
            SweepStatus::Running => self.started.elapsed().as_secs_f64(),
            _ => return None,
        };
        Some(self.received as f64 / secs.max(1e-9))
    }

    /// Move the cursor by `delta` columns (clamped to the range).
    pub fn move_cursor(&mut self, delta: i64) {
        if self.values.is_empty() {
            return;
        }
        let last = self.values.len() as i64 - 1;
        self.cursor = (self.cursor as i64 + delta).clamp(0, last) as usize;
    }

    /// The swept value under the cursor.
    pub fn cursor_value(&self) -> Option<f64> {
        self.values.get(self.cursor).copied()
    }

    /// The column under the cursor, once it has arrived.
    pub fn cursor_column(&self) -> Option<&ViewColumn> {
        self.columns.get(self.cursor).and_then(Option::as_ref)
    }

    /// First and last swept value.
    pub fn range(&self) -> Option<(f64, f64)> {
        Some((*self.values.first()?, *self.values.last()?))
    }
}
