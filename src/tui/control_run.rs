//! The dashboard's integration with a control law on (paper §§9–12, docs/model.md §5): the
//! controlled state, its trajectory samples and section points, and the running Lyapunov
//! exponents of the controlled system, one section period at a time.
//!
//! The exponents come from the method that fits the scheme:
//! - stateless laws (constant torque, second periodic torque, sliding mode): Benettin's method
//!   on the controlled flow with the law's own Jacobian (W' = [[0, 1], [∂f/∂β + ∂u/∂β,
//!   −c + ∂u/∂v]] W, Gram–Schmidt after every step, [`step_tangent_with`]), giving λ1 and λ2;
//!   their sum follows the mean divergence −c + ⟨∂u/∂v⟩, accumulated alongside;
//! - delayed feedback and adaptive control, whose state is larger than (β, v): the largest
//!   exponent from two trajectories renormalised once per period (Wolf et al. 1985), the
//!   separation taken over the whole state (the history segment of one delay, μ) as in
//!   [`crate::control::ControlledTwoTrajectory`]; for delayed feedback it is the largest
//!   exponent of the delay system.
//!
//! Unlike the uncontrolled Benettin of the worker, the trajectory samples come from the
//! stepping itself, so no replay is needed.

use crate::analysis::LyapunovEstimate;
use crate::control::lyapunov::TWO_TRAJECTORY_D0;
use crate::control::lyapunov::{gram_schmidt, step_tangent_with, TorqueGradient};
use crate::control::{ControlSpec, ControlledTrajectory, Effort, Law, SchemeKind};
use crate::error::Result;
use crate::integrate::{Rk4, Section};

/// How the exponents of the controlled system are being accumulated.
#[derive(Debug, Clone)]
enum Accumulator {
    /// Not accumulating (settling, capped).
    Off,
    /// Benettin with the law's Jacobian: orthonormal frame, Σ ln r_ii, Σ (−c + ∂u/∂v).
    Tangent {
        w: [[f64; 2]; 2],
        log_sums: [f64; 2],
        divergence_sum: f64,
        steps: u64,
    },
    /// Two trajectories over the whole controlled state.
    Two {
        other: Box<ControlledTrajectory>,
        d0: f64,
        log_sum: f64,
    },
}

/// Which estimator a scheme uses.
pub fn uses_tangent(scheme: SchemeKind) -> bool {
    matches!(
        scheme,
        SchemeKind::Torque | SchemeKind::Periodic | SchemeKind::Sliding
    )
}

/// A controlled run and its running exponents.
#[derive(Debug, Clone)]
pub struct ControlledRun {
    pub traj: ControlledTrajectory,
    acc: Accumulator,
    /// Running (λ1, λ2) after each accumulated period (λ2 NaN for two trajectories).
    pub running: Vec<[f64; 2]>,
}

impl ControlledRun {
    /// The run from state `x` at the start of `rk`'s grid under `spec`.
    pub fn new(rk: Rk4, section: Section, x: [f64; 2], spec: &ControlSpec) -> Result<Self> {
        Ok(ControlledRun {
            traj: ControlledTrajectory::new(rk, section, x, spec)?,
            acc: Accumulator::Off,
            running: Vec::new(),
        })
    }

    /// The scheme in use.
    pub fn scheme(&self) -> SchemeKind {
        self.traj.spec().scheme
    }

    /// Forget the exponents; start accumulating again from the current state when `on`.
    pub fn restart_accumulation(&mut self, on: bool) {
        self.running.clear();
        self.acc = if !on {
            Accumulator::Off
        } else if uses_tangent(self.scheme()) {
            Accumulator::Tangent {
                w: [[1.0, 0.0], [0.0, 1.0]],
                log_sums: [0.0; 2],
                divergence_sum: 0.0,
                steps: 0,
            }
        } else {
            let mut other = self.traj.clone();
            let s = TWO_TRAJECTORY_D0 / std::f64::consts::SQRT_2;
            other.displace([s, s]);
            let d0 = other.separation_sq(&self.traj).sqrt();
            Accumulator::Two {
                other: Box::new(other),
                d0,
                log_sum: 0.0,
            }
        };
    }

    /// Whether exponents are being accumulated.
    pub fn accumulating(&self) -> bool {
        !matches!(self.acc, Accumulator::Off)
    }

    /// Stop accumulating (the cap), keeping the running values.
    pub fn stop_accumulating(&mut self) {
        self.acc = Accumulator::Off;
    }

    /// Advance one section period, handing every `stride`-th state to `sample` (τ, state) when
    /// `record`; accumulate the exponents when on. Returns the section point.
    pub fn step_period(
        &mut self,
        stride: usize,
        record: bool,
        mut sample: impl FnMut(f64, [f64; 2]),
    ) -> Result<[f64; 2]> {
        let n = self.traj.rk.steps_per_period;
        let period = self.traj.rk.period;
        match &mut self.acc {
            Accumulator::Off | Accumulator::Two { .. } => {
                if record {
                    for _ in 0..n / stride {
                        self.traj.advance(stride)?;
                        sample(self.traj.tau(), self.traj.state());
                    }
                    self.traj.advance(n % stride)?;
                } else {
                    self.traj.advance(n)?;
                }
                if let Accumulator::Two { other, d0, log_sum } = &mut self.acc {
                    other.advance(n)?;
                    let d = other.separation_sq(&self.traj).sqrt().max(1e-300);
                    *log_sum += (d / *d0).ln();
                    other.rescale_towards(&self.traj, *d0 / d);
                    let t = (self.running.len() + 1) as f64 * period;
                    self.running.push([*log_sum / t, f64::NAN]);
                }
            }
            Accumulator::Tangent {
                w,
                log_sums,
                divergence_sum,
                steps,
            } => {
                let c = self.traj.rk.model.params.c;
                // the products of r_ii over up to 16 steps, then one ln (the products stay far
                // from under/overflow: |ln r_ii| per step is ≲ h·(F + η)/Φ)
                let mut prod = [1.0f64; 2];
                for j in 0..n {
                    let (rk, k, x) = (&self.traj.rk, self.traj.steps(), self.traj.state());
                    let (grad_v, w_next) = match self.traj.law() {
                        Law::Torque(l) => tangent(rk, k, x, *w, l),
                        Law::Periodic(l) => tangent(rk, k, x, *w, l),
                        Law::Sliding(l) => tangent(rk, k, x, *w, l),
                        _ => unreachable!("tangent accumulation is only built for stateless laws"),
                    };
                    *divergence_sum += -c + grad_v;
                    let (q, r) = gram_schmidt(w_next);
                    *w = q;
                    prod[0] *= r[0];
                    prod[1] *= r[1];
                    if j % 16 == 15 || j + 1 == n {
                        log_sums[0] += prod[0].ln();
                        log_sums[1] += prod[1].ln();
                        prod = [1.0; 2];
                    }
                    self.traj.advance(1)?;
                    *steps += 1;
                    if record && (j + 1) % stride == 0 {
                        sample(self.traj.tau(), self.traj.state());
                    }
                }
                let t = (self.running.len() + 1) as f64 * period;
                self.running.push([log_sums[0] / t, log_sums[1] / t]);
            }
        }
        Ok(self.traj.state())
    }

    /// −c + ⟨∂u/∂v⟩ over the accumulated steps: what λ1 + λ2 must follow (Benettin only).
    pub fn mean_divergence(&self) -> Option<f64> {
        match &self.acc {
            Accumulator::Tangent {
                divergence_sum,
                steps,
                ..
            } if *steps > 0 => Some(divergence_sum / *steps as f64),
            _ => None,
        }
    }

    /// The current estimate with error bars (the engine's rule: the largest deviation of the
    /// running value from the final one over the last quarter).
    pub fn estimate(&self) -> LyapunovEstimate {
        let n = self.running.len();
        let last = self.running.last().copied().unwrap_or([f64::NAN; 2]);
        let from = n.saturating_sub((n / 4).max(1));
        let mut err = [0.0f64; 2];
        for r in &self.running[from..] {
            for i in 0..2 {
                err[i] = err[i].max((r[i] - last[i]).abs());
            }
        }
        if n == 0 {
            err = [f64::NAN; 2];
        }
        if !uses_tangent(self.scheme()) {
            err[1] = f64::NAN;
        }
        LyapunovEstimate {
            exponents: last,
            error: err,
            periods: n,
        }
    }

    /// Effort over the last periods.
    pub fn effort(&self) -> Effort {
        self.traj.effort()
    }
}

/// One tangent step of the frame `w` along the state `x` (the state itself is advanced by
/// the controlled trajectory): the new frame and ∂u/∂v at the start of the step.
fn tangent<T: TorqueGradient>(
    rk: &Rk4,
    k: u64,
    x: [f64; 2],
    w: [[f64; 2]; 2],
    law: &T,
) -> (f64, [[f64; 2]; 2]) {
    let grad_v = law.gradient(rk.tau(k), x[0], x[1])[1];
    (grad_v, step_tangent_with(rk, k, x, w, law).1)
}
