//! The integrator behind the dashboard: a [`Worker`] owns the state and a [`Benettin`]
//! estimator (RK4 with the variational equation, one QR per section period, docs/model.md §4) and
//! turns section periods into decimated [`Snapshot`]s: new trajectory samples, section points,
//! running exponents and, every few seconds, a power spectrum. With a control on, the
//! [`ControlledRun`] integrates instead (`worker/control.rs`).
//!
//! The same `Worker` runs synchronously ([`Worker::step_periods`], used by the tests) or as the
//! integrator job ([`thread::WorkerHandle`]): commands in, snapshots out into the dashboard's
//! event channel. The thread never waits for the UI (while the snapshots sent are unread it keeps
//! accumulating into the pending one) and the UI never waits for the thread.

mod control;
pub mod thread;

use std::collections::VecDeque;

use crate::analysis::{choose_observable, power_spectrum, sample_stride, Benettin, Observable};
use crate::control::ControlSpec;
use crate::error::{Error, Result};
use crate::integrate::{NoTorque, Rk4, Trajectory};
use crate::model::{Model, Params};
use crate::preset::Preset;
use crate::tui::control_run::ControlledRun;
use crate::tui::multi::MultiRun;
use crate::tui::protocol::{Command, Snapshot, SpectrumSnapshot};
use crate::tui::speed::{Speed, DEFAULT_SPEED};

/// Section periods integrated after a parameter change (or reset) before the section points and
/// the exponents start accumulating again.
pub const SETTLE_PERIODS: usize = 20;

/// Periods after which the exponents stop accumulating by default (see
/// [`WorkerConfig::lyapunov_cap`]).
pub const LYAPUNOV_CAP: usize = 1_000_000;

/// The test hook (docs/testing.md): with this environment variable set to 1 the worker panics
/// on its first period, so that the dashboard's handling of an integrator panic can be tested.
pub const PANIC_HOOK: &str = "PENDULAB_TEST_WORKER_PANIC";

/// Whether [`PANIC_HOOK`] asks for the panic (read once).
fn panic_requested() -> bool {
    static REQUESTED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *REQUESTED.get_or_init(|| std::env::var(PANIC_HOOK).is_ok_and(|v| v == "1"))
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
    /// The many-trajectories mode (None while off): while on, its lanes are integrated instead
    /// of the single trajectory, which waits where it was.
    multi: Option<MultiRun>,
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
                .filter(|c| c.traj().is_on())
                .map(|c| (0, c.traj().tau())),
            control,
            epoch_start_total: 0,
            accumulation_start_total: 0,
            multi: None,
        })
    }

    /// The stepper in use.
    pub fn rk4(&self) -> &Rk4 {
        match &self.control {
            Some(c) => &c.traj().rk,
            None => &self.benettin.traj.rk,
        }
    }

    /// Current τ and state (β unwrapped, v).
    pub fn tau_state(&self) -> (f64, [f64; 2]) {
        match &self.control {
            Some(c) => (c.traj().tau(), c.traj().state()),
            None => (self.benettin.traj.tau(), self.benettin.traj.x),
        }
    }

    /// The control spec in use (scheme `none` without control).
    pub fn control_spec(&self) -> ControlSpec {
        match &self.control {
            Some(c) => c.traj().spec().clone(),
            None => ControlSpec::default(),
        }
    }

    /// Current speed setting.
    pub fn speed(&self) -> Speed {
        self.speed
    }

    /// Paused or stopped by a divergence: nothing to integrate until a command arrives.
    pub fn is_idle(&self) -> bool {
        match &self.multi {
            Some(m) => self.paused || m.is_empty(),
            None => self.paused || self.divergence.is_some(),
        }
    }

    /// The many-trajectories mode, while it is on.
    pub fn multi(&self) -> Option<&MultiRun> {
        self.multi.as_ref()
    }

    /// Switch the many-trajectories mode on at the current τ, empty (Err without a valid model
    /// or with a control on: the lanes integrate the uncontrolled pendulum).
    fn multi_on(&mut self) -> std::result::Result<&mut MultiRun, String> {
        if self.control.is_some() {
            return Err(
                "many trajectories run without control: switch the control off (1) \
                        first"
                    .into(),
            );
        }
        if self.multi.is_none() {
            let (tau, _) = self.tau_state();
            let m = MultiRun::new(
                Model::new(self.params).map_err(|e| e.to_string())?,
                self.preset.run.section,
                self.preset.run.steps_per_period,
                tau,
                self.config.settle_periods,
            )
            .map_err(|e| e.to_string())?;
            self.multi = Some(m);
        }
        Ok(self.multi.as_mut().expect("just set"))
    }

    /// A many-trajectories command.
    fn apply_multi(&mut self, command: Command) {
        let result = match command {
            Command::SetMulti(false) => {
                self.multi = None;
                Ok(())
            }
            Command::SetMulti(true) => {
                let (_, x) = self.tau_state();
                let fresh = self.multi.is_none();
                self.multi_on().and_then(|m| {
                    if fresh && x.iter().all(|c| c.is_finite()) {
                        m.add(x).map(|_| ())
                    } else {
                        Ok(())
                    }
                })
            }
            Command::MultiAdd(x) => self.multi_on().and_then(|m| m.add(x).map(|_| ())),
            Command::MultiClear => {
                if let Some(m) = &mut self.multi {
                    m.clear();
                }
                Ok(())
            }
            _ => Ok(()),
        };
        if let Err(e) = result {
            self.pending.rejected = Some(e);
        }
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
            .filter(|c| c.traj().is_on())
            .map(|_| (self.periods_total, tau0));
        self.control = control;
        self.benettin = Benettin::new(Trajectory::new(rk, x));
        self.params = params;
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
        self.multi = None;
        self.pending.samples.clear();
    }

    /// Apply one command; false for [`Command::Quit`].
    pub fn apply(&mut self, command: Command) -> bool {
        self.commands_applied += 1;
        self.pending.changed = true;
        let settle = self.config.settle_periods;
        match command {
            Command::Quit => return false,
            c @ (Command::SetMulti(_) | Command::MultiAdd(_) | Command::MultiClear) => {
                self.apply_multi(c)
            }
            Command::SetPaused(p) => self.paused = p,
            Command::SetSpeed(s) => self.speed = s,
            Command::SetControl(spec) => {
                match spec.validate().and_then(|()| self.switch_control(&spec)) {
                    Ok(()) => {
                        if spec.is_active() {
                            self.multi = None;
                        }
                        self.new_epoch(settle)
                    }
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
                        if let Some(m) = &mut self.multi {
                            // the model was just validated by rebuild
                            if let Ok(model) = Model::new(p) {
                                let _ = m.rebuild(model, settle);
                            }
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
            Command::Clear => {
                if let Some(m) = &mut self.multi {
                    m.restart_accumulation();
                }
                self.new_epoch(0)
            }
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
        while done < n && (self.multi.is_some() || self.divergence.is_none()) {
            self.step_period(true);
            done += 1;
        }
        done
    }

    /// Integrate one section period. `record` replays it with the plain RK4 step to keep the
    /// trajectory samples (the Benettin step only yields the section point); a spectrum
    /// window being collected forces recording so the window is contiguous.
    pub fn step_period(&mut self, record: bool) {
        if self.divergence.is_some() && self.multi.is_none() {
            return;
        }
        if self.periods_total == 0 && panic_requested() {
            panic!("{PANIC_HOOK}=1 asked the integrator to panic on its first period");
        }
        if let Some(m) = &mut self.multi {
            m.step_period(record, self.stride);
            self.pending.changed = true;
            self.periods_total += 1;
            self.steps_total += (self.preset.run.steps_per_period * m.len()) as u64;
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
        let multi = self.multi.as_mut().map(MultiRun::take_snapshot);
        // in the many-trajectories mode the clock is theirs (the single trajectory waits)
        let (tau, settling) = match &multi {
            Some(m) => (m.tau, 0),
            None => (tau, self.settling),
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
            settling,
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
            multi,
        }
    }

    /// Anything new since the previous snapshot.
    pub fn has_news(&self) -> bool {
        self.pending.changed
    }
}
