//! The dashboard's bifurcation view (`D`): a sweep of the selected parameter around its current
//! value ([`crate::analysis::bifurcation`], fresh seeding, the SIMD ensemble) run as a sweep
//! [`Job`] — with its own rayon pool, one core less than the machine has, so the live
//! integrator keeps a core — and drawn as its columns arrive (`bifurcation/render.rs`): the
//! range, the columns received so far (non-finite points filtered), the cursor, the observable.
//! Leaving the view or changing a parameter cancels the sweep (it stops after the batch of
//! columns it is integrating; what it still sends is dropped).

pub mod branches;
pub mod render;

use std::sync::atomic::Ordering;
use std::sync::mpsc::Sender;
use std::time::Instant;

use ratatui::crossterm::event::KeyCode;

use crate::analysis::bifurcation::{
    paper_symbol, run_sweep, Column, Seeding, SweepOptions, SweepSpec, DEFAULT_SWEEP_PERIODS,
};
use crate::analysis::{Attractor, Observable};
use crate::error::Result;
use crate::model::{wrap_angle, Params};
use crate::preset::Preset;
use crate::tui::editor::fmt_value;
use crate::tui::job::{Event, Job, JobError, JobEvent, JobId, JobKind, Output, Report};
use crate::tui::keys::{bind, ch, hint, hint_keys, key, shift, KeyTable};
use branches::{seed_column, BranchRequest, BranchState};

/// Values of a sweep in the view.
pub const SWEEP_COLUMNS: usize = 200;
/// Half-width of the default range, relative to |value| (±10 %).
pub const DEFAULT_RELATIVE_HALF_WIDTH: f64 = 0.1;
/// Half-width used for a parameter whose value is 0 (j12, j13, j23 of a symmetric body).
pub const ZERO_VALUE_HALF_WIDTH: f64 = 0.1;

/// Keys of the bifurcation view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BifurcationAction {
    /// Back to the dashboard (stops the sweep).
    Back,
    /// Move the column cursor by this many columns.
    Cursor(i64),
    /// Jump the live panes to the cursor's value.
    Jump,
    /// Double (zoom out, `-`) / halve (zoom in, `+`) the swept range and sweep again.
    Widen,
    Narrow,
    /// Show β or v.
    ToggleObservable,
    /// Sweep again.
    Restart,
    /// Continue the periodic orbit nearest the cursor across the range (the branches overlay).
    Branches,
    /// Export the diagram (figure, points as CSV, preset) into a new folder.
    Export,
    Quit,
}

use BifurcationAction as A;

pub const KEYS: KeyTable<BifurcationAction> = KeyTable {
    title: "bifurcation view (D)",
    bindings: &[
        bind(
            &[ch('D'), key(KeyCode::Esc)],
            "back to the dashboard (stops the sweep)",
            A::Back,
            hint_keys(1, "Esc", "back"),
        ),
        bind(
            &[key(KeyCode::Left), ch('h')],
            "move the column cursor left",
            A::Cursor(-1),
            hint_keys(2, "←→", "cursor"),
        ),
        bind(
            &[key(KeyCode::Right), ch('l')],
            "move the column cursor right",
            A::Cursor(1),
            None,
        ),
        bind(
            &[shift(KeyCode::Left), ch('H')],
            "move the cursor 10 columns left",
            A::Cursor(-10),
            None,
        ),
        bind(
            &[shift(KeyCode::Right), ch('L')],
            "move the cursor 10 columns right",
            A::Cursor(10),
            None,
        ),
        bind(
            &[key(KeyCode::Enter)],
            "jump the live panes to the cursor's value (back to the dashboard)",
            A::Jump,
            hint(3, "jump"),
        ),
        bind(
            &[ch('+'), ch('=')],
            "zoom in: narrow the range 2× and sweep again",
            A::Narrow,
            hint_keys(4, "+-", "zoom"),
        ),
        bind(
            &[ch('-')],
            "zoom out: widen the range 2× and sweep again",
            A::Widen,
            None,
        ),
        bind(
            &[ch('o')],
            "show β (wrapped) or v on the section",
            A::ToggleObservable,
            hint(5, "β/v"),
        ),
        bind(&[ch('r')], "sweep again", A::Restart, hint(6, "restart")),
        bind(
            &[ch('c')],
            "continue the periodic orbit nearest the cursor across the range: its branches \
             (stable solid, unstable dotted) and the fold / period-doubling points on them",
            A::Branches,
            hint(7, "branches"),
        ),
        bind(
            &[ch('E')],
            "export the diagram: figure, CSV and the preset, into a new folder",
            A::Export,
            hint(8, "export"),
        ),
        bind(&[ch('q')], "quit", A::Quit, hint(0, "quit")),
    ],
};

/// What a key of the view asks of the dashboard.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BifurcationOutcome {
    Stay,
    /// Back to the dashboard.
    Leave,
    /// Sweep `param` again over ± `half_width`.
    Sweep {
        param: &'static str,
        half_width: f64,
        observable: Observable,
    },
    /// Back to the dashboard with `param` set to `value` (when the cursor has one).
    Jump {
        param: &'static str,
        value: Option<f64>,
    },
    /// Start the continuation overlay ([`BifurcationView::start_branches`]).
    Branches,
    /// Export the diagram on screen.
    Export,
    Quit,
}

/// Rayon threads of the sweep: all cores but one (the live integrator's), at least one.
pub fn sweep_pool_threads() -> usize {
    std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .saturating_sub(1)
        .max(1)
}

/// Start `spec` as a sweep job with a rayon pool of `threads` threads: each column is
/// reported as it finishes, the job ends with whether the sweep completed.
pub fn spawn_sweep(
    spec: SweepSpec,
    threads: usize,
    events: &Sender<Event>,
) -> std::io::Result<Job> {
    Job::spawn(JobKind::Sweep, events, move |job| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .thread_name(|i| format!("{}-{i}", JobKind::Sweep.thread_name()))
            .build();
        let on_column = |c: &Column| {
            // nobody receives only once the dashboard has closed: stop then too
            if !job.report(Report::Column(Box::new(c.clone()))) {
                job.cancel_flag().store(true, Ordering::Relaxed);
            }
        };
        let outcome = match pool {
            Ok(pool) => pool.install(|| run_sweep(&spec, on_column, Some(job.cancel_flag()))),
            Err(e) => Err(crate::error::Error::thread_pool(
                "cannot start the sweep's thread pool",
                e,
            )),
        };
        outcome
            .map(|d| Output::Sweep {
                complete: d.complete,
            })
            .map_err(|e| e.to_string())
    })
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

/// The bifurcation view's state.
#[derive(Debug)]
pub struct BifurcationView {
    /// docs/model.md name of the swept parameter.
    param: &'static str,
    /// Its value when the sweep started (marked by a vertical line).
    current: f64,
    /// Half-width of the range around `current`.
    half_width: f64,
    /// The swept values (empty when the range could not be swept).
    values: Vec<f64>,
    /// Column `i` once it has arrived.
    columns: Vec<Option<ViewColumn>>,
    received: usize,
    /// Index into `values`.
    cursor: usize,
    observable: Observable,
    status: SweepStatus,
    /// The sweep (None for a sweep fed by hand, as the tests do, or after it ended).
    job: Option<Job>,
    /// The validated sweep this view shows (None when the range could not be swept).
    spec: Option<SweepSpec>,
    started: Instant,
    /// Columns per second, as of the last column (None for a sweep fed by hand).
    rate: Option<f64>,
    /// The sweep starts every value from the live state (else from the preset's x0).
    from_live_state: bool,
    /// Run by a job (rates are shown) rather than fed by hand.
    timed: bool,
    /// The continuation overlay (`c`).
    branches: BranchState,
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
    /// The view of a sweep of `param` around its value in `params`, every value starting from
    /// `base.x0` (`from_live_state`: the live state); with `events` the sweep runs as a job
    /// reporting there, otherwise columns are fed through [`BifurcationView::accept`].
    pub fn start(
        base: &Preset,
        params: &Params,
        param: &'static str,
        half_width: f64,
        observable: Observable,
        from_live_state: bool,
        events: Option<&Sender<Event>>,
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
            job: None,
            spec: None,
            started: Instant::now(),
            rate: None,
            from_live_state,
            timed: events.is_some(),
            branches: BranchState::Off,
        };
        match sweep_around(base, params, param, current, half_width) {
            Ok(spec) => {
                view.values = spec.values.clone();
                view.columns = vec![None; spec.values.len()];
                view.cursor = view.nearest_index(current);
                if let Some(events) = events {
                    match spawn_sweep(spec.clone(), sweep_pool_threads(), events) {
                        Ok(job) => view.job = Some(job),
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
                    fmt_value(current)
                ))
            }
        }
        view
    }

    /// docs/model.md name of the swept parameter.
    pub fn param(&self) -> &'static str {
        self.param
    }

    /// The swept values.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Column `i` of `values`, once it has arrived.
    pub fn columns(&self) -> &[Option<ViewColumn>] {
        &self.columns
    }

    /// Columns received so far.
    pub fn received(&self) -> usize {
        self.received
    }

    /// Index of the cursor into `values`.
    pub fn cursor(&self) -> usize {
        self.cursor
    }

    pub fn observable(&self) -> Observable {
        self.observable
    }

    pub fn status(&self) -> &SweepStatus {
        &self.status
    }

    /// The validated sweep (None when the range could not be swept).
    pub fn spec(&self) -> Option<&SweepSpec> {
        self.spec.as_ref()
    }

    /// Does every value start from the live state (else from the preset's x0)?
    pub fn from_live_state(&self) -> bool {
        self.from_live_state
    }

    /// The sweep job while it runs.
    pub fn job(&self) -> Option<&Job> {
        self.job.as_ref()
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

    /// Take in one column (from the job or a test).
    pub fn accept(&mut self, c: &Column) {
        if let Some(slot) = self.columns.get_mut(c.index) {
            if slot.is_none() {
                self.received += 1;
            }
            *slot = Some(ViewColumn::from_column(c));
        }
        if self.timed && self.status == SweepStatus::Running {
            self.rate = Some(self.received as f64 / self.started.elapsed().as_secs_f64().max(1e-9));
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
        self.rate = match self.status {
            SweepStatus::Complete { seconds } if self.timed && self.received > 0 => {
                Some(self.received as f64 / seconds.max(1e-9))
            }
            _ => None,
        };
    }

    /// Take in a message of sweep job `id`; false (nothing changes) for a job no longer wanted.
    pub fn on_job_event(&mut self, id: JobId, event: JobEvent) -> bool {
        if self.job.as_ref().is_none_or(|j| j.id() != id) {
            return false;
        }
        match event {
            JobEvent::Progress(Report::Column(c)) => self.accept(&c),
            JobEvent::Progress(Report::Snapshot(..) | Report::Tuning { .. }) => return false,
            JobEvent::Done(result) => {
                self.job = None;
                match result {
                    Ok(Output::Sweep { complete }) => self.finish(complete, None),
                    Ok(_) => self.finish(false, Some("the sweep stopped without a result".into())),
                    Err(JobError::Failed(e)) => self.finish(false, Some(e)),
                    Err(JobError::Panicked(m)) => {
                        self.finish(false, Some(format!("the sweep thread panicked: {m}")))
                    }
                }
            }
        }
        true
    }

    /// The continuation overlay.
    pub fn branches(&self) -> &BranchState {
        &self.branches
    }

    /// Start the continuation overlay from the periodic column nearest the cursor, as a job
    /// reporting to `events`; the message to show, or why it cannot start.
    pub fn start_branches(
        &mut self,
        events: &Sender<Event>,
    ) -> std::result::Result<String, String> {
        let sym = paper_symbol(self.param);
        let (spec, range) = match (&self.spec, self.range()) {
            (Some(spec), Some(range)) => (spec, range),
            _ => return Err("no sweep to continue along".into()),
        };
        let attractors: Vec<Option<Option<Attractor>>> = self
            .columns
            .iter()
            .map(|c| c.as_ref().map(|c| c.attractor.clone()))
            .collect();
        let (i, period) = seed_column(&attractors, self.cursor).ok_or_else(|| {
            "no periodic column yet: the continuation starts from a periodic one".to_string()
        })?;
        let value = self.values[i];
        let request = BranchRequest {
            param: self.param,
            value,
            period,
            params: spec.base.params,
            x0: spec.base.x0,
            tau0: spec.base.run.tau0,
            section: spec.base.run.section,
            range,
        };
        let job = branches::spawn(request, events)
            .map_err(|e| format!("cannot start the continuation thread: {e}"))?;
        self.branches = BranchState::Computing {
            job,
            seed: (value, period),
        };
        Ok(format!(
            "continuing the period-{period} orbit from {sym} = {} across the range …",
            fmt_value(value)
        ))
    }

    /// Take in a message of continuation job `id`; false for a job no longer wanted.
    pub fn on_branches_event(&mut self, id: JobId, event: JobEvent) -> bool {
        let Some(spec) = &self.spec else {
            return false;
        };
        let (tau0, section) = (spec.base.run.tau0, spec.base.run.section);
        self.branches.finished(id, event, tau0, section)
    }

    /// Stop the sweep: the job is cancelled (it ends after its current batch; what it still
    /// sends is dropped), and a continuation still running with it.
    pub fn stop(&mut self) {
        self.job = None;
        if matches!(self.branches, BranchState::Computing { .. }) {
            self.branches = BranchState::Off;
        }
        if self.status == SweepStatus::Running {
            self.status = SweepStatus::Cancelled;
        }
    }

    /// Fraction of the columns received.
    pub fn progress(&self) -> f64 {
        if self.values.is_empty() {
            return 0.0;
        }
        self.received as f64 / self.values.len() as f64
    }

    /// Columns per second: None before the first column and for a sweep fed by hand (no
    /// clock: the test snapshots stay deterministic).
    pub fn columns_per_second(&self) -> Option<f64> {
        self.rate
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

    /// Handle a key of the view.
    pub fn action(&mut self, action: BifurcationAction) -> BifurcationOutcome {
        match action {
            A::Back => return BifurcationOutcome::Leave,
            A::Quit => return BifurcationOutcome::Quit,
            A::Cursor(delta) => self.move_cursor(delta),
            A::ToggleObservable => {
                self.observable = match self.observable {
                    Observable::Beta => Observable::V,
                    Observable::V => Observable::Beta,
                }
            }
            A::Widen | A::Narrow | A::Restart => {
                let factor = match action {
                    A::Widen => 2.0,
                    A::Narrow => 0.5,
                    _ => 1.0,
                };
                return BifurcationOutcome::Sweep {
                    param: self.param,
                    half_width: self.half_width * factor,
                    observable: self.observable,
                };
            }
            A::Jump => {
                return BifurcationOutcome::Jump {
                    param: self.param,
                    value: self.cursor_value(),
                }
            }
            A::Branches => return BifurcationOutcome::Branches,
            A::Export => return BifurcationOutcome::Export,
        }
        BifurcationOutcome::Stay
    }
}
