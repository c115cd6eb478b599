//! Control of chaos (paper §§9–12, docs/model.md §5): the control torque u in β'' = f + u.
//!
//! One file per scheme: [`torque`] u = T0, [`periodic`] u = γ2 sin Ωτ, [`delayed`] Pyragas
//! feedback with its history buffer, [`adaptive`] a parameter turned state variable,
//! [`sliding`] variable-structure control to a [`target`]. [`spec`] reads the `[control]`
//! preset table and the `--set control.KEY=VALUE` overrides.
//!
//! Every scheme is driven through ONE stepping interface, [`ControlledTrajectory`]: advance by
//! steps or section periods, read τ, the state, μ (adaptive) and the control effort (RMS and
//! max |u| over the last periods), switch the control on at `start` or change it live, step a
//! tangent frame with a stateless law, and measure and rescale the separation of two runs over
//! the whole controlled state (the history segment, μ). The laws know the model and the
//! integrator only; the analyses of controlled runs (exponents, scans) live in `analysis`.

pub mod adaptive;
pub mod delayed;
pub mod periodic;
pub mod sliding;
pub mod spec;
pub mod stage;
pub mod target;
pub mod torque;

use std::collections::VecDeque;

pub use adaptive::AdaptiveControl;
pub use delayed::{DelayHistory, DelayedFeedback};
pub use periodic::PeriodicTorque;
pub use sliding::SlidingMode;
pub use spec::{AdaptedParam, ControlSpec, Delay, Difference, SchemeKind, TargetKind};
pub use target::{RecordedOrbit, Target};
pub use torque::ConstantTorque;

use crate::error::{Error, Result};
use crate::integrate::{Rk4, Section, Torque, TorqueGradient};
use crate::model::Model;
use stage::{step_law, step_law_tangent, StageLaw};

/// Periods over which the control effort is reported by default.
pub const EFFORT_WINDOW: usize = 50;

/// A stateless law switched on at τ = start: u = 0 before.
#[derive(Debug, Clone)]
pub struct Gated<T> {
    pub law: T,
    pub start: f64,
}

impl<T: Torque> Torque for Gated<T> {
    #[inline(always)]
    fn torque(&self, tau: f64, beta: f64, v: f64) -> f64 {
        if tau >= self.start {
            self.law.torque(tau, beta, v)
        } else {
            0.0
        }
    }
}

impl<T: TorqueGradient> TorqueGradient for Gated<T> {
    #[inline(always)]
    fn gradient(&self, tau: f64, beta: f64, v: f64) -> [f64; 2] {
        if tau >= self.start {
            self.law.gradient(tau, beta, v)
        } else {
            [0.0, 0.0]
        }
    }
}

/// A built control law with its state (history, μ).
#[derive(Debug, Clone)]
pub enum Law {
    None,
    Torque(Gated<ConstantTorque>),
    Periodic(Gated<PeriodicTorque>),
    Delayed(DelayedFeedback),
    Adaptive(AdaptiveControl),
    Sliding(Gated<SlidingMode>),
}

/// RMS and max |u| over the last complete periods with the control on.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Effort {
    pub rms: f64,
    pub max: f64,
    /// Periods the figures are taken over (0 with only a partial period so far).
    pub periods: usize,
}

/// Running effort statistics, one (Σu², max|u|, count) per section period.
#[derive(Debug, Clone)]
pub struct EffortMeter {
    window: usize,
    done: VecDeque<[f64; 3]>,
    current: [f64; 3],
    first_max: Option<f64>,
}

impl EffortMeter {
    pub fn new(window: usize) -> Self {
        EffortMeter {
            window: window.max(1),
            done: VecDeque::new(),
            current: [0.0; 3],
            first_max: None,
        }
    }

    #[inline(always)]
    fn record(&mut self, u: f64, on: bool) {
        if on {
            self.current[0] += u * u;
            self.current[1] = self.current[1].max(u.abs());
            self.current[2] += 1.0;
        }
    }

    /// Record a whole period at once: [Σu², max |u|, count] of its grid points with the control
    /// on, summed in step order (the SIMD lanes' tally), then close it.
    pub fn record_period(&mut self, period: [f64; 3]) {
        self.current = period;
        self.close_period();
    }

    fn close_period(&mut self) {
        if self.current[2] > 0.0 {
            if self.first_max.is_none() {
                self.first_max = Some(self.current[1]);
            }
            self.done.push_back(self.current);
            if self.done.len() > self.window {
                self.done.pop_front();
            }
        }
        self.current = [0.0; 3];
    }

    /// Effort over the last `window` complete periods (or the partial one when none is done).
    pub fn effort(&self) -> Effort {
        let (sum, max, count, periods) = if self.done.is_empty() {
            (self.current[0], self.current[1], self.current[2], 0)
        } else {
            self.done.iter().fold((0.0, 0.0f64, 0.0, 0), |a, p| {
                (a.0 + p[0], a.1.max(p[1]), a.2 + p[2], a.3 + 1)
            })
        };
        Effort {
            rms: if count > 0.0 {
                (sum / count).sqrt()
            } else {
                0.0
            },
            max,
            periods,
        }
    }

    /// Max |u| over the first period the control was on (the "initial value" of the effort).
    pub fn initial_max(&self) -> Option<f64> {
        self.first_max
    }
}

/// Parameters `key=value` applied to a copy of `params` (the target orbit's parameters).
pub fn params_with(params: &crate::model::Params, sets: &[String]) -> Result<crate::model::Params> {
    let mut q = *params;
    for s in sets {
        let (k, v) = s
            .split_once('=')
            .ok_or_else(|| Error::Input(format!("control.orbit_set: '{s}' is not key=value")))?;
        let slot = q.get_mut(k.trim()).ok_or_else(|| {
            Error::Input(format!(
                "control.orbit_set: unknown model parameter '{}' (keys: {})",
                k.trim(),
                crate::model::PARAM_NAMES.join(", ")
            ))
        })?;
        *slot = v.trim().parse::<f64>().map_err(|_| {
            Error::Input(format!(
                "control.orbit_set: '{s}': '{}' is not a number",
                v.trim()
            ))
        })?;
    }
    q.validate()?;
    Ok(q)
}

impl ControlSpec {
    /// [`ControlSpec::validate`], and for delayed feedback the delay on the RK4 grid `rk` runs
    /// on ([`delayed::check_delay`]): what [`Law::build`] would refuse, without building it.
    pub fn validate_on(&self, rk: &Rk4) -> Result<()> {
        self.validate()?;
        if self.scheme == SchemeKind::Delayed {
            delayed::check_delay(self.tau_d.resolve(rk.period), rk.h)?;
        }
        Ok(())
    }
}

/// What a law needs besides the spec: the stepper, where the run started and how the section
/// is taken (to record target orbits on the same grid).
#[derive(Debug, Clone, Copy)]
pub struct LawContext {
    pub section: Section,
    /// Initial state of the run (target orbits are recorded from it).
    pub x_init: [f64; 2],
}

impl Law {
    /// Build the law of `spec` for a run on `rk`, starting its state at grid step `k` and
    /// state `x` (the delay history is β = x[0] before that).
    pub fn build(
        spec: &ControlSpec,
        rk: &Rk4,
        ctx: LawContext,
        k: u64,
        x: [f64; 2],
    ) -> Result<Self> {
        spec.validate_on(rk)?;
        let start = spec.start;
        let target = |sinusoid_ok: bool| -> Result<Target> {
            match spec.target {
                Some(TargetKind::Level) => Ok(Target::Level(spec.beta_s)),
                Some(TargetKind::Sinusoid) if sinusoid_ok => Ok(Target::Sinusoid {
                    amplitude: spec.amplitude,
                    omega: spec.target_omega.unwrap_or(rk.model.params.eta),
                    phase: spec.phase,
                    offset: spec.offset,
                }),
                Some(TargetKind::Orbit) => {
                    let q = params_with(&rk.model.params, &spec.orbit_set)?;
                    Ok(Target::Orbit(Box::new(RecordedOrbit::record(
                        Model::new(q)?,
                        ctx.section,
                        rk.steps_per_period,
                        rk.tau0,
                        ctx.x_init,
                        spec.orbit_transient,
                    )?)))
                }
                _ => Err(Error::Input(format!(
                    "control.target: scheme {} needs a target",
                    spec.scheme.name()
                ))),
            }
        };
        Ok(match spec.scheme {
            SchemeKind::None => Law::None,
            SchemeKind::Torque => Law::Torque(Gated {
                law: ConstantTorque { t0: spec.t0 },
                start,
            }),
            SchemeKind::Periodic => Law::Periodic(Gated {
                law: PeriodicTorque {
                    gamma2: spec.gamma2,
                    omega: spec.omega,
                },
                start,
            }),
            SchemeKind::Delayed => Law::Delayed(DelayedFeedback::new(
                rk,
                k,
                x,
                spec.k,
                spec.tau_d.resolve(rk.period),
                spec.difference,
                start,
            )?),
            SchemeKind::Adaptive => {
                let nominal = match spec.parameter {
                    AdaptedParam::C => rk.model.params.c,
                    AdaptedParam::Gamma => rk.model.params.gamma,
                };
                Law::Adaptive(AdaptiveControl {
                    parameter: spec.parameter,
                    zeta: spec.zeta,
                    nominal,
                    mu: nominal,
                    mu_min: spec.mu_min.unwrap_or(0.0),
                    mu_max: spec.mu_max.unwrap_or(f64::INFINITY),
                    target: target(false)?,
                    difference: spec.difference,
                    start,
                })
            }
            SchemeKind::Sliding => Law::Sliding(Gated {
                law: SlidingMode::new(rk, ctx.section, spec, target(true)?)?,
                start,
            }),
        })
    }
}

/// A trajectory on the RK4 grid under any control scheme: the one stepping interface the CLI,
/// the TUI and the sweeps drive.
#[derive(Debug, Clone)]
pub struct ControlledTrajectory {
    pub rk: Rk4,
    run: RunState,
    law: Law,
    spec: ControlSpec,
    ctx: LawContext,
    /// Grid step at which the law's state (history, μ) began.
    k_law: u64,
}

/// The moving part of a controlled run: state, step counter, effort.
#[derive(Debug, Clone)]
struct RunState {
    x: [f64; 2],
    /// Grid steps taken since τ0.
    k: u64,
    meter: EffortMeter,
    /// u at the start of the last step.
    u: f64,
    /// Step index within the current section period (k mod steps_per_period).
    phase: usize,
}

impl RunState {
    /// Accept the step to `xn` (u0 at its start, `on` whether the control was on): check for
    /// divergence, record the effort, close the period when it ends.
    #[inline(always)]
    fn accept(&mut self, rk: &Rk4, xn: [f64; 2], u0: f64, on: bool) -> Result<()> {
        self.k += 1;
        rk.check_state(rk.tau(self.k), xn)?;
        self.x = xn;
        self.u = u0;
        self.meter.record(u0, on);
        self.phase += 1;
        if self.phase == rk.steps_per_period {
            self.phase = 0;
            self.meter.close_period();
        }
        Ok(())
    }

    /// Advance a stateless law `n` steps, recording u at the grid points.
    #[inline(always)]
    fn run_stateless<L: StageLaw>(
        &mut self,
        rk: &Rk4,
        law: &L,
        start: f64,
        n: usize,
    ) -> Result<()> {
        for _ in 0..n {
            let t = rk.tau(self.k);
            let (xn, u0) = step_law(rk, self.k, self.x, law);
            self.accept(rk, xn, u0, t >= start)?;
        }
        Ok(())
    }
}

impl ControlledTrajectory {
    /// Start at `x0` on the stepper `rk` under `spec` (`section`: how `rk` was built, for
    /// recording target orbits).
    pub fn new(rk: Rk4, section: Section, x0: [f64; 2], spec: &ControlSpec) -> Result<Self> {
        let ctx = LawContext {
            section,
            x_init: x0,
        };
        let law = Law::build(spec, &rk, ctx, 0, x0)?;
        Ok(ControlledTrajectory {
            rk,
            run: RunState {
                x: x0,
                k: 0,
                meter: EffortMeter::new(EFFORT_WINDOW),
                u: 0.0,
                phase: 0,
            },
            law,
            spec: spec.clone(),
            ctx,
            k_law: 0,
        })
    }

    /// Replace the control at the current state (the TUI's scheme keys): a new delay history
    /// (β = the current β before now), μ back to the nominal value, the effort meter cleared.
    pub fn set_control(&mut self, spec: &ControlSpec) -> Result<()> {
        self.law = Law::build(spec, &self.rk, self.ctx, self.run.k, self.run.x)?;
        self.spec = spec.clone();
        self.k_law = self.run.k;
        self.run.meter = EffortMeter::new(self.run.meter.window);
        Ok(())
    }

    /// Report the effort over the last `periods` periods instead of [`EFFORT_WINDOW`].
    pub fn set_effort_window(&mut self, periods: usize) {
        self.run.meter.window = periods.max(1);
    }

    /// Current time τ.
    pub fn tau(&self) -> f64 {
        self.rk.tau(self.run.k)
    }

    /// Current state (β unwrapped, v).
    pub fn state(&self) -> [f64; 2] {
        self.run.x
    }

    /// Grid steps taken.
    pub fn steps(&self) -> u64 {
        self.run.k
    }

    /// The spec the law was built from.
    pub fn spec(&self) -> &ControlSpec {
        &self.spec
    }

    /// The law and its state.
    pub fn law(&self) -> &Law {
        &self.law
    }

    /// The adapted parameter μ (adaptive control only).
    pub fn mu(&self) -> Option<f64> {
        match &self.law {
            Law::Adaptive(a) => Some(a.mu),
            _ => None,
        }
    }

    /// u at the start of the last step.
    pub fn u(&self) -> f64 {
        self.run.u
    }

    /// Whether the control is on at the current τ.
    pub fn is_on(&self) -> bool {
        self.spec.is_active() && self.tau() >= self.spec.start
    }

    /// RMS and max |u| over the last complete periods with the control on.
    pub fn effort(&self) -> Effort {
        self.run.meter.effort()
    }

    /// Max |u| over the first period the control was on.
    pub fn initial_max_u(&self) -> Option<f64> {
        self.run.meter.initial_max()
    }

    /// Advance `n` grid steps, checking for divergence after each.
    pub fn advance(&mut self, n: usize) -> Result<()> {
        let (rk, run) = (&self.rk, &mut self.run);
        match &mut self.law {
            Law::None => run.run_stateless(rk, &crate::integrate::NoTorque, f64::INFINITY, n),
            Law::Torque(l) => run.run_stateless(rk, l, l.start, n),
            Law::Periodic(l) => run.run_stateless(rk, l, l.start, n),
            Law::Sliding(l) => run.run_stateless(rk, l, l.start, n),
            Law::Delayed(d) => {
                for _ in 0..n {
                    let t = rk.tau(run.k);
                    let (xn, u0) = d.step(rk, run.k, run.k - self.k_law, run.x);
                    run.accept(rk, xn, u0, t >= d.start)?;
                }
                Ok(())
            }
            Law::Adaptive(a) => {
                for _ in 0..n {
                    let t = rk.tau(run.k);
                    let (xn, u0) = a.step(rk, run.k, run.x);
                    run.accept(rk, xn, u0, t >= a.start)?;
                }
                Ok(())
            }
        }
    }

    /// Advance one section period and return the state there.
    pub fn advance_period(&mut self) -> Result<[f64; 2]> {
        self.advance(self.rk.steps_per_period)?;
        Ok(self.run.x)
    }

    /// [`Self::advance_period`], handing (τ, state) to `sample` every `stride` steps when a
    /// stride is given (the same steps, taken in pieces).
    pub fn advance_period_sampled(
        &mut self,
        stride: Option<usize>,
        mut sample: impl FnMut(f64, [f64; 2]),
    ) -> Result<[f64; 2]> {
        let n = self.rk.steps_per_period;
        match stride {
            Some(s) => {
                let s = s.max(1);
                for _ in 0..n / s {
                    self.advance(s)?;
                    sample(self.tau(), self.run.x);
                }
                self.advance(n % s)?;
            }
            None => self.advance(n)?,
        }
        Ok(self.run.x)
    }

    /// Advance this run and `other` (a second run of the same law on the same grid step, as
    /// the two-trajectory method follows) one section period each, handing this run's (τ,
    /// state) to `sample` every `stride` steps when a stride is given. Under adaptive control
    /// both take their steps in one pass of the stepper ([`AdaptiveControl::step_pair`]); each
    /// run's states are the ones [`Self::advance_period_sampled`] gives it. Returns this run's
    /// state at the period's end.
    pub fn advance_pair_period_sampled(
        &mut self,
        other: &mut ControlledTrajectory,
        stride: Option<usize>,
        mut sample: impl FnMut(f64, [f64; 2]),
    ) -> Result<[f64; 2]> {
        let paired = matches!(
            (&self.law, &other.law),
            (Law::Adaptive(_), Law::Adaptive(_))
        ) && self.run.k == other.run.k
            && self.run.phase == other.run.phase;
        if !paired {
            let x = self.advance_period_sampled(stride, sample)?;
            other.advance_period()?;
            return Ok(x);
        }
        let n = self.rk.steps_per_period;
        let stride = stride.map_or(usize::MAX, |s| s.max(1));
        for j in 0..n {
            self.step_pair(other)?;
            if (j + 1) % stride == 0 {
                sample(self.tau(), self.run.x);
            }
        }
        Ok(self.run.x)
    }

    /// One grid step of two adaptive runs together ([`Self::advance_pair_period_sampled`]).
    #[inline(always)]
    fn step_pair(&mut self, other: &mut ControlledTrajectory) -> Result<()> {
        let (Law::Adaptive(a), Law::Adaptive(b)) = (&mut self.law, &mut other.law) else {
            return Err(Error::Input(format!(
                "control.scheme: two runs step as a pair under adaptive control only, not {}",
                self.spec.scheme.name()
            )));
        };
        let rk = &self.rk;
        let (k, t) = (self.run.k, rk.tau(self.run.k));
        let ((xa, ua), (xb, ub)) = a.step_pair(b, rk, k, self.run.x, other.run.x);
        let on = t >= a.start;
        self.run.accept(rk, xa, ua, on)?;
        other.run.accept(&other.rk, xb, ub, t >= b.start)
    }

    /// Whether the law is stateless, so that the controlled flow lives in (β, v) and a tangent
    /// frame can be stepped with it ([`Self::step_tangent`]).
    pub fn is_stateless(&self) -> bool {
        matches!(
            self.law,
            Law::None | Law::Torque(_) | Law::Periodic(_) | Law::Sliding(_)
        )
    }

    /// Steps between the QRs of Benettin's frame of (δβ, δv) on this run: a section period
    /// unless the law's Jacobian contracts a direction fast ([`stage::qr_interval`] of the
    /// law's [`StageLaw::stiffness`]).
    pub fn qr_interval(&self) -> usize {
        let stiffness = match &self.law {
            Law::Torque(l) => l.stiffness(),
            Law::Periodic(l) => l.stiffness(),
            Law::Sliding(l) => l.stiffness(),
            Law::None | Law::Delayed(_) | Law::Adaptive(_) => 0.0,
        };
        stage::qr_interval(stiffness, &self.rk)
    }

    /// Advance one grid step together with the tangent frame `w` (columns) of the controlled
    /// flow, W' = [[0, 1], [∂f/∂β + ∂u/∂β, −c + ∂u/∂v]] W ([`Tangent`]). Returns the new frame
    /// and the divergence −c + ∂u/∂v at the start of the step; `None` (nothing advanced) for
    /// laws with a state of their own (delayed feedback, adaptive control).
    pub fn step_tangent(&mut self, w: [[f64; 2]; 2]) -> Result<Option<([[f64; 2]; 2], f64)>> {
        let (rk, run) = (&self.rk, &mut self.run);
        #[inline(always)]
        fn one<L: StageLaw>(
            rk: &Rk4,
            run: &mut RunState,
            law: &L,
            start: f64,
            w: [[f64; 2]; 2],
        ) -> Result<([[f64; 2]; 2], f64)> {
            let (k, x) = (run.k, run.x);
            let t = rk.tau(k);
            let (xn, wn, u0, div) = step_law_tangent(rk, k, x, w, law);
            run.accept(rk, xn, u0, t >= start)?;
            Ok((wn, div))
        }
        Ok(Some(match &self.law {
            Law::None => one(rk, run, &crate::integrate::NoTorque, f64::INFINITY, w)?,
            Law::Torque(l) => one(rk, run, l, l.start, w)?,
            Law::Periodic(l) => one(rk, run, l, l.start, w)?,
            Law::Sliding(l) => one(rk, run, l, l.start, w)?,
            Law::Delayed(_) | Law::Adaptive(_) => return Ok(None),
        }))
    }

    /// Advance `periods` section periods, discarding the states.
    pub fn skip_periods(&mut self, periods: usize) -> Result<()> {
        self.advance(periods * self.rk.steps_per_period)
    }

    /// The squared separation from `other` (same grid step): |Δx|² plus, for delayed feedback,
    /// the mean |Δ(β, v)|² over the history segment of one delay, and (Δμ)² for adaptive control.
    pub fn separation_sq(&self, other: &ControlledTrajectory) -> f64 {
        let (a, b) = (self.run.x, other.run.x);
        let dx = (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
        match (&self.law, &other.law) {
            (Law::Delayed(a), Law::Delayed(b)) => {
                let window = (a.tau_d / self.rk.h).ceil() as usize;
                dx + a.history.mean_square_difference(&b.history, window)
            }
            (Law::Adaptive(a), Law::Adaptive(b)) => dx + (a.mu - b.mu).powi(2),
            _ => dx,
        }
    }

    /// Move this trajectory's whole state (history and μ included) towards `fiducial`:
    /// z ← z_f + scale (z − z_f).
    pub fn rescale_towards(&mut self, fiducial: &ControlledTrajectory, scale: f64) {
        for i in 0..2 {
            self.run.x[i] = fiducial.run.x[i] + scale * (self.run.x[i] - fiducial.run.x[i]);
        }
        match (&mut self.law, &fiducial.law) {
            (Law::Delayed(a), Law::Delayed(b)) => a.history.rescale_towards(&b.history, scale),
            (Law::Adaptive(a), Law::Adaptive(b)) => a.mu = b.mu + scale * (a.mu - b.mu),
            _ => {}
        }
    }

    /// Displace the current state by `dx` (the second trajectory of the two-trajectory method).
    pub fn displace(&mut self, dx: [f64; 2]) {
        let x = [self.run.x[0] + dx[0], self.run.x[1] + dx[1]];
        self.run.x = x;
        if let Law::Delayed(d) = &mut self.law {
            d.history.set_newest(x[0], x[1]);
        }
    }
}
