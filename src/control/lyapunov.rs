//! The largest Lyapunov exponent under control, from two nearby trajectories renormalised once
//! per section period (Wolf, Swift, Swinney & Vastano 1985), in natural-log units per unit τ.
//!
//! The separation is taken in the controlled system's whole state: with delayed feedback that
//! state is the history segment of one delay, so the distance includes the mean squared
//! difference of (β, v) over [τ − τd, τ] and the renormalisation rescales the whole segment (as
//! jitcdde does for delay equations); the result is the largest exponent of the delay system.
//! With adaptive control μ is part of the state.

use crate::analysis::classify::{classify, PERIOD_TOL};
use crate::analysis::{Attractor, LyapunovEstimate};
use crate::control::{ControlledTrajectory, Effort, SchemeKind};
use crate::error::Result;
use crate::preset::Preset;

/// Two controlled trajectories a distance d0 apart.
#[derive(Debug, Clone)]
pub struct ControlledTwoTrajectory {
    pub fiducial: ControlledTrajectory,
    pub other: ControlledTrajectory,
    pub d0: f64,
    log_sum: f64,
    /// Running estimate after each period.
    pub running: Vec<f64>,
}

impl ControlledTwoTrajectory {
    /// Start with the second trajectory displaced by `d0` along (1, 1)/√2 in (β, v).
    pub fn new(traj: ControlledTrajectory, d0: f64) -> Self {
        let mut other = traj.clone();
        let s = d0 / std::f64::consts::SQRT_2;
        other.displace([s, s]);
        let d0 = other.separation_sq(&traj).sqrt();
        ControlledTwoTrajectory {
            fiducial: traj,
            other,
            d0,
            log_sum: 0.0,
            running: Vec::new(),
        }
    }

    /// Advance both one section period, accumulate ln(d/d0) and renormalise the separation of
    /// the whole state. Returns the fiducial section point.
    pub fn advance_period(&mut self) -> Result<[f64; 2]> {
        let a = self.fiducial.advance_period()?;
        self.other.advance_period()?;
        let d = self.other.separation_sq(&self.fiducial).sqrt().max(1e-300);
        self.log_sum += (d / self.d0).ln();
        self.other.rescale_towards(&self.fiducial, self.d0 / d);
        let t = (self.running.len() + 1) as f64 * self.fiducial.rk.period;
        self.running.push(self.log_sum / t);
        Ok(a)
    }

    /// The current estimate (λ2 NaN); the error bar is the largest deviation of the running
    /// value from the final one over the last quarter of the run (the engine's rule).
    pub fn estimate(&self) -> LyapunovEstimate {
        let n = self.running.len();
        let last = self.running.last().copied().unwrap_or(f64::NAN);
        let from = n.saturating_sub((n / 4).max(1));
        let err = self.running[from..]
            .iter()
            .fold(0.0f64, |e, r| e.max((r - last).abs()));
        LyapunovEstimate {
            exponents: [last, f64::NAN],
            error: [if n == 0 { f64::NAN } else { err }, f64::NAN],
            periods: n,
        }
    }
}

/// What a controlled run reports.
#[derive(Debug, Clone)]
pub struct ControlledLyapunov {
    pub scheme: SchemeKind,
    /// λ1 of the controlled system (of the delay system for delayed feedback).
    pub lambda1: LyapunovEstimate,
    pub attractor: Attractor,
    /// Effort over the last periods.
    pub effort: Effort,
    /// Max |u| in the first period with the control on.
    pub initial_max_u: Option<f64>,
    /// Final μ (adaptive).
    pub mu: Option<f64>,
    /// The section points of the averaged periods.
    pub points: Vec<[f64; 2]>,
}

impl ControlledLyapunov {
    /// Whether λ1 is that of a delay system.
    pub fn is_delay_system(&self) -> bool {
        self.scheme == SchemeKind::Delayed
    }

    /// The `"control"` object of `lyapunov --json`.
    pub fn control_json(&self) -> serde_json::Value {
        let num = crate::cli::output::num;
        serde_json::json!({
            "scheme": self.scheme.name(),
            "rms_u": num(self.effort.rms),
            "max_u": num(self.effort.max),
            "effort_periods": self.effort.periods,
            "initial_max_u": self.initial_max_u.map(num),
            "mu": self.mu.map(num),
            "lambda1_of": if self.is_delay_system() {
                "the delay system (separation over the whole history segment)"
            } else {
                "the controlled flow"
            },
        })
    }
}

/// λ1 by two trajectories, the classification and the effort of the preset's controlled run:
/// `transient` periods discarded (the control switches on at its `start`), then `periods`
/// averaged.
pub fn controlled_lyapunov(p: &Preset) -> Result<ControlledLyapunov> {
    let mut traj = ControlledTrajectory::from_preset(p)?;
    traj.skip_periods(p.run.transient)?;
    let mut two = ControlledTwoTrajectory::new(traj, 1e-8);
    let points = (0..p.run.periods)
        .map(|_| two.advance_period())
        .collect::<Result<Vec<_>>>()?;
    let est = two.estimate();
    let f = &two.fiducial;
    Ok(ControlledLyapunov {
        scheme: p.control.scheme,
        attractor: classify(&points, est.exponents[0], est.error[0], PERIOD_TOL),
        lambda1: est,
        effort: f.effort(),
        initial_max_u: f.initial_max_u(),
        mu: f.mu(),
        points,
    })
}
