//! The dashboard as a whole: its components and what connects them. `App` knows nothing of the
//! terminal or the worker thread: keys come in as key events (or [`Event`]s), commands for
//! the worker go out through [`App::take_commands`], the worker's [`Snapshot`]s come in
//! through [`App::apply`], and the background jobs report into the event channel the App
//! holds ([`App::inbox`]).
//!
//! The focused component's key table decides what a key does (`app/dispatch.rs`); `&App` is a
//! [`Widget`](ratatui::widgets::Widget) drawing the components (`app/render.rs`), changing
//! nothing.

mod dispatch;
mod export;
mod render;
mod tune;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::model::Params;
use crate::preset::Preset;
use crate::tui::analysis_popup::AnalysisView;
use crate::tui::basins_view::BasinsView;
use crate::tui::bifurcation::branches::BranchState;
use crate::tui::bifurcation::BifurcationView;
use crate::tui::config::UserPreset;
use crate::tui::dashboard::Dashboard;
use crate::tui::editor::{fmt_value, Edit, ParamEditor};
use crate::tui::export::ImageFormat;
use crate::tui::help::Help;
use crate::tui::job::{Event, Inbox, Job, JobError, JobEvent, JobId, JobKind, Report};
use crate::tui::live::{Live, Rates};
use crate::tui::message::{Message, MessageLine};
use crate::tui::orbit::OrbitState;
use crate::tui::picker::Picker;
use crate::tui::protocol::{Command, Snapshot};
use crate::tui::speed::Speed;
use crate::tui::tuning::Tuning;
use crate::tui::undo::{Change, UndoHistory};

/// How the App was started.
#[derive(Debug, Clone)]
pub struct AppOptions {
    /// Non-braille markers and ASCII-only glyphs.
    pub ascii: bool,
    /// Where `s` writes presets.
    pub save_dir: PathBuf,
    /// Where `E` creates its export folders (None: in `save_dir`).
    pub export_dir: Option<PathBuf>,
    /// The image format of the exported figures.
    pub export_format: ImageFormat,
    /// Draw in colour (false: every cell in the terminal's own colours, as with `NO_COLOR`).
    pub colours: bool,
    /// The user's presets, listed in the picker after the bundled ones.
    pub user_presets: Vec<UserPreset>,
    /// The bifurcation view runs its sweep as a job (false: columns are fed by hand through
    /// [`BifurcationView::accept`], as the tests do).
    pub background_sweeps: bool,
}

impl Default for AppOptions {
    fn default() -> Self {
        AppOptions {
            ascii: false,
            save_dir: PathBuf::from("."),
            export_dir: None,
            export_format: ImageFormat::Png,
            colours: true,
            user_presets: Vec::new(),
            background_sweeps: true,
        }
    }
}

/// Which component has the keyboard.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Dashboard,
    /// Typing a value for the selected parameter.
    Input,
    Help,
    Picker,
    /// The full-screen basin map.
    Basins,
    /// The full-screen bifurcation view.
    Bifurcation,
    /// One dashboard pane full screen (F1–F4).
    Fullscreen,
}

/// The dashboard: its components, the message line, the commands for the worker and the
/// event channel of its jobs.
#[derive(Debug)]
pub struct App {
    options: AppOptions,
    /// The preset loaded (its initial condition and run settings; its parameters as loaded).
    preset: Preset,
    mode: Mode,
    message: MessageLine,
    outbox: Vec<Command>,
    dirty: bool,
    quit: bool,
    inbox: Inbox,
    editor: ParamEditor,
    live: Live,
    dashboard: Dashboard,
    basins: BasinsView,
    /// The bifurcation view's sweep and diagram (kept after leaving the view, sweep stopped).
    bifurcation: Option<BifurcationView>,
    help: Help,
    picker: Picker,
    /// The parameter changes that `u` undoes and `Ctrl-R` redoes.
    undo: UndoHistory,
    /// The parameters as of the last change recorded.
    recorded: Params,
    /// The terminal's size (columns, rows), to read a mouse click against the layout.
    screen: (u16, u16),
    /// The scan tuning a control scheme's gain, while one runs.
    tuning: Tuning,
    /// The export being written, while one is.
    export: Option<Job>,
}

impl App {
    /// A dashboard on `preset` (already loaded and overridden).
    pub fn new(preset: Preset, options: AppOptions) -> Self {
        let picker = Picker::new(&preset.name, &options.user_presets);
        App {
            options,
            mode: Mode::Dashboard,
            screen: (0, 0),
            message: MessageLine::default(),
            outbox: Vec::new(),
            dirty: true,
            quit: false,
            inbox: Inbox::default(),
            editor: ParamEditor::new(&preset),
            live: Live::default(),
            dashboard: Dashboard::default(),
            basins: BasinsView::default(),
            bifurcation: None,
            help: Help::default(),
            picker,
            undo: UndoHistory::default(),
            recorded: preset.params,
            preset,
            tuning: Tuning::default(),
            export: None,
        }
    }

    /// The preset loaded.
    pub fn preset(&self) -> &Preset {
        &self.preset
    }

    /// The parameters being integrated.
    pub fn params(&self) -> &Params {
        self.editor.params()
    }

    pub fn mode(&self) -> Mode {
        self.mode
    }

    pub fn message(&self) -> Option<&Message> {
        self.message.get()
    }

    /// `q` or Ctrl-C was pressed.
    pub fn should_quit(&self) -> bool {
        self.quit
    }

    pub fn options(&self) -> &AppOptions {
        &self.options
    }

    pub fn editor(&self) -> &ParamEditor {
        &self.editor
    }

    pub fn live(&self) -> &Live {
        &self.live
    }

    pub fn dashboard(&self) -> &Dashboard {
        &self.dashboard
    }

    /// The IHB orbit over the phase portrait.
    pub fn orbit(&self) -> &OrbitState {
        self.dashboard.orbit()
    }

    /// The analysis popup's content, while it is open.
    pub fn analysis(&self) -> Option<&AnalysisView> {
        self.dashboard.analysis().view()
    }

    pub fn basins(&self) -> &BasinsView {
        &self.basins
    }

    /// The basin view (a map computed elsewhere is shown with [`BasinsView::show_map`]).
    pub fn basins_mut(&mut self) -> &mut BasinsView {
        &mut self.basins
    }

    pub fn bifurcation(&self) -> Option<&BifurcationView> {
        self.bifurcation.as_ref()
    }

    /// The bifurcation view (a sweep fed by hand takes its columns through it).
    pub fn bifurcation_mut(&mut self) -> Option<&mut BifurcationView> {
        self.bifurcation.as_mut()
    }

    pub fn help(&self) -> &Help {
        &self.help
    }

    pub fn picker(&self) -> &Picker {
        &self.picker
    }

    /// The event channel: the jobs send into it, the event loop receives from it.
    pub fn inbox(&self) -> &Inbox {
        &self.inbox
    }

    /// Name of the selected model parameter.
    pub fn selected_name(&self) -> &'static str {
        self.editor.selected_name()
    }

    /// Step of the selected model parameter.
    pub fn selected_step(&self) -> f64 {
        self.editor.selected_step()
    }

    pub fn paused(&self) -> bool {
        self.live.paused()
    }

    pub fn speed(&self) -> Speed {
        self.live.speed()
    }

    /// The section period Ts of the current parameters (2π/η, or 2π/η_s for an η_s section).
    pub fn section_period(&self) -> f64 {
        let p = self.editor.params();
        let omega = match self.preset.run.section {
            crate::integrate::Section::Eta => p.eta,
            crate::integrate::Section::EtaS => p.eta_s,
        };
        std::f64::consts::TAU / omega
    }

    /// The commands produced by key handling since the last call, in order.
    pub fn take_commands(&mut self) -> Vec<Command> {
        std::mem::take(&mut self.outbox)
    }

    /// Something changed since the last [`App::mark_drawn`].
    pub fn is_dirty(&self) -> bool {
        self.dirty
    }

    /// The frame is on screen (the snapshots it shows free their places in the queue).
    pub fn mark_drawn(&mut self) {
        self.dirty = false;
        self.live.drawn();
    }

    /// Force a redraw (a new measurement).
    pub fn mark_dirty(&mut self) {
        self.dirty = true;
    }

    /// The terminal is `width` × `height` characters (the basin view sizes its grid by it).
    pub fn resize(&mut self, width: u16, height: u16) {
        self.screen = (width, height);
        self.basins.set_screen(width, height);
        self.help.set_screen(height);
        self.dirty = true;
    }

    /// Switch ASCII-only glyphs on or off.
    pub fn set_ascii(&mut self, ascii: bool) {
        self.options.ascii = ascii;
        self.dirty = true;
    }

    /// The worker was started at `speed` (the hidden benchmark mode starts it at full speed).
    pub fn started_at_speed(&mut self, speed: Speed) {
        self.live.set_speed(speed);
    }

    /// Record throughput and frame rate measured by the event loop.
    pub fn set_measurements(&mut self, rates: Option<Rates>, fps: Option<f64>) {
        self.live.set_measurements(rates, fps);
        self.dirty = true;
    }

    /// The worker thread died with this panic message.
    pub fn worker_panicked(&mut self, message: String) {
        self.message
            .error(format!("the integrator thread panicked: {message}"));
        self.live.panicked(message);
        self.dirty = true;
    }

    /// Take in one snapshot from the worker.
    pub fn apply(&mut self, s: Snapshot) {
        self.dirty = true;
        self.live.apply(s, &mut self.message);
    }

    /// Validate and apply `name = value`; an invalid value changes nothing and says why.
    pub fn set_param(&mut self, name: &str, value: f64) {
        let edit = self.editor.set_param(name, value, &mut self.message);
        self.after_edit(edit);
    }

    /// What the rest of the dashboard does after an edit: new parameters stop the sweep of
    /// the old ones, forget their orbit and go to the worker; a new control goes to the worker.
    fn after_edit(&mut self, edit: Edit) {
        match edit {
            Edit::None => {}
            Edit::Params => {
                self.cancel_tuning("the parameters changed");
                self.record_change();
                self.params_changed();
                self.stop_sweep();
                self.outbox.push(Command::SetParams(*self.editor.params()));
            }
            Edit::Control => self.outbox.push(Command::SetControl(Box::new(
                self.editor.effective_control(),
            ))),
            Edit::Start => self.outbox.push(Command::ResetTo(self.editor.start())),
        }
    }

    /// Start a new trajectory from `x` at the preset's τ0 (parameters kept); the panel's β0 and
    /// v0 show it. `from` says where the state came from, for the message line.
    pub fn start_from(&mut self, x: [f64; 2], from: &str) {
        self.editor.set_start(x);
        self.dashboard.set_multi(false);
        self.outbox.push(Command::ResetTo(x));
        self.message.info(format!(
            "started from {from} (β0 = {}, v0 = {}), parameters kept; \
             r returns to the preset's initial condition",
            fmt_value((x[0] * 1e6).round() / 1e6),
            fmt_value((x[1] * 1e6).round() / 1e6)
        ));
    }

    /// Record the change from the last recorded parameters, if there is one.
    fn record_change(&mut self) {
        let now = *self.editor.params();
        if now != self.recorded {
            self.undo.record(Change {
                before: self.recorded,
                after: now,
                what: self.editor.changes_from(&self.recorded).join(", "),
            });
            self.recorded = now;
        }
    }

    /// `u` (`redo` false) or `Ctrl-R`: go back to the parameters before the last change, or
    /// forward to those after the change undone last; the message says which and shows the
    /// history.
    pub fn undo_redo(&mut self, redo: bool) {
        let change = if redo {
            self.undo.redo()
        } else {
            self.undo.undo()
        };
        let Some(change) = change else {
            let what = if redo {
                "nothing to redo"
            } else {
                "nothing to undo"
            };
            self.message.info(format!("{what} · {}", self.undo.line()));
            return;
        };
        let target = if redo { change.after } else { change.before };
        let mut ignored = MessageLine::default();
        for name in crate::tui::editor::PARAM_ORDER {
            if let Some(v) = target
                .get(name)
                .filter(|v| self.editor.params().get(name) != Some(*v))
            {
                self.editor.set_param(name, v, &mut ignored);
            }
        }
        self.recorded = *self.editor.params();
        self.after_edit(Edit::Params);
        let verb = if redo { "redid" } else { "undid" };
        self.message
            .info(format!("{verb} {} · {}", change.what, self.undo.line()));
    }

    /// The parameters changed: the orbit belonged to the old ones, the analysis is redone.
    fn params_changed(&mut self) {
        let params = *self.editor.params();
        self.dashboard.orbit_mut().params_changed(&params);
        self.dashboard.analysis_mut().params_changed(&params);
    }

    /// Stop the running sweep (its job ends after its current batch).
    pub fn stop_sweep(&mut self) {
        if let Some(b) = self.bifurcation.as_mut() {
            b.stop();
        }
    }

    /// Take in one event: a key, a resize or a job's message.
    pub fn handle_event(&mut self, event: Event) {
        match event {
            Event::Key(k) => self.handle_key(k),
            Event::Mouse(m) => self.handle_mouse(m),
            Event::Resize(w, h) => self.resize(w, h),
            Event::Job(id, e) => self.job_event(id, e),
        }
    }

    /// A job's message; those of jobs nobody waits for any more are dropped.
    fn job_event(&mut self, id: JobId, event: JobEvent) {
        let changed = match (id.kind, event) {
            (JobKind::Integrator, JobEvent::Progress(Report::Snapshot(s, slot))) => {
                self.apply(*s);
                self.live.hold(slot);
                true
            }
            (JobKind::Integrator, JobEvent::Done(result)) => match result {
                Ok(_) => false,
                Err(JobError::Panicked(m) | JobError::Failed(m)) => {
                    self.worker_panicked(m);
                    true
                }
            },
            (JobKind::Orbit, JobEvent::Done(result)) => {
                self.dashboard
                    .orbit_mut()
                    .finished(id, result, &mut self.message)
            }
            (JobKind::Sweep, e) => self
                .bifurcation
                .as_mut()
                .is_some_and(|b| b.on_job_event(id, e)),
            (JobKind::Branches, e) => self.bifurcation.as_mut().is_some_and(|b| {
                let changed = b.on_branches_event(id, e);
                if changed {
                    match b.branches() {
                        BranchState::Failed(m) => self.message.error(format!("continuation: {m}")),
                        BranchState::Shown(s) => self.message.info(s.summary(b.param())),
                        _ => {}
                    }
                }
                changed
            }),
            (JobKind::Basins, JobEvent::Done(result)) => {
                self.basins.finished(id, result, self.inbox.sender())
            }
            (JobKind::Tune, e) => self.tune_event(id, e),
            (JobKind::Export, JobEvent::Done(result)) => self.export_finished(id, result),
            _ => false,
        };
        if changed {
            self.dirty = true;
        }
    }

    /// Update what depends on the clock (the basin computation's elapsed time).
    pub fn tick(&mut self) {
        if self.basins.tick() {
            self.dirty = true;
        }
    }

    /// Take in every event queued (never waits), then [`App::tick`].
    pub fn pump(&mut self) {
        while let Some(e) = self.inbox.try_recv() {
            self.handle_event(e);
        }
        self.tick();
    }

    /// Is a background computation (orbit, basin map, sweep) running or waiting?
    pub fn is_busy(&self) -> bool {
        matches!(self.dashboard.orbit(), OrbitState::Computing { .. })
            || self.basins.is_computing()
            || self.bifurcation.as_ref().is_some_and(|b| {
                b.job().is_some() || matches!(b.branches(), BranchState::Computing { .. })
            })
            || self.tuning.is_running()
            || self.export.is_some()
    }

    /// Take in events until no background computation is left, for at most `timeout` (tests
    /// and scripted runs; the event loop never waits for a job). True when nothing is left.
    pub fn wait_background(&mut self, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        loop {
            self.pump();
            if !self.is_busy() {
                return true;
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return false;
            }
            if let Some(e) = self.inbox.recv_timeout(left.min(Duration::from_millis(50))) {
                self.handle_event(e);
            }
        }
    }

    /// The preset that `s` writes: the current parameters with the loaded preset's initial
    /// condition and run settings.
    pub fn preset_to_save(&self) -> Preset {
        let changed = self.editor.changes_from(&self.preset.params);
        let mut p = self.preset.clone();
        p.params = *self.editor.params();
        p.description = if changed.is_empty() {
            format!(
                "{} (saved from the pendulab dashboard)",
                self.preset.description
            )
        } else {
            format!(
                "{} (saved from the pendulab dashboard; changed: {})",
                self.preset.description,
                changed.join(", ")
            )
        };
        p
    }
}

/// Create `<dir>/<name>-saved.toml` (or `-saved-2`, `-saved-3`, …), never overwriting a file.
pub fn save_new_file(dir: &Path, name: &str, text: &str) -> std::io::Result<PathBuf> {
    use std::io::Write;
    let stem: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    for k in 1..1000 {
        let file = if k == 1 {
            format!("{stem}-saved.toml")
        } else {
            format!("{stem}-saved-{k}.toml")
        };
        let path = dir.join(file);
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
        {
            Ok(mut f) => {
                f.write_all(text.as_bytes())?;
                return Ok(path);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(std::io::Error::other(format!(
        "{stem}-saved-1..999.toml all exist in {}",
        dir.display()
    )))
}
