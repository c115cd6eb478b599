//! The dashboard's state and its key handling. `App` knows nothing of the terminal or the
//! worker thread: keys come in as [`KeyEvent`]s, commands for the worker go out through
//! [`App::take_commands`], and the worker's [`Snapshot`]s come in through [`App::apply`].

use std::path::{Path, PathBuf};

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyEventKind};

use crate::analysis::classify::{classify, PERIOD_TOL};
use crate::analysis::{Attractor, LyapunovEstimate};
use crate::control::ControlSpec;
use crate::error::Error;
use crate::model::{wrap_angle, Params};
use crate::plot::Observable;
use crate::preset::{bundled_names, Preset};
use crate::registry;
use crate::tui::basins_view::{BasinsView, Outcome};
use crate::tui::bifurcation::{default_half_width, BifurcationView, SweepThread};
use crate::tui::keys::{action_for, Action, Context};
use crate::tui::overlays::{next_order, order_for, AnalysisView, OrbitJob, OrbitState};
use crate::tui::ring::Ring;
use crate::tui::worker::{
    Command, ControlStatus, Snapshot, SpectrumSnapshot, Speed, DEFAULT_SPEED,
};

mod control_keys;

/// The parameters in the order the panel lists them ([`registry::PANEL_ORDER`]).
pub const PARAM_ORDER: [&str; 12] = registry::model_names(registry::PANEL_ORDER);

/// Step sizes `[` and `]` move through.
pub use crate::registry::STEP_LADDER;

/// Trajectory samples the phase portrait keeps (newest brightest).
pub const PHASE_CAPACITY: usize = 20_000;
/// Samples of the time-history pane.
pub const HISTORY_CAPACITY: usize = 600;
/// Section points kept since the last parameter change.
pub const SECTION_CAPACITY: usize = 50_000;
/// Section points handed to the classifier (the newest).
const CLASSIFY_WINDOW: usize = 512;
/// Points kept of each running-exponent curve (thinned by 2 when full).
pub const LYAPUNOV_POINTS: usize = 2048;
/// Periods averaged before a classification is shown.
const CLASSIFY_AFTER: usize = 64;

/// The message under the status line.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    pub text: String,
    pub error: bool,
}

/// What has the keyboard.
#[derive(Debug, Clone, PartialEq)]
pub enum Mode {
    Dashboard,
    /// Typing a value for the selected parameter.
    Input {
        buffer: String,
    },
    Help {
        scroll: usize,
    },
    Picker {
        index: usize,
    },
    /// The full-screen basin map.
    Basins,
    /// The full-screen bifurcation view (its state is [`App::bifurcation`]).
    Bifurcation,
}

impl Mode {
    /// The keymap context of this mode.
    pub fn context(&self) -> Context {
        match self {
            Mode::Dashboard => Context::Dashboard,
            Mode::Input { .. } => Context::Input,
            Mode::Help { .. } => Context::Help,
            Mode::Picker { .. } => Context::Picker,
            Mode::Basins => Context::Basins,
            Mode::Bifurcation => Context::Bifurcation,
        }
    }
}

/// The integrator as the UI sees it.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    Running,
    Paused,
    /// The trajectory diverged; the worker waits for a change.
    Diverged(Error),
    /// The integrator thread panicked (message and location).
    Panicked(String),
}

/// Running exponents against periods, thinned so a long run keeps a bounded number of points.
#[derive(Debug, Clone, Default)]
pub struct LyapunovSeries {
    pub lambda1: Vec<(f64, f64)>,
    pub lambda2: Vec<(f64, f64)>,
    /// λ1 + λ2, which must follow −c (−c + ⟨∂u/∂v⟩ under control).
    pub sum: Vec<(f64, f64)>,
    stride: u64,
}

impl LyapunovSeries {
    /// Keep period `period`'s running values if it falls on the current stride.
    pub fn push(&mut self, period: u64, l: [f64; 2]) {
        if self.stride == 0 {
            self.stride = 1;
        }
        // λ2 is NaN from the two-trajectory method (delayed, adaptive control): λ1 only
        if !period.is_multiple_of(self.stride) || !l[0].is_finite() {
            return;
        }
        let x = period as f64;
        self.lambda1.push((x, l[0]));
        if l[1].is_finite() {
            self.lambda2.push((x, l[1]));
            self.sum.push((x, l[0] + l[1]));
        }
        if self.lambda1.len() >= LYAPUNOV_POINTS {
            self.stride *= 2;
            let s = self.stride as f64;
            for v in [&mut self.lambda1, &mut self.lambda2, &mut self.sum] {
                v.retain(|(x, _)| x % s == 0.0);
            }
        }
    }

    pub fn clear(&mut self) {
        self.lambda1.clear();
        self.lambda2.clear();
        self.sum.clear();
        self.stride = 1;
    }

    pub fn is_empty(&self) -> bool {
        self.lambda1.is_empty()
    }
}

/// The spectrum prepared for plotting: (log2(ω/η), dB), peak-binned.
#[derive(Debug, Clone, Default)]
pub struct SpectrumPlot {
    pub points: Vec<(f64, f64)>,
    /// dB range shown: [peak − 80, peak + 5] rounded to 10 dB.
    pub db_range: [f64; 2],
    /// Frequency/η of the strongest line (None when the signal is constant).
    pub peak: Option<f64>,
    /// The strongest bin is below −150 dB: the motion has settled on a fixed point.
    pub flat: bool,
    pub observable: &'static str,
}

/// log2(ω/η) range of the spectrum pane: 1/16 … 4.
pub const SPECTRUM_LOG2_RANGE: [f64; 2] = [-4.0, 2.0];
const SPECTRUM_BINS: usize = 480;

impl SpectrumPlot {
    fn from_snapshot(s: &SpectrumSnapshot) -> Self {
        let [lo, hi] = SPECTRUM_LOG2_RANGE;
        let width = (hi - lo) / SPECTRUM_BINS as f64;
        let mut bins = vec![f64::NEG_INFINITY; SPECTRUM_BINS];
        for (f, p) in s
            .spectrum
            .freq_over_eta
            .iter()
            .zip(&s.spectrum.power_db)
            .skip(1)
        {
            if !(f.is_finite() && p.is_finite()) || *f <= 0.0 {
                continue;
            }
            let x = f.log2();
            if x < lo || x >= hi {
                continue;
            }
            let i = ((x - lo) / width) as usize;
            bins[i.min(SPECTRUM_BINS - 1)] = bins[i.min(SPECTRUM_BINS - 1)].max(*p);
        }
        let points: Vec<(f64, f64)> = bins
            .iter()
            .enumerate()
            .filter(|(_, p)| p.is_finite())
            .map(|(i, p)| (lo + (i as f64 + 0.5) * width, *p))
            .collect();
        let max = points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let top = if max.is_finite() {
            (max / 10.0).ceil() * 10.0 + 5.0
        } else {
            0.0
        };
        let flat = max.is_nan() || max <= -150.0;
        SpectrumPlot {
            points,
            db_range: [top - 85.0, top],
            peak: if flat { None } else { s.spectrum.peak() },
            flat,
            observable: match s.observable {
                crate::cli::spectrum::Observable::V => "v",
                _ => "β",
            },
        }
    }
}

/// How the App was started.
#[derive(Debug, Clone)]
pub struct AppOptions {
    /// Non-braille markers and ASCII-only glyphs.
    pub ascii: bool,
    /// Where `s` writes presets.
    pub save_dir: PathBuf,
    /// The bifurcation view runs its sweep on a thread (false: columns are fed by hand
    /// through [`BifurcationView::accept`], as the tests do).
    pub background_sweeps: bool,
}

impl Default for AppOptions {
    fn default() -> Self {
        AppOptions {
            ascii: false,
            save_dir: PathBuf::from("."),
            background_sweeps: true,
        }
    }
}

/// Everything the dashboard shows and how keys change it.
#[derive(Debug)]
pub struct App {
    /// The preset loaded (its initial condition and run settings; its parameters as loaded).
    pub preset: Preset,
    /// The parameters being integrated.
    pub params: Params,
    /// Names (or paths) `n`/`N`/`p` cycle through.
    pub presets: Vec<String>,
    pub preset_index: usize,
    /// Index into [`PARAM_ORDER`].
    pub selected: usize,
    /// Index into [`STEP_LADDER`] for each entry of [`PARAM_ORDER`].
    pub steps: [usize; 12],
    pub mode: Mode,
    pub message: Option<Message>,
    pub paused: bool,
    pub speed: Speed,
    pub show_history: bool,
    pub quit: bool,
    pub options: AppOptions,
    pub run_state: RunState,
    /// The basin-map view (`B`) and its cached maps.
    pub basins: BasinsView,
    // data from the worker
    pub run: u64,
    pub epoch: u64,
    /// (β wrapped, v) of the recent trajectory, oldest first.
    pub phase: Ring<(f64, f64)>,
    /// τ of each phase sample (to break the line where samples are missing).
    pub phase_tau: Ring<f64>,
    /// Time between two trajectory samples.
    pub sample_dt: f64,
    /// (τ, β wrapped) of the most recent samples.
    pub history: Ring<(f64, f64)>,
    /// (β wrapped, v) section points of this epoch.
    pub section: Ring<(f64, f64)>,
    /// The newest section points, β unwrapped, for the classifier.
    section_recent: Vec<[f64; 2]>,
    pub lyapunov: LyapunovSeries,
    pub estimate: Option<LyapunovEstimate>,
    pub spectrum: Option<SpectrumPlot>,
    pub attractor: Option<Attractor>,
    pub tau: f64,
    pub state: [f64; 2],
    pub periods_total: u64,
    pub steps_total: u64,
    pub settling: usize,
    /// Measured by the event loop; None in tests (rendered as "–").
    pub rates: Option<Rates>,
    pub fps: Option<f64>,
    /// The IHB orbit on the phase portrait (`o`).
    pub orbit: OrbitState,
    /// The analysis popup (`a`), when open.
    pub analysis: Option<AnalysisView>,
    /// The bifurcation view's sweep and diagram (kept after leaving the view, sweep stopped).
    pub bifurcation: Option<BifurcationView>,
    /// Cancelled sweep threads still finishing their last batch (dropped once they end).
    pub cancelled_sweeps: Vec<SweepThread>,
    /// The selected control scheme with every scheme's parameters (its `scheme` is the
    /// selected one, on or off).
    pub control: ControlSpec,
    /// Whether the selected scheme is switched on (`t`).
    pub control_on: bool,
    /// Index into [`App::control_keys`] when a control parameter is selected instead of a
    /// model parameter.
    pub control_selected: Option<usize>,
    /// Step-ladder index of each control parameter edited so far.
    pub control_steps: std::collections::BTreeMap<&'static str, usize>,
    /// The control as the worker last reported it.
    pub control_status: Option<ControlStatus>,
    outbox: Vec<Command>,
    dirty: bool,
}

/// Integrator throughput measured by the event loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rates {
    pub periods_per_second: f64,
    pub steps_per_second: f64,
}

/// Keep 10 significant decimals: 2.1 + 0.01 shows and saves as 2.11, not 2.1100000000000003.
fn tidy(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let digits = 10 - x.abs().log10().floor() as i32;
    if !(0..=300).contains(&digits) {
        return x;
    }
    format!("{x:.*}", digits as usize).parse().unwrap_or(x)
}

/// Trim a float for display: up to 6 decimals, no trailing zeros.
pub fn fmt_value(x: f64) -> String {
    if x != 0.0 && (x.abs() >= 1e6 || x.abs() < 1e-4) {
        return format!("{x:.3e}");
    }
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

impl App {
    /// A dashboard on `preset` (already loaded and overridden).
    pub fn new(preset: Preset, options: AppOptions) -> Self {
        let mut presets: Vec<String> = bundled_names().iter().map(|s| s.to_string()).collect();
        let preset_index = match presets.iter().position(|n| *n == preset.name) {
            Some(i) => i,
            None => {
                presets.insert(0, preset.name.clone());
                0
            }
        };
        App {
            params: preset.params,
            presets,
            preset_index,
            selected: 0,
            steps: registry::PANEL_ORDER.map(|p| p.entry().default_rung()),
            mode: Mode::Dashboard,
            message: None,
            paused: false,
            speed: DEFAULT_SPEED,
            show_history: false,
            quit: false,
            options,
            run_state: RunState::Running,
            basins: BasinsView::new(),
            run: 0,
            epoch: 0,
            phase: Ring::new(PHASE_CAPACITY),
            phase_tau: Ring::new(PHASE_CAPACITY),
            sample_dt: 0.0,
            history: Ring::new(HISTORY_CAPACITY),
            section: Ring::new(SECTION_CAPACITY),
            section_recent: Vec::new(),
            lyapunov: LyapunovSeries::default(),
            estimate: None,
            spectrum: None,
            attractor: None,
            tau: 0.0,
            state: [f64::NAN; 2],
            periods_total: 0,
            steps_total: 0,
            settling: 0,
            rates: None,
            fps: None,
            orbit: OrbitState::Off,
            analysis: None,
            bifurcation: None,
            cancelled_sweeps: Vec::new(),
            control_on: preset.control.is_active(),
            control: preset.control.clone(),
            control_selected: None,
            control_steps: Default::default(),
            control_status: None,
            outbox: Vec::new(),
            dirty: true,
            preset,
        }
    }

    /// The commands produced by key handling since the last call, in order.
    pub fn take_commands(&mut self) -> Vec<Command> {
        std::mem::take(&mut self.outbox)
    }

    /// Something changed since the last [`App::mark_drawn`].
    pub fn is_dirty(&self) -> bool {
        self.dirty
    }

    pub fn mark_drawn(&mut self) {
        self.dirty = false;
    }

    /// Force a redraw (resize, a new measurement).
    pub fn mark_dirty(&mut self) {
        self.dirty = true;
    }

    /// The section period Ts of the current parameters (2π/η, or 2π/η_s for an η_s section).
    pub fn section_period(&self) -> f64 {
        let omega = match self.preset.run.section {
            crate::integrate::Section::Eta => self.params.eta,
            crate::integrate::Section::EtaS => self.params.eta_s,
        };
        std::f64::consts::TAU / omega
    }

    /// Name of the selected parameter.
    pub fn selected_name(&self) -> &'static str {
        PARAM_ORDER[self.selected]
    }

    /// Step of the selected parameter.
    pub fn selected_step(&self) -> f64 {
        STEP_LADDER[self.steps[self.selected]]
    }

    fn info(&mut self, text: impl Into<String>) {
        self.message = Some(Message {
            text: text.into(),
            error: false,
        });
    }

    fn error(&mut self, text: impl Into<String>) {
        self.message = Some(Message {
            text: text.into(),
            error: true,
        });
    }

    /// Handle one key event (releases and repeats of non-press kinds are ignored).
    pub fn handle_key(&mut self, ev: KeyEvent) {
        if ev.kind == KeyEventKind::Release {
            return;
        }
        self.dirty = true;
        let context = self.mode.context();
        // control parameters also take words (tau_d = 2T, target = orbit, orbit_set = gamma=1.9)
        let words = self.control_selected.is_some();
        match action_for(context, &ev) {
            Some(a) => self.handle_action(a),
            None => {
                if let (Mode::Input { buffer }, KeyCode::Char(c)) = (&mut self.mode, ev.code) {
                    if c.is_ascii_digit()
                        || matches!(c, '.' | '-' | '+' | 'e' | 'E')
                        || (words && (c.is_ascii_alphanumeric() || matches!(c, '=' | ',' | '_')))
                    {
                        buffer.push(c);
                    }
                }
            }
        }
    }

    /// Carry out an action in the current mode.
    pub fn handle_action(&mut self, action: Action) {
        self.dirty = true;
        match (&mut self.mode, action) {
            (_, Action::Quit) => self.quit = true,
            (Mode::Input { buffer }, Action::DeleteChar) => {
                buffer.pop();
            }
            (Mode::Input { buffer }, Action::Confirm) => {
                let text = buffer.clone();
                self.commit_typed(&text);
            }
            (Mode::Help { scroll }, Action::Up) => *scroll = scroll.saturating_sub(1),
            (Mode::Help { scroll }, Action::Down) => *scroll += 1,
            (Mode::Picker { index }, Action::Up) => {
                *index = (*index + self.presets.len() - 1) % self.presets.len()
            }
            (Mode::Picker { index }, Action::Down) => *index = (*index + 1) % self.presets.len(),
            (Mode::Picker { index }, Action::Confirm) => {
                let i = *index;
                self.mode = Mode::Dashboard;
                self.load_preset(i);
            }
            (Mode::Dashboard, Action::Cancel) if self.analysis.is_some() => self.analysis = None,
            (Mode::Dashboard, Action::Cancel) => self.message = None,
            (Mode::Bifurcation, a) => self.bifurcation_action(a),
            (_, Action::Cancel) => {
                if matches!(self.mode, Mode::Input { .. }) {
                    self.info("typing cancelled; nothing changed");
                }
                self.mode = Mode::Dashboard;
            }
            (Mode::Basins, a) => self.basins_action(a),
            (Mode::Dashboard, a) => self.dashboard_action(a),
            _ => {}
        }
    }

    /// A key of the basin-map view.
    fn basins_action(&mut self, action: Action) {
        match self.basins.action(action) {
            Outcome::Stay => {}
            Outcome::Leave => self.mode = Mode::Dashboard,
            Outcome::Start(x) => {
                self.mode = Mode::Dashboard;
                self.outbox.push(Command::ResetTo(x));
                self.info(format!(
                    "started from the basin map's cell (β0 = {}, v0 = {}), parameters kept; \
                     r returns to the preset's initial condition",
                    fmt_value((x[0] * 1e6).round() / 1e6),
                    fmt_value((x[1] * 1e6).round() / 1e6)
                ));
            }
        }
    }

    /// Pick up the basin view's background computation (every frame); redraw when it changed.
    pub fn poll_basins(&mut self) {
        if self.basins.poll() {
            self.dirty = true;
        }
    }

    fn dashboard_action(&mut self, action: Action) {
        if self.control_action(action) {
            return;
        }
        let n = PARAM_ORDER.len();
        match action {
            Action::SelectPrev => self.selected = (self.selected + n - 1) % n,
            Action::SelectNext => self.selected = (self.selected + 1) % n,
            Action::Decrease => self.nudge(-1.0),
            Action::Increase => self.nudge(1.0),
            Action::DecreaseBig => self.nudge(-10.0),
            Action::IncreaseBig => self.nudge(10.0),
            Action::StepSmaller => self.move_step(-1),
            Action::StepLarger => self.move_step(1),
            Action::EditValue => {
                self.mode = Mode::Input {
                    buffer: String::new(),
                }
            }
            Action::TogglePause => {
                self.paused = !self.paused;
                self.outbox.push(Command::SetPaused(self.paused));
                if !matches!(
                    self.run_state,
                    RunState::Diverged(_) | RunState::Panicked(_)
                ) {
                    self.run_state = if self.paused {
                        RunState::Paused
                    } else {
                        RunState::Running
                    };
                }
            }
            Action::Reset => {
                self.outbox.push(Command::Reset);
                let [b, v] = self.preset.x0;
                let msg = format!(
                    "reset to the initial condition of {} (β0 = {}, v0 = {})",
                    self.preset.name,
                    fmt_value(b),
                    fmt_value(v)
                );
                self.info(msg);
            }
            Action::Clear => {
                self.outbox.push(Command::Clear);
                self.info("cleared the Poincaré points and the Lyapunov estimates");
            }
            Action::NextPreset => {
                let i = (self.preset_index + 1) % self.presets.len();
                self.load_preset(i);
            }
            Action::PrevPreset => {
                let i = (self.preset_index + self.presets.len() - 1) % self.presets.len();
                self.load_preset(i);
            }
            Action::PresetPicker => {
                self.mode = Mode::Picker {
                    index: self.preset_index,
                }
            }
            Action::Save => self.save(),
            Action::Faster => self.set_speed(self.speed.faster()),
            Action::Slower => self.set_speed(self.speed.slower()),
            Action::Help => self.mode = Mode::Help { scroll: 0 },
            Action::ToggleHistory => self.show_history = !self.show_history,
            Action::ToggleBasins => {
                self.basins.open(&self.preset, self.params);
                self.mode = Mode::Basins;
            }
            Action::ToggleOrbit => self.toggle_orbit(),
            Action::CycleOrbitOrder => {
                let q = next_order(
                    self.orbit
                        .order()
                        .unwrap_or_else(|| order_for(self.attractor.as_ref())),
                );
                self.start_orbit(q);
            }
            Action::ToggleAnalysis => {
                self.analysis = match self.analysis {
                    Some(_) => None,
                    None => Some(AnalysisView::of(&self.params)),
                }
            }
            Action::Bifurcation => {
                let name = self.selected_name();
                let current = self.params.get(name).unwrap_or(f64::NAN);
                let observable = self
                    .bifurcation
                    .as_ref()
                    .map(|b| b.observable)
                    .unwrap_or_default();
                self.start_sweep(name, default_half_width(current), observable);
                self.mode = Mode::Bifurcation;
            }
            _ => {}
        }
    }

    /// Start a sweep of `name` around its current value (stopping any running one).
    fn start_sweep(&mut self, name: &'static str, half_width: f64, observable: Observable) {
        self.stop_sweep();
        // every value starts from the live state (on the attractor the dashboard shows), or
        // from the preset's initial state before the first snapshot / after a divergence
        let mut base = self.preset.clone();
        let live = self.state.iter().all(|x| x.is_finite())
            && !matches!(self.run_state, RunState::Diverged(_));
        if live {
            base.x0 = self.state;
        }
        let mut view = BifurcationView::start(
            &base,
            &self.params,
            name,
            half_width,
            observable,
            self.options.background_sweeps,
        );
        view.from_live_state = live;
        if let crate::tui::bifurcation::SweepStatus::Failed(e) = &view.status {
            let e = e.clone();
            self.error(e);
        } else {
            self.message = None;
        }
        self.bifurcation = Some(view);
    }

    /// Raise the running sweep's cancel flag; its thread finishes in the background.
    pub fn stop_sweep(&mut self) {
        if let Some(t) = self.bifurcation.as_mut().and_then(BifurcationView::cancel) {
            self.cancelled_sweeps.push(t);
        }
    }

    /// Take in the sweep's new columns and forget cancelled threads that have ended (the
    /// event loop calls this every iteration).
    pub fn poll_sweep(&mut self) {
        if let Some(b) = self.bifurcation.as_mut() {
            if b.poll() {
                self.dirty = true;
            }
        }
        self.cancelled_sweeps.retain(|t| !t.is_finished());
    }

    fn bifurcation_action(&mut self, action: Action) {
        let Some(view) = self.bifurcation.as_mut() else {
            self.mode = Mode::Dashboard;
            return;
        };
        match action {
            Action::Bifurcation | Action::Cancel => {
                self.stop_sweep();
                self.mode = Mode::Dashboard;
            }
            Action::CursorLeft => view.move_cursor(-1),
            Action::CursorRight => view.move_cursor(1),
            Action::CursorLeftBig => view.move_cursor(-10),
            Action::CursorRightBig => view.move_cursor(10),
            Action::ToggleObservable => {
                view.observable = match view.observable {
                    Observable::Beta => Observable::V,
                    Observable::V => Observable::Beta,
                }
            }
            Action::WidenRange | Action::NarrowRange | Action::Restart => {
                let factor = match action {
                    Action::WidenRange => 2.0,
                    Action::NarrowRange => 0.5,
                    _ => 1.0,
                };
                let (name, h, obs) = (view.param, view.half_width * factor, view.observable);
                self.start_sweep(name, h, obs);
            }
            Action::Confirm => {
                let (name, value) = (view.param, view.cursor_value());
                self.stop_sweep();
                self.mode = Mode::Dashboard;
                if let Some(v) = value {
                    if let Some(i) = PARAM_ORDER.iter().position(|n| *n == name) {
                        self.selected = i;
                    }
                    self.set_param(name, v);
                }
            }
            _ => {}
        }
    }

    /// `o`: hide the orbit (or stop computing it), else compute the one of the attractor's
    /// period.
    fn toggle_orbit(&mut self) {
        if matches!(self.orbit, OrbitState::Off) {
            self.start_orbit(order_for(self.attractor.as_ref()));
        } else {
            self.orbit = OrbitState::Off;
            self.info("IHB orbit hidden");
        }
    }

    /// Compute the period-q IHB orbit of the current parameters near the current state, on
    /// its own thread (the result arrives through [`App::poll_background`]).
    fn start_orbit(&mut self, q: usize) {
        let x0 = if self.state.iter().all(|x| x.is_finite()) {
            self.state
        } else {
            self.preset.x0
        };
        match OrbitJob::spawn(self.params, x0, q) {
            Ok(job) => {
                self.orbit = OrbitState::Computing {
                    q,
                    params: self.params,
                    job,
                };
                self.info(format!(
                    "computing the period-{q} orbit by incremental harmonic balance…"
                ));
            }
            Err(e) => {
                self.orbit = OrbitState::Off;
                self.error(format!("cannot start the IHB thread: {e}"));
            }
        }
    }

    /// Take in the result of a finished IHB computation (never waits). Called by the event
    /// loop every iteration.
    pub fn poll_background(&mut self) {
        let result = match &self.orbit {
            OrbitState::Computing { job, .. } => job.poll(),
            _ => None,
        };
        if let Some(r) = result {
            self.orbit_finished(r);
        }
    }

    /// Wait up to `timeout` for the IHB computation to finish (tests and scripted runs; the
    /// event loop uses [`App::poll_background`]). True when nothing is left computing.
    pub fn wait_background(&mut self, timeout: std::time::Duration) -> bool {
        let result = match &self.orbit {
            OrbitState::Computing { job, .. } => job.wait(timeout),
            _ => return true,
        };
        match result {
            Some(r) => {
                self.orbit_finished(r);
                true
            }
            None => false,
        }
    }

    fn orbit_finished(&mut self, r: std::result::Result<crate::periodic::OrbitOverlay, String>) {
        let OrbitState::Computing { q, params, .. } = std::mem::take(&mut self.orbit) else {
            return;
        };
        self.dirty = true;
        if params != self.params {
            // computed for parameters that have changed since: it describes another system
            return;
        }
        match r {
            Ok(overlay) => {
                self.info(format!(
                    "{} · ○ on the phase portrait (o hides, O next q)",
                    overlay.status()
                ));
                self.orbit = OrbitState::Shown {
                    q,
                    params,
                    overlay: Box::new(overlay),
                };
            }
            Err(message) => {
                self.error(format!("IHB period-{q}: {message}"));
                self.orbit = OrbitState::Failed { q, params, message };
            }
        }
    }

    /// The parameters changed: the orbit belonged to the old ones, the analysis is redone.
    fn params_changed(&mut self) {
        if self.orbit.params().is_some_and(|p| *p != self.params) {
            self.orbit = OrbitState::Off;
        }
        if self
            .analysis
            .as_ref()
            .is_some_and(|a| a.params != self.params)
        {
            self.analysis = Some(AnalysisView::of(&self.params));
        }
    }

    /// `[` / `]`: move the selected parameter's step one rung down or up the ladder.
    fn move_step(&mut self, rungs: isize) {
        let s = &mut self.steps[self.selected];
        *s = s.saturating_add_signed(rungs).min(STEP_LADDER.len() - 1);
        let msg = format!(
            "{} step {}",
            self.selected_name(),
            fmt_value(self.selected_step())
        );
        self.info(msg);
    }

    fn set_speed(&mut self, speed: Speed) {
        self.speed = speed;
        self.outbox.push(Command::SetSpeed(speed));
        let label = match speed {
            Speed::Unlimited => "as fast as possible".to_string(),
            Speed::PeriodsPerSecond(p) => format!("{p} periods per second"),
        };
        self.info(format!("speed: {label}"));
    }

    /// Change the selected parameter by `steps` steps.
    fn nudge(&mut self, steps: f64) {
        let name = self.selected_name();
        let old = self.params.get(name).unwrap_or(f64::NAN);
        self.set_param(name, tidy(old + steps * self.selected_step()));
    }

    /// Validate and apply `name = value`; an invalid value changes nothing and says why.
    pub fn set_param(&mut self, name: &str, value: f64) {
        let mut candidate = self.params;
        match candidate.get_mut(name) {
            Some(slot) => *slot = value,
            None => return self.error(format!("unknown parameter '{name}'")),
        }
        if let Err(e) = candidate.validate() {
            return self.error(format!("{e}; nothing changed"));
        }
        self.params = candidate;
        self.params_changed();
        // the diagram was swept on the old parameters
        self.stop_sweep();
        self.outbox.push(Command::SetParams(candidate));
        self.info(format!(
            "{name} = {} · the section and the exponents restart after {} periods",
            fmt_value(value),
            crate::tui::worker::SETTLE_PERIODS
        ));
    }

    fn commit_typed(&mut self, text: &str) {
        if self.control_selected.is_some() {
            return self.commit_control_typed(text);
        }
        let name = self.selected_name();
        match text.trim().parse::<f64>() {
            Ok(v) => {
                let before = self.params;
                self.set_param(name, v);
                if self.params != before || before.get(name) == Some(v) {
                    self.mode = Mode::Dashboard;
                }
            }
            Err(_) => self.error(format!(
                "'{}' is not a number; type a value for {name} (e.g. 2.05) or Esc",
                text.trim()
            )),
        }
    }

    /// Load entry `i` of the preset list.
    fn load_preset(&mut self, i: usize) {
        let name = self.presets[i].clone();
        match Preset::load(&name) {
            Ok(p) => {
                self.stop_sweep();
                self.preset_index = i;
                self.params = p.params;
                self.params_changed();
                self.info(format!("loaded preset {}: {}", p.name, p.description));
                self.load_control(&p.control);
                self.preset = p.clone();
                self.outbox.push(Command::LoadPreset(Box::new(p)));
            }
            Err(e) => self.error(e.to_string()),
        }
    }

    /// The preset that `s` writes: the current parameters with the loaded preset's initial
    /// condition and run settings.
    pub fn preset_to_save(&self) -> Preset {
        let changed: Vec<String> = PARAM_ORDER
            .iter()
            .filter_map(|n| {
                let (a, b) = (self.preset.params.get(n)?, self.params.get(n)?);
                (a != b).then(|| format!("{n} {} -> {}", fmt_value(a), fmt_value(b)))
            })
            .collect();
        let mut p = self.preset.clone();
        p.params = self.params;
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

    fn save(&mut self) {
        let p = self.preset_to_save();
        match save_new_file(&self.options.save_dir, &p.name, &p.to_toml()) {
            Ok(path) => self.info(format!(
                "saved the current parameters to {} (load with --preset {})",
                path.display(),
                path.display()
            )),
            Err(e) => self.error(format!("could not save the preset: {e}")),
        }
    }

    /// The worker thread died with this panic message.
    pub fn worker_panicked(&mut self, message: String) {
        self.error(format!("the integrator thread panicked: {message}"));
        self.run_state = RunState::Panicked(message);
        self.dirty = true;
    }

    /// Record throughput and frame rate measured by the event loop.
    pub fn set_measurements(&mut self, rates: Option<Rates>, fps: Option<f64>) {
        self.rates = rates;
        self.fps = fps;
        self.dirty = true;
    }

    /// Take in one snapshot from the worker.
    pub fn apply(&mut self, s: Snapshot) {
        self.dirty = true;
        if s.run != self.run {
            self.run = s.run;
            self.phase.clear();
            self.phase_tau.clear();
            self.history.clear();
            self.spectrum = None;
        }
        if s.epoch != self.epoch {
            self.epoch = s.epoch;
            self.section.clear();
            self.section_recent.clear();
            self.lyapunov.clear();
            self.estimate = None;
            self.attractor = None;
            self.spectrum = None;
        }
        for [tau, beta, v] in s.samples {
            if tau.is_finite() && beta.is_finite() && v.is_finite() {
                let b = wrap_angle(beta);
                self.phase.push((b, v));
                self.phase_tau.push(tau);
                self.history.push((tau, b));
            }
        }
        for [beta, v] in s.section {
            if beta.is_finite() && v.is_finite() {
                self.section.push((wrap_angle(beta), v));
                self.section_recent.push([beta, v]);
            }
        }
        if self.section_recent.len() > 2 * CLASSIFY_WINDOW {
            self.section_recent
                .drain(..self.section_recent.len() - CLASSIFY_WINDOW);
        }
        for (k, l) in s.lyapunov {
            self.lyapunov.push(k, l);
        }
        if let Some(e) = s.estimate {
            self.estimate = Some(e);
        }
        if let Some(sp) = &s.spectrum {
            self.spectrum = Some(SpectrumPlot::from_snapshot(sp));
        }
        if let Some(r) = s.rejected {
            self.error(r);
        }
        self.control_status = s.control;
        self.sample_dt = s.sample_dt;
        self.tau = s.tau;
        self.state = s.state;
        self.periods_total = s.periods_total;
        self.steps_total = s.steps_total;
        self.settling = s.settling;
        match (s.divergence, &self.run_state) {
            (_, RunState::Panicked(_)) => {}
            (Some(e), RunState::Diverged(old)) if *old == e => {}
            (Some(e), _) => {
                self.error(format!("{e}"));
                self.run_state = RunState::Diverged(e);
            }
            (None, _) => {
                self.run_state = if s.paused {
                    RunState::Paused
                } else {
                    RunState::Running
                }
            }
        }
        self.update_attractor();
    }

    fn update_attractor(&mut self) {
        self.attractor = match &self.estimate {
            Some(e) if e.periods >= CLASSIFY_AFTER && self.settling == 0 => Some(classify(
                &self.section_recent,
                e.exponents[0],
                e.error[0],
                PERIOD_TOL,
            )),
            _ => None,
        };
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tidy_removes_float_noise() {
        assert_eq!(tidy(2.1 + 0.01), 2.11);
        assert_eq!(tidy(0.1 + 0.2), 0.3);
        assert_eq!(tidy(-1e-7 + 1e-7), 0.0);
        assert_eq!(fmt_value(2.0200000000000005), "2.02");
        assert_eq!(fmt_value(-0.0), "0");
    }

    #[test]
    fn lyapunov_series_stays_bounded() {
        let mut s = LyapunovSeries::default();
        for k in 1..=100_000u64 {
            s.push(k, [0.1, -0.3]);
        }
        assert!(s.lambda1.len() < LYAPUNOV_POINTS);
        assert!(s.lambda1.len() > LYAPUNOV_POINTS / 4);
        assert!(s.lambda1.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
