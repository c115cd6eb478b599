//! The dashboard's integration with a control law on (paper §§9–12, docs/model.md §5): the
//! controlled state, its trajectory samples and section points, and the running Lyapunov
//! exponents of the controlled system, one section period at a time.
//!
//! The exponents come from the engine's method that fits the scheme:
//! - stateless laws (constant torque, second periodic torque, sliding mode): [`Benettin`] on the
//!   controlled flow with the law's own Jacobian, the state and the frame in one step, a QR
//!   once per section period as without control, or every
//!   [`ControlledTrajectory::qr_interval`] steps when the law contracts a direction fast (a
//!   sliding boundary layer), giving λ1 and λ2; their sum follows the mean divergence
//!   −c + ⟨∂u/∂v⟩, accumulated alongside;
//! - delayed feedback: [`DelaySpectrum`], Benettin on the discretised history segment with
//!   [`DELAY_EXPONENTS`] tangent functions stepped with the state in one pass, giving λ1 and λ2
//!   of the delay system (once its
//!   history holds one delay; two trajectories when the tangent functions would not fit
//!   [`MAX_TANGENT_BYTES`]);
//! - adaptive control, whose state is (β, v, μ): the largest exponent from two trajectories
//!   renormalised once per period over the whole state, [`ControlledTwoTrajectory`].
//!
//! The trajectory samples come from the stepping itself, so no replay is needed.

use crate::analysis::controlled::DELAY_EXPONENTS;
use crate::analysis::delay_lyapunov::{delay_tangent_bytes, DelaySpectrum, SpectrumEstimate};
use crate::analysis::lyapunov::error_bar;
use crate::analysis::{Benettin, ControlledTwoTrajectory, LyapunovEstimate, TWO_TRAJECTORY_D0};
use crate::control::{ControlSpec, ControlledTrajectory, Effort, Law, SchemeKind};
use crate::error::Result;
use crate::integrate::{Rk4, Section};

/// The controlled run, with the estimator of its exponents when they are being accumulated.
#[derive(Debug, Clone)]
enum Accumulator {
    /// Not accumulating (settling, capped).
    Off(Box<ControlledTrajectory>),
    /// Benettin with the law's Jacobian.
    Tangent(Box<Benettin<ControlledTrajectory>>),
    /// Two trajectories over the whole controlled state.
    Two(Box<ControlledTwoTrajectory>),
    /// Benettin on the delay system's discretised history.
    Delay(Box<DelaySpectrum<ControlledTrajectory, 2>>),
}

/// The most bytes the dashboard gives the delay system's tangent functions (as much as one
/// delay history may hold, [`crate::control::delayed::MAX_HISTORY_SAMPLES`]).
pub const MAX_TANGENT_BYTES: f64 = 256.0 * 1024.0 * 1024.0;

/// Which estimator a scheme uses.
pub fn uses_tangent(scheme: SchemeKind) -> bool {
    matches!(
        scheme,
        SchemeKind::Torque | SchemeKind::Periodic | SchemeKind::Sliding
    )
}

/// Whether the run's exponents are (λ1, λ2) with error bars (every estimator but two
/// trajectories).
fn has_lambda2(acc: &Accumulator, scheme: SchemeKind) -> bool {
    match acc {
        Accumulator::Off(_) => uses_tangent(scheme) || scheme == SchemeKind::Delayed,
        Accumulator::Two(_) => false,
        Accumulator::Tangent(_) | Accumulator::Delay(_) => true,
    }
}

/// The delay system's spectrum from the run's state once its history holds one delay.
fn delay_spectrum(traj: &ControlledTrajectory) -> Option<DelaySpectrum<ControlledTrajectory, 2>> {
    let full = traj
        .delay_window()
        .is_ok_and(|w| traj.delay_history_index() > w as u64);
    full.then(|| DelaySpectrum::start(traj.clone(), DELAY_EXPONENTS).ok())
        .flatten()
}

/// The newest running (λ1, λ2) of an estimator (NaN before its first period).
fn last_running(running: &[[f64; 2]]) -> [f64; 2] {
    running.last().copied().unwrap_or([f64::NAN; 2])
}

/// A controlled run and its running exponents.
#[derive(Debug, Clone)]
pub struct ControlledRun {
    acc: Accumulator,
    /// Running (λ1, λ2) after each accumulated period (λ2 NaN for two trajectories).
    pub running: Vec<[f64; 2]>,
    /// −c + ⟨∂u/∂v⟩ of the last Benettin accumulation.
    divergence: Option<f64>,
}

impl ControlledRun {
    /// The run from state `x` at the start of `rk`'s grid under `spec`.
    pub fn new(rk: Rk4, section: Section, x: [f64; 2], spec: &ControlSpec) -> Result<Self> {
        Ok(ControlledRun {
            acc: Accumulator::Off(Box::new(ControlledTrajectory::new(rk, section, x, spec)?)),
            running: Vec::new(),
            divergence: None,
        })
    }

    /// The controlled trajectory (the fiducial one while two trajectories are followed).
    pub fn traj(&self) -> &ControlledTrajectory {
        match &self.acc {
            Accumulator::Off(t) => t,
            Accumulator::Tangent(b) => &b.traj,
            Accumulator::Two(two) => &two.fiducial,
            Accumulator::Delay(d) => &d.traj,
        }
    }

    /// The controlled trajectory, to change its law; the exponents should be restarted after.
    pub fn traj_mut(&mut self) -> &mut ControlledTrajectory {
        match &mut self.acc {
            Accumulator::Off(t) => t,
            Accumulator::Tangent(b) => &mut b.traj,
            Accumulator::Two(two) => &mut two.fiducial,
            Accumulator::Delay(d) => &mut d.traj,
        }
    }

    /// The scheme in use.
    pub fn scheme(&self) -> SchemeKind {
        self.traj().spec().scheme
    }

    /// Forget the exponents; start accumulating again from the current state when `on`.
    /// Under delayed feedback the accumulation waits (off) until the history holds one delay.
    pub fn restart_accumulation(&mut self, on: bool) {
        self.running.clear();
        self.divergence = None;
        let traj = self.traj().clone();
        let fits = matches!(traj.law(), Law::Delayed(d)
            if delay_tangent_bytes(DELAY_EXPONENTS, d.history.capacity()) <= MAX_TANGENT_BYTES);
        self.acc = if !on {
            Accumulator::Off(Box::new(traj))
        } else if uses_tangent(self.scheme()) {
            let every = traj.qr_interval();
            Accumulator::Tangent(Box::new(Benettin::with_reorth(traj, every)))
        } else if fits {
            match delay_spectrum(&traj) {
                Some(d) => Accumulator::Delay(Box::new(d)),
                None => Accumulator::Off(Box::new(traj)),
            }
        } else {
            Accumulator::Two(Box::new(ControlledTwoTrajectory::new(
                traj,
                TWO_TRAJECTORY_D0,
            )))
        };
    }

    /// Whether exponents are being accumulated.
    pub fn accumulating(&self) -> bool {
        !matches!(self.acc, Accumulator::Off(_))
    }

    /// Stop accumulating (the cap), keeping the running values.
    pub fn stop_accumulating(&mut self) {
        self.acc = Accumulator::Off(Box::new(self.traj().clone()));
    }

    /// Advance one section period, handing every `stride`-th state to `sample` (τ, state) when
    /// `record`; accumulate the exponents when on. Returns the section point.
    pub fn step_period(
        &mut self,
        stride: usize,
        record: bool,
        sample: impl FnMut(f64, [f64; 2]),
    ) -> Result<[f64; 2]> {
        let stride = record.then_some(stride);
        match &mut self.acc {
            Accumulator::Off(t) => t.advance_period_sampled(stride, sample),
            Accumulator::Tangent(b) => {
                let x = b.advance_period_sampled(stride, sample)?;
                // the running value only: the error bars are taken when a snapshot asks
                self.running.push(last_running(&b.history.running));
                self.divergence = b.mean_divergence();
                Ok(x)
            }
            Accumulator::Two(two) => {
                let x = two.advance_period_sampled(stride, sample)?;
                let last = two.history.running.last().copied();
                self.running.push(last.unwrap_or([f64::NAN; 2]));
                Ok(x)
            }
            Accumulator::Delay(d) => {
                let x = d.advance_period_sampled(stride, sample)?;
                self.running.push(last_running(&d.history.running));
                Ok(x)
            }
        }
    }

    /// −c + ⟨∂u/∂v⟩ over the accumulated steps: what λ1 + λ2 must follow (Benettin only).
    pub fn mean_divergence(&self) -> Option<f64> {
        self.divergence
    }

    /// The current estimate with error bars (the engine's rule: the largest deviation of the
    /// running value from the final one over the last quarter).
    pub fn estimate(&self) -> LyapunovEstimate {
        let n = self.running.len();
        let last = self.running.last().copied().unwrap_or([f64::NAN; 2]);
        let mut err = error_bar(&self.running);
        if !has_lambda2(&self.acc, self.scheme()) {
            err[1] = f64::NAN;
        }
        LyapunovEstimate {
            exponents: last,
            error: err,
            periods: n,
        }
    }

    /// All k exponents of the delay system with their error bars, while its spectrum is
    /// being accumulated (delayed feedback only).
    pub fn delay_spectrum(&self) -> Option<SpectrumEstimate> {
        match &self.acc {
            Accumulator::Delay(d) if !self.running.is_empty() => Some(d.estimate()),
            _ => None,
        }
    }

    /// Effort over the last periods.
    pub fn effort(&self) -> Effort {
        self.traj().effort()
    }
}
