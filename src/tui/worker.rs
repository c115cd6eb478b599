//! The integrator behind the dashboard: a [`Worker`] owns the state and a [`Benettin`]
//! estimator (RK4 with the variational equation, one QR per section period, docs/model.md §4) and
//! turns section periods into decimated [`Snapshot`]s: new trajectory samples, section points,
//! running exponents and, every few seconds, a power spectrum.
//!
//! The same `Worker` runs synchronously ([`Worker::step_periods`], used by the tests) or on its
//! own thread behind a [`WorkerHandle`], which talks to the UI through std mpsc channels only:
//! commands in, snapshots out. The thread never waits for the UI (a full snapshot queue makes
//! it keep accumulating into the pending snapshot) and the UI never waits for the thread.

use std::any::Any;
use std::collections::VecDeque;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, SyncSender, TryRecvError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::analysis::{
    choose_observable, power_spectrum, sample_stride, Benettin, LyapunovEstimate, Observable,
    Spectrum,
};
use crate::control::{ControlSpec, Effort, SchemeKind};
use crate::error::{Error, Result};
use crate::integrate::{NoTorque, Rk4, Trajectory};
use crate::model::{Model, Params};
use crate::preset::Preset;
use crate::tui::control_run::ControlledRun;

/// Section periods integrated after a parameter change (or reset) before the section points and
/// the exponents start accumulating again.
pub const SETTLE_PERIODS: usize = 20;

/// Periods after which the exponents stop accumulating by default (see
/// [`WorkerConfig::lyapunov_cap`]).
pub const LYAPUNOV_CAP: usize = 1_000_000;

/// Name of the integrator thread (the panic hook recognises it).
pub const WORKER_THREAD_NAME: &str = "pendulab-integrator";

/// How fast the worker integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Speed {
    /// At most this many section periods per second of wall-clock time.
    PeriodsPerSecond(u32),
    /// As fast as the machine allows.
    Unlimited,
}

/// The speeds `+` and `-` step through, slowest first.
pub const SPEED_LEVELS: [Speed; 13] = [
    Speed::PeriodsPerSecond(1),
    Speed::PeriodsPerSecond(2),
    Speed::PeriodsPerSecond(5),
    Speed::PeriodsPerSecond(10),
    Speed::PeriodsPerSecond(20),
    Speed::PeriodsPerSecond(50),
    Speed::PeriodsPerSecond(100),
    Speed::PeriodsPerSecond(200),
    Speed::PeriodsPerSecond(500),
    Speed::PeriodsPerSecond(1000),
    Speed::PeriodsPerSecond(2000),
    Speed::PeriodsPerSecond(5000),
    Speed::Unlimited,
];

/// The speed the dashboard starts at.
pub const DEFAULT_SPEED: Speed = Speed::PeriodsPerSecond(500);

impl Speed {
    fn level(self) -> usize {
        SPEED_LEVELS
            .iter()
            .position(|s| *s == self)
            .unwrap_or_else(|| match self {
                Speed::Unlimited => SPEED_LEVELS.len() - 1,
                Speed::PeriodsPerSecond(p) => SPEED_LEVELS
                    .iter()
                    .rposition(|s| matches!(s, Speed::PeriodsPerSecond(q) if *q <= p))
                    .unwrap_or(0),
            })
    }

    /// The next faster level (Unlimited stays).
    pub fn faster(self) -> Speed {
        SPEED_LEVELS[(self.level() + 1).min(SPEED_LEVELS.len() - 1)]
    }

    /// The next slower level (1 period/s stays).
    pub fn slower(self) -> Speed {
        SPEED_LEVELS[self.level().saturating_sub(1)]
    }

    /// `500/s` or `max`.
    pub fn label(self) -> String {
        match self {
            Speed::PeriodsPerSecond(p) => format!("{p}/s"),
            Speed::Unlimited => "max".into(),
        }
    }
}

/// What the UI asks the worker to do; applied in the order sent.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// New model parameters (validated by the UI; checked again here). Keeps the state,
    /// restarts the accumulations after [`SETTLE_PERIODS`].
    SetParams(Params),
    SetPaused(bool),
    /// Back to the preset's initial condition (current parameters kept).
    Reset,
    /// Start a new trajectory from this state (β, v) at the preset's τ0, parameters kept (the
    /// basins view's Enter: τ0 is the phase of the section the basin map is drawn on).
    ResetTo([f64; 2]),
    /// Forget the section points and the exponents now, keeping the state.
    Clear,
    /// A different system: parameters, initial condition and run settings of the preset.
    LoadPreset(Box<Preset>),
    SetSpeed(Speed),
    /// A different control (scheme `none` switches it off; validated by the UI, checked again
    /// here). Keeps the state, restarts the accumulations after [`SETTLE_PERIODS`].
    SetControl(Box<ControlSpec>),
    /// Stop the thread.
    Quit,
}

/// The latest spectrum and which signal it was taken of.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectrumSnapshot {
    pub observable: Observable,
    pub spectrum: Spectrum,
}

/// The control as the worker runs it.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlStatus {
    pub scheme: SchemeKind,
    /// On at the current τ (a scheme with a later `start` is armed but off).
    pub on: bool,
    /// RMS and max |u| over the last periods with the control on.
    pub effort: Effort,
    /// The adapted parameter μ (adaptive control).
    pub mu: Option<f64>,
    /// −c + ⟨∂u/∂v⟩, the line λ1 + λ2 follows (Benettin with the law's Jacobian only).
    pub mean_divergence: Option<f64>,
    /// The averaged-period count of this epoch at which the control came on (0 when it came
    /// on before the accumulation started); None when it was on before this epoch or is off.
    pub on_at_period: Option<u64>,
    /// τ at which the control came on.
    pub on_at_tau: Option<f64>,
}

/// What changed since the previous snapshot (plus the current scalars).
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Incremented by reset and preset loads: a new trajectory (the UI clears its trajectory
    /// buffers).
    pub run: u64,
    /// Incremented whenever the accumulations restart (parameter change, clear, reset, load).
    pub epoch: u64,
    /// Commands applied so far.
    pub commands_applied: u64,
    /// The parameters the worker integrates with.
    pub params: Params,
    pub tau: f64,
    pub state: [f64; 2],
    /// Section periods integrated since the worker started.
    pub periods_total: u64,
    /// RK4 steps integrated since the worker started.
    pub steps_total: u64,
    /// Periods of transient left before the accumulations restart.
    pub settling: usize,
    pub paused: bool,
    /// Time between two trajectory samples.
    pub sample_dt: f64,
    /// New trajectory samples (τ, β unwrapped, v), oldest first.
    pub samples: Vec<[f64; 3]>,
    /// New section points (β unwrapped, v) of the current epoch.
    pub section: Vec<[f64; 2]>,
    /// New running exponents: (periods averaged in this epoch, [λ1, λ2]).
    pub lyapunov: Vec<(u64, [f64; 2])>,
    /// The current estimate with its error bars (None before the first accumulated period).
    pub estimate: Option<LyapunovEstimate>,
    /// A fresh spectrum, if one was computed since the previous snapshot.
    pub spectrum: Option<SpectrumSnapshot>,
    /// Set once the trajectory diverged; the worker stops integrating until a parameter change,
    /// reset or preset load.
    pub divergence: Option<Error>,
    /// A command the worker refused (with the reason).
    pub rejected: Option<String>,
    /// The control law in use (None without control).
    pub control: Option<ControlStatus>,
}

/// Sizes and policies of the worker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkerConfig {
    /// Trajectory samples per section period (the nearest divisor of the steps per period).
    pub samples_per_period: usize,
    /// Most trajectory samples kept pending (the UI's phase buffer holds as many).
    pub sample_capacity: usize,
    /// Most section points kept pending.
    pub section_capacity: usize,
    /// Samples in a spectrum window (contiguous).
    pub spectrum_window: usize,
    /// Transient after a parameter change or reset.
    pub settle_periods: usize,
    /// Compute a spectrum every this many periods (synchronous use); the thread asks for one
    /// every few seconds instead when this is None.
    pub spectrum_every_periods: Option<usize>,
    /// Periods after which the exponents stop accumulating (Benettin's history grows by 16 bytes
    /// a period; the estimate has long converged by then).
    pub lyapunov_cap: usize,
}

impl Default for WorkerConfig {
    fn default() -> Self {
        WorkerConfig {
            samples_per_period: 20,
            sample_capacity: 20_000,
            section_capacity: 50_000,
            spectrum_window: 4096,
            settle_periods: SETTLE_PERIODS,
            spectrum_every_periods: None,
            lyapunov_cap: LYAPUNOV_CAP,
        }
    }
}

/// Data gathered since the last snapshot.
#[derive(Debug, Default)]
struct Pending {
    samples: VecDeque<[f64; 3]>,
    section: VecDeque<[f64; 2]>,
    lyapunov: Vec<(u64, [f64; 2])>,
    spectrum: Option<SpectrumSnapshot>,
    rejected: Option<String>,
    changed: bool,
}

/// A contiguous window of samples being collected for the next spectrum.
#[derive(Debug)]
struct SpectrumWindow {
    beta: Vec<f64>,
    v: Vec<f64>,
}

/// The integrator state and everything it accumulates.
#[derive(Debug)]
pub struct Worker {
    config: WorkerConfig,
    preset: Preset,
    params: Params,
    benettin: Benettin,
    /// RK4 steps between trajectory samples.
    stride: usize,
    run: u64,
    epoch: u64,
    commands_applied: u64,
    settling: usize,
    paused: bool,
    speed: Speed,
    periods_total: u64,
    steps_total: u64,
    divergence: Option<Error>,
    pending: Pending,
    window: Option<SpectrumWindow>,
    spectrum_requested: bool,
    periods_since_spectrum: usize,
    /// The control law and the controlled run (None: the uncontrolled Benettin path).
    control: Option<ControlledRun>,
    /// periods_total when this epoch began, when its accumulation began and when the control
    /// last came on (τ too).
    epoch_start_total: u64,
    accumulation_start_total: u64,
    control_on: Option<(u64, f64)>,
}

impl Worker {
    /// A worker at the preset's initial condition, settling for the configured transient.
    pub fn new(preset: Preset, config: WorkerConfig) -> Result<Self> {
        preset.validate()?;
        let benettin = Benettin::new(preset.trajectory()?);
        let control = if preset.control.is_active() {
            Some(ControlledRun::new(
                preset.rk4()?,
                preset.run.section,
                preset.x0,
                &preset.control,
            )?)
        } else {
            None
        };
        let stride = sample_stride(preset.run.steps_per_period, config.samples_per_period);
        Ok(Worker {
            config,
            params: preset.params,
            preset,
            benettin,
            stride,
            run: 0,
            epoch: 0,
            commands_applied: 0,
            settling: config.settle_periods,
            paused: false,
            speed: DEFAULT_SPEED,
            periods_total: 0,
            steps_total: 0,
            divergence: None,
            pending: Pending {
                changed: true,
                ..Pending::default()
            },
            window: None,
            spectrum_requested: true,
            periods_since_spectrum: 0,
            control_on: control
                .as_ref()
                .filter(|c| c.traj.is_on())
                .map(|c| (0, c.traj.tau())),
            control,
            epoch_start_total: 0,
            accumulation_start_total: 0,
        })
    }

    /// The stepper in use.
    pub fn rk4(&self) -> &Rk4 {
        match &self.control {
            Some(c) => &c.traj.rk,
            None => &self.benettin.traj.rk,
        }
    }

    /// Current τ and state (β unwrapped, v).
    pub fn tau_state(&self) -> (f64, [f64; 2]) {
        match &self.control {
            Some(c) => (c.traj.tau(), c.traj.state()),
            None => (self.benettin.traj.tau(), self.benettin.traj.x),
        }
    }

    /// The control spec in use (scheme `none` without control).
    pub fn control_spec(&self) -> ControlSpec {
        match &self.control {
            Some(c) => c.traj.spec().clone(),
            None => ControlSpec::default(),
        }
    }

    /// Current speed setting.
    pub fn speed(&self) -> Speed {
        self.speed
    }

    /// Paused or stopped by a divergence: nothing to integrate until a command arrives.
    pub fn is_idle(&self) -> bool {
        self.paused || self.divergence.is_some()
    }

    /// Ask for a spectrum from the next contiguous window.
    pub fn request_spectrum(&mut self) {
        self.spectrum_requested = true;
    }

    /// A new integrator at (τ0, x) with `params` and the control `spec`; nothing changes on
    /// an error.
    fn rebuild(
        &mut self,
        params: Params,
        x: [f64; 2],
        tau0: f64,
        spec: &ControlSpec,
    ) -> Result<()> {
        let model = Model::new(params)?;
        let rk = Rk4::new(
            model,
            self.preset.run.section,
            self.preset.run.steps_per_period,
            tau0,
        );
        let control = if spec.is_active() {
            Some(ControlledRun::new(
                rk.clone(),
                self.preset.run.section,
                x,
                spec,
            )?)
        } else {
            None
        };
        self.control_on = control
            .as_ref()
            .filter(|c| c.traj.is_on())
            .map(|_| (self.periods_total, tau0));
        self.control = control;
        self.benettin = Benettin::new(Trajectory::new(rk, x));
        self.params = params;
        self.divergence = None;
        Ok(())
    }

    /// Switch to the control `spec` at the current state (scheme `none`: back to the
    /// uncontrolled path).
    fn switch_control(&mut self, spec: &ControlSpec) -> Result<()> {
        let (tau, x) = self.tau_state();
        if spec.is_active() {
            match &mut self.control {
                Some(c) => c.traj.set_control(spec)?,
                None => {
                    let rk = Rk4::new(
                        Model::new(self.params)?,
                        self.preset.run.section,
                        self.preset.run.steps_per_period,
                        tau,
                    );
                    self.control = Some(ControlledRun::new(rk, self.preset.run.section, x, spec)?);
                }
            }
        } else if self.control.is_some() {
            self.control = None;
            let rk = Rk4::new(
                Model::new(self.params)?,
                self.preset.run.section,
                self.preset.run.steps_per_period,
                tau,
            );
            self.benettin = Benettin::new(Trajectory::new(rk, x));
        }
        self.control_on = self
            .control
            .as_ref()
            .filter(|c| c.traj.is_on())
            .map(|_| (self.periods_total, tau));
        self.divergence = None;
        Ok(())
    }

    fn new_epoch(&mut self, settle: usize) {
        self.epoch += 1;
        self.settling = settle;
        self.benettin.clear();
        self.epoch_start_total = self.periods_total;
        if let Some(c) = &mut self.control {
            c.restart_accumulation(false);
        }
        self.pending.section.clear();
        self.pending.lyapunov.clear();
        self.pending.spectrum = None;
        self.window = None;
        self.spectrum_requested = true;
        self.periods_since_spectrum = 0;
    }

    fn new_run(&mut self) {
        self.run += 1;
        self.pending.samples.clear();
    }

    /// Apply one command; false for [`Command::Quit`].
    pub fn apply(&mut self, command: Command) -> bool {
        self.commands_applied += 1;
        self.pending.changed = true;
        let settle = self.config.settle_periods;
        match command {
            Command::Quit => return false,
            Command::SetPaused(p) => self.paused = p,
            Command::SetSpeed(s) => self.speed = s,
            Command::SetControl(spec) => {
                match spec.validate().and_then(|()| self.switch_control(&spec)) {
                    Ok(()) => self.new_epoch(settle),
                    Err(e) => self.pending.rejected = Some(e.to_string()),
                }
            }
            Command::SetParams(p) => {
                let (tau, x) = self.tau_state();
                let spec = self.control_spec();
                // a control already on stays marked where it came on (not at this change)
                let on_before = self.control_on.filter(|_| self.control_status_on());
                match self.rebuild(p, x, tau, &spec) {
                    Ok(()) => {
                        if self.control_on.is_some() && on_before.is_some() {
                            self.control_on = on_before;
                        }
                        self.new_epoch(settle)
                    }
                    Err(e) => self.pending.rejected = Some(e.to_string()),
                }
            }
            Command::Reset => {
                let (x0, tau0) = (self.preset.x0, self.preset.run.tau0);
                let spec = self.control_spec();
                match self.rebuild(self.params, x0, tau0, &spec) {
                    Ok(()) => {
                        self.new_run();
                        self.new_epoch(settle);
                    }
                    Err(e) => self.pending.rejected = Some(e.to_string()),
                }
            }
            Command::ResetTo(x) => {
                let spec = self.control_spec();
                match self.rebuild(self.params, x, self.preset.run.tau0, &spec) {
                    Ok(()) => {
                        self.new_run();
                        self.new_epoch(settle);
                    }
                    Err(e) => self.pending.rejected = Some(e.to_string()),
                }
            }
            Command::Clear => self.new_epoch(0),
            Command::LoadPreset(p) => {
                if let Err(e) = p.validate() {
                    self.pending.rejected = Some(e.to_string());
                    return true;
                }
                let old = std::mem::replace(&mut self.preset, *p);
                let (params, x0, tau0) = (self.preset.params, self.preset.x0, self.preset.run.tau0);
                let spec = self.preset.control.clone();
                match self.rebuild(params, x0, tau0, &spec) {
                    Ok(()) => {
                        self.stride = sample_stride(
                            self.preset.run.steps_per_period,
                            self.config.samples_per_period,
                        );
                        self.new_run();
                        self.new_epoch(settle);
                    }
                    Err(e) => {
                        self.preset = old;
                        self.pending.rejected = Some(e.to_string());
                    }
                }
            }
        }
        true
    }

    /// Integrate `n` section periods now, recording everything (the synchronous step function
    /// the tests drive). Stops early at a divergence; returns the periods integrated.
    pub fn step_periods(&mut self, n: usize) -> usize {
        let mut done = 0;
        while done < n && self.divergence.is_none() {
            self.step_period(true);
            done += 1;
        }
        done
    }

    /// Integrate one section period. `record` replays it with the plain RK4 step to keep the
    /// trajectory samples (the Benettin step only yields the section point); a spectrum
    /// window being collected forces recording so the window is contiguous.
    pub fn step_period(&mut self, record: bool) {
        if self.divergence.is_some() {
            return;
        }
        if self.control.is_some() {
            return self.step_period_controlled(record);
        }
        let (x_start, k_start) = (self.benettin.traj.x, self.benettin.traj.k);
        let accumulate =
            self.settling == 0 && self.benettin.history.running.len() < self.config.lyapunov_cap;
        let result = if accumulate {
            self.benettin.advance_period()
        } else {
            self.benettin.traj.advance_period()
        };
        self.pending.changed = true;
        let section = match result {
            Ok(x) => x,
            Err(e) => {
                self.divergence = Some(e);
                return;
            }
        };
        let n = self.rk4().steps_per_period;
        self.periods_total += 1;
        self.steps_total += n as u64;
        if record || self.window.is_some() {
            self.replay(x_start, k_start);
        }
        if self.settling > 0 {
            self.settling -= 1;
            if self.settling == 0 {
                self.benettin.clear();
            }
            return;
        }
        self.pending.section.push_back(section);
        if self.pending.section.len() > self.config.section_capacity {
            self.pending.section.pop_front();
        }
        if accumulate {
            let running = &self.benettin.history.running;
            if let Some(last) = running.last() {
                self.pending.lyapunov.push((running.len() as u64, *last));
            }
        }
        self.spectrum_step();
    }

    /// Integrate one section period of the controlled system (the state, the samples, the
    /// section point and the exponents all from the controlled run).
    fn step_period_controlled(&mut self, record: bool) {
        let Worker {
            control: Some(run),
            pending,
            window,
            config,
            ..
        } = self
        else {
            return;
        };
        if self.settling == 0 && !run.accumulating() && run.running.is_empty() {
            run.restart_accumulation(true);
            self.accumulation_start_total = self.periods_total;
        }
        if run.running.len() >= config.lyapunov_cap {
            run.stop_accumulating();
        }
        let accumulate = run.accumulating();
        let was_on = run.traj.is_on();
        let cap = config.sample_capacity;
        let record = record || window.is_some();
        let result = run.step_period(self.stride, record, |tau, x| {
            pending.samples.push_back([tau, x[0], x[1]]);
            if pending.samples.len() > cap {
                pending.samples.pop_front();
            }
            if let Some(w) = window {
                w.beta.push(x[0]);
                w.v.push(x[1]);
            }
        });
        pending.changed = true;
        let section = match result {
            Ok(x) => x,
            Err(e) => {
                self.divergence = Some(e);
                return;
            }
        };
        if !was_on && run.traj.is_on() {
            self.control_on = Some((self.periods_total, run.traj.spec().start));
        }
        let n = run.traj.rk.steps_per_period;
        let last = run.running.last().copied();
        let averaged = run.running.len() as u64;
        self.periods_total += 1;
        self.steps_total += n as u64;
        if self.settling > 0 {
            self.settling -= 1;
            return;
        }
        self.pending.section.push_back(section);
        if self.pending.section.len() > self.config.section_capacity {
            self.pending.section.pop_front();
        }
        if let (true, Some(last)) = (accumulate, last) {
            self.pending.lyapunov.push((averaged, last));
        }
        self.spectrum_step();
    }

    /// Whether a control is on at the current τ.
    fn control_status_on(&self) -> bool {
        self.control.as_ref().is_some_and(|c| c.traj.is_on())
    }

    /// The control as the snapshot reports it.
    fn control_status(&self) -> Option<ControlStatus> {
        let run = self.control.as_ref()?;
        let on = run.traj.is_on();
        let on_at = self
            .control_on
            .filter(|(total, _)| on && *total >= self.epoch_start_total);
        Some(ControlStatus {
            scheme: run.scheme(),
            on,
            effort: run.effort(),
            mu: run.traj.mu(),
            mean_divergence: run.mean_divergence(),
            on_at_period: on_at
                .map(|(total, _)| total.saturating_sub(self.accumulation_start_total))
                .filter(|_| self.settling == 0),
            on_at_tau: on_at.map(|(_, tau)| tau),
        })
    }

    /// Re-integrate the period just taken with the plain RK4 step, keeping every `stride`-th
    /// state as a sample (and in the spectrum window when one is being collected).
    fn replay(&mut self, x_start: [f64; 2], k_start: u64) {
        let rk = &self.benettin.traj.rk;
        let cap = self.config.sample_capacity;
        let mut x = x_start;
        for j in 0..rk.steps_per_period as u64 {
            x = rk.step(k_start + j, x, &NoTorque);
            if (j + 1) % self.stride as u64 == 0 {
                let tau = rk.tau(k_start + j + 1);
                self.pending.samples.push_back([tau, x[0], x[1]]);
                if self.pending.samples.len() > cap {
                    self.pending.samples.pop_front();
                }
                if let Some(w) = &mut self.window {
                    w.beta.push(x[0]);
                    w.v.push(x[1]);
                }
            }
        }
    }

    /// Start, extend or finish the spectrum window after an accumulated period.
    fn spectrum_step(&mut self) {
        self.periods_since_spectrum += 1;
        if let Some(every) = self.config.spectrum_every_periods {
            if self.periods_since_spectrum >= every {
                self.spectrum_requested = true;
            }
        }
        let want = self.config.spectrum_window.max(2);
        if let Some(w) = &self.window {
            if w.beta.len() >= want {
                let w = self.window.take().expect("window present");
                let observable = choose_observable(&w.beta);
                let signal = if observable == Observable::V {
                    &w.v
                } else {
                    &w.beta
                };
                let dt = self.rk4().h * self.stride as f64;
                let spectrum = power_spectrum(&signal[..want], dt, self.params.eta);
                self.pending.spectrum = Some(SpectrumSnapshot {
                    observable,
                    spectrum,
                });
                self.periods_since_spectrum = 0;
            }
        } else if self.spectrum_requested {
            self.spectrum_requested = false;
            self.window = Some(SpectrumWindow {
                beta: Vec::with_capacity(want + 64),
                v: Vec::with_capacity(want + 64),
            });
        }
    }

    /// Everything gathered since the previous snapshot, and the current scalars.
    pub fn take_snapshot(&mut self) -> Snapshot {
        let p = std::mem::take(&mut self.pending);
        let (tau, state) = self.tau_state();
        let has_running = match &self.control {
            Some(c) => !c.running.is_empty(),
            None => !self.benettin.history.running.is_empty(),
        };
        Snapshot {
            run: self.run,
            epoch: self.epoch,
            commands_applied: self.commands_applied,
            params: self.params,
            tau,
            state,
            periods_total: self.periods_total,
            steps_total: self.steps_total,
            settling: self.settling,
            paused: self.paused,
            sample_dt: self.rk4().h * self.stride as f64,
            samples: p.samples.into(),
            section: p.section.into(),
            estimate: (has_running && !p.lyapunov.is_empty()).then(|| match &self.control {
                Some(c) => c.estimate(),
                None => self.benettin.estimate(),
            }),
            lyapunov: p.lyapunov,
            spectrum: p.spectrum,
            divergence: self.divergence.clone(),
            rejected: p.rejected,
            control: self.control_status(),
        }
    }

    /// Anything new since the previous snapshot.
    pub fn has_news(&self) -> bool {
        self.pending.changed
    }

    /// Return a snapshot the queue refused, so its data goes out with the next one.
    fn put_back(&mut self, s: Snapshot) {
        let newer = std::mem::take(&mut self.pending);
        let mut samples: VecDeque<[f64; 3]> = s.samples.into();
        samples.extend(newer.samples);
        while samples.len() > self.config.sample_capacity {
            samples.pop_front();
        }
        let mut section: VecDeque<[f64; 2]> = if s.epoch == self.epoch {
            s.section.into()
        } else {
            VecDeque::new()
        };
        section.extend(newer.section);
        while section.len() > self.config.section_capacity {
            section.pop_front();
        }
        let mut lyapunov = if s.epoch == self.epoch {
            s.lyapunov
        } else {
            Vec::new()
        };
        lyapunov.extend(newer.lyapunov);
        self.pending = Pending {
            samples: if s.run == self.run {
                samples
            } else {
                VecDeque::new()
            },
            section,
            lyapunov,
            spectrum: newer
                .spectrum
                .or(s.spectrum.filter(|_| s.epoch == self.epoch)),
            rejected: newer.rejected.or(s.rejected),
            changed: true,
        };
    }
}

/// Snapshots queued at most (the UI drains them every frame).
const SNAPSHOT_QUEUE: usize = 4;
/// Shortest interval between two snapshots.
const SEND_INTERVAL: Duration = Duration::from_millis(15);
/// Wall-clock work between two looks at the command queue.
const CHUNK: Duration = Duration::from_millis(10);
/// A new spectrum this often.
const SPECTRUM_REFRESH: Duration = Duration::from_secs(3);
/// At unlimited speed, the periods of each block of this many that are replayed for display
/// (the newest [`RECORD_BLOCK`] of every [`RECORD_CYCLE`]).
const RECORD_BLOCK: u64 = 10;
const RECORD_CYCLE: u64 = 320;

/// Whether period number `cycle` of an unlimited-speed run is replayed for display: the last
/// [`RECORD_BLOCK`] of every [`RECORD_CYCLE`] (contiguous, so lines and the time history hold).
pub fn records_at_unlimited(cycle: u64) -> bool {
    cycle % RECORD_CYCLE >= RECORD_CYCLE - RECORD_BLOCK
}

/// The worker running on its own thread.
#[derive(Debug)]
pub struct WorkerHandle {
    commands: Sender<Command>,
    snapshots: Receiver<Snapshot>,
    thread: Option<JoinHandle<()>>,
}

impl WorkerHandle {
    /// Start `worker` on the integrator thread.
    pub fn spawn(worker: Worker) -> std::io::Result<Self> {
        let (commands, command_rx) = mpsc::channel();
        let (snapshot_tx, snapshots) = mpsc::sync_channel(SNAPSHOT_QUEUE);
        let thread = std::thread::Builder::new()
            .name(WORKER_THREAD_NAME.into())
            .spawn(move || run_loop(worker, command_rx, snapshot_tx))?;
        Ok(WorkerHandle {
            commands,
            snapshots,
            thread: Some(thread),
        })
    }

    /// Queue a command; false when the thread has gone.
    pub fn send(&self, command: Command) -> bool {
        self.commands.send(command).is_ok()
    }

    /// The next snapshot if one is queued (never blocks).
    pub fn try_recv(&self) -> std::result::Result<Snapshot, TryRecvError> {
        self.snapshots.try_recv()
    }

    /// Wait up to `timeout` for a snapshot (tests and the benchmark mode).
    pub fn recv_timeout(
        &self,
        timeout: Duration,
    ) -> std::result::Result<Snapshot, RecvTimeoutError> {
        self.snapshots.recv_timeout(timeout)
    }

    /// Stop the thread and wait for it; Err with the panic message if it panicked.
    pub fn shutdown(mut self) -> std::result::Result<(), String> {
        self.join()
    }

    fn join(&mut self) -> std::result::Result<(), String> {
        let _ = self.commands.send(Command::Quit);
        match self.thread.take() {
            Some(t) => t.join().map_err(|p| panic_message(p.as_ref())),
            None => Ok(()),
        }
    }
}

impl Drop for WorkerHandle {
    fn drop(&mut self) {
        let _ = self.join();
    }
}

/// The text of a panic payload (`panic!` with a literal or a formatted message).
pub fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(a panic without a message)".into()
    }
}

/// Wall-clock pacing of a limited speed.
struct Pace {
    since: Instant,
    base_periods: u64,
}

impl Pace {
    fn new(periods: u64) -> Self {
        Pace {
            since: Instant::now(),
            base_periods: periods,
        }
    }

    /// Periods that should have been integrated by now at `pps`.
    fn due(&self, pps: u32) -> u64 {
        self.base_periods + (self.since.elapsed().as_secs_f64() * pps as f64) as u64
    }
}

fn run_loop(mut w: Worker, commands: Receiver<Command>, snapshots: SyncSender<Snapshot>) {
    let mut pace = Pace::new(0);
    let mut last_send: Option<Instant> = None;
    let mut last_spectrum = Instant::now();
    let mut cycle: u64 = 0;
    loop {
        loop {
            match commands.try_recv() {
                Ok(Command::Quit) | Err(TryRecvError::Disconnected) => return,
                Ok(c) => {
                    w.apply(c);
                    pace = Pace::new(w.periods_total);
                }
                Err(TryRecvError::Empty) => break,
            }
        }
        if last_spectrum.elapsed() >= SPECTRUM_REFRESH {
            w.request_spectrum();
            last_spectrum = Instant::now();
        }
        let mut wait = None;
        if w.is_idle() {
            wait = Some(Duration::from_millis(50));
        } else {
            let start = Instant::now();
            match w.speed {
                Speed::Unlimited => {
                    while start.elapsed() < CHUNK && !w.is_idle() {
                        w.step_period(records_at_unlimited(cycle));
                        cycle += 1;
                    }
                }
                Speed::PeriodsPerSecond(pps) => {
                    let mut due = pace.due(pps);
                    if due > w.periods_total + pps as u64 {
                        // more than a second behind (a slow machine): drop the backlog
                        pace = Pace::new(w.periods_total);
                        due = w.periods_total + 1;
                    }
                    while w.periods_total < due && start.elapsed() < CHUNK && !w.is_idle() {
                        w.step_period(true);
                    }
                    if w.periods_total >= due {
                        let next = 1.0 / pps as f64;
                        wait = Some(Duration::from_secs_f64(next.min(0.02)));
                    }
                }
            }
        }
        let send_due = last_send.is_none_or(|t| t.elapsed() >= SEND_INTERVAL);
        if w.has_news() && send_due {
            match snapshots.try_send(w.take_snapshot()) {
                Ok(()) => last_send = Some(Instant::now()),
                Err(mpsc::TrySendError::Full(s)) => w.put_back(s),
                Err(mpsc::TrySendError::Disconnected(_)) => return,
            }
        }
        if let Some(d) = wait {
            match commands.recv_timeout(d) {
                Ok(Command::Quit) | Err(RecvTimeoutError::Disconnected) => return,
                Ok(c) => {
                    w.apply(c);
                    pace = Pace::new(w.periods_total);
                }
                Err(RecvTimeoutError::Timeout) => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_levels_step_and_saturate() {
        assert_eq!(DEFAULT_SPEED.faster(), Speed::PeriodsPerSecond(1000));
        assert_eq!(Speed::Unlimited.faster(), Speed::Unlimited);
        assert_eq!(
            Speed::PeriodsPerSecond(1).slower(),
            Speed::PeriodsPerSecond(1)
        );
        assert_eq!(Speed::Unlimited.slower(), Speed::PeriodsPerSecond(5000));
        assert_eq!(
            Speed::PeriodsPerSecond(300).faster(),
            Speed::PeriodsPerSecond(500)
        );
    }
}
