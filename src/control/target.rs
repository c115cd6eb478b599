//! Targets for adaptive and sliding-mode control (docs/model.md §5): a constant level, a sinusoid
//! A sin(ωτ + φ) + offset, or a periodic orbit recorded from the uncontrolled system at other
//! parameters (e.g. the period-2 orbit at γ = 1.9 as the target inside the chaotic regime).

use crate::control::delayed::hermite;
use crate::error::{Error, Result};
use crate::integrate::section::{detect_period, MAX_PERIOD, PERIOD_TOL};
use crate::integrate::{Rk4, Section, Trajectory};
use crate::model::Model;

/// A periodic solution of the uncontrolled system sampled on an RK4 grid: β, v = β' and
/// a = β'' = f(τ, β, v) at every step of one orbit period p·Ts (the closing sample included).
#[derive(Debug, Clone)]
pub struct RecordedOrbit {
    /// The model the orbit solves (its parameters differ from the controlled system's).
    pub model: Model,
    /// Time of the first sample.
    pub tau_start: f64,
    /// Sample spacing.
    pub h: f64,
    /// Period of the orbit in section periods.
    pub period_sections: usize,
    /// Turns of β·2π gained over one orbit period (0 for oscillations).
    pub turn: f64,
    samples: Vec<[f64; 3]>,
    /// (β, β', β'') at the half-steps, from the interpolant (RK4's middle stages fall there).
    half: Vec<[f64; 3]>,
}

impl RecordedOrbit {
    /// Integrate the uncontrolled `model` from `x0` for `transient` section periods, detect the
    /// period p of the attractor on the section (docs/model.md §3), and record one orbit period.
    /// Errors when the attractor is not periodic (period ≤ 64).
    pub fn record(
        model: Model,
        section: Section,
        steps_per_period: usize,
        tau0: f64,
        x0: [f64; 2],
        transient: usize,
    ) -> Result<Self> {
        let rk = Rk4::new(model, section, steps_per_period, tau0);
        let mut traj = Trajectory::new(rk, x0);
        traj.skip_periods(transient)?;
        let probe = 2 * MAX_PERIOD + 16 + 16;
        let pts = (0..probe)
            .map(|_| traj.advance_period())
            .collect::<Result<Vec<_>>>()?;
        let (p, _rotation) = detect_period(&pts, MAX_PERIOD, PERIOD_TOL).ok_or_else(|| {
            Error::Input(format!(
                "control target orbit: the uncontrolled motion at the orbit_set parameters \
                 (gamma = {}, c = {}, …) is not periodic after {transient} periods; choose \
                 parameters with a periodic attractor",
                model.params.gamma, model.params.c
            ))
        })?;
        let n = p * traj.rk.steps_per_period;
        let tau_start = traj.tau();
        let mut samples = Vec::with_capacity(n + 1);
        for i in 0..=n {
            let (b, v) = (traj.x[0], traj.x[1]);
            samples.push([b, v, model.f(traj.tau(), b, v)]);
            if i < n {
                traj.advance(1)?;
            }
        }
        let raw_turn = samples[n][0] - samples[0][0];
        let turn = std::f64::consts::TAU * (raw_turn / std::f64::consts::TAU).round();
        // close the orbit exactly: the last sample is the first one, one turn on
        samples[n] = [samples[0][0] + turn, samples[0][1], samples[0][2]];
        let mut orbit = RecordedOrbit {
            model,
            tau_start,
            h: traj.rk.h,
            period_sections: p,
            turn,
            samples,
            half: Vec::new(),
        };
        orbit.half = (0..n)
            .map(|i| orbit.interpolate(i, 0.5, orbit.tau_start + (i as f64 + 0.5) * orbit.h))
            .collect();
        Ok(orbit)
    }

    /// (β, β', β'') at θ of interval i (no laps): Hermite of (β, v) and (v, a), then
    /// β'' = f(τ, β, β').
    fn interpolate(&self, i: usize, theta: f64, tau: f64) -> [f64; 3] {
        let (a, b) = (self.samples[i], self.samples[i + 1]);
        let beta = hermite(theta, self.h, a[0], a[1], b[0], b[1]);
        let v = hermite(theta, self.h, a[1], a[2], b[1], b[2]);
        [beta, v, self.model.f(tau, beta, v)]
    }

    /// Orbit period in τ.
    pub fn period(&self) -> f64 {
        self.h * (self.samples.len() - 1) as f64
    }

    /// (β, β', β'') of the orbit at τ, extended periodically (plus `turn` per period): β and
    /// β' by cubic Hermite interpolation of (β, v) and (v, a), β'' = f(τ, β, β') of the orbit's
    /// model.
    pub fn eval(&self, tau: f64) -> [f64; 3] {
        let n = self.samples.len() - 1;
        let s = (tau - self.tau_start) / self.h;
        let laps = (s / n as f64).floor();
        let r = s - laps * n as f64;
        let i = (r.floor() as usize).min(n - 1);
        let theta = r - i as f64;
        // the RK4 stage times of a run on the same grid: table look-ups
        let at = if theta < 1e-9 {
            self.samples[i]
        } else if (theta - 0.5).abs() < 1e-9 {
            self.half[i]
        } else if theta > 1.0 - 1e-9 {
            self.samples[i + 1]
        } else {
            let mut y = self.interpolate(i, theta, tau);
            y[0] += laps * self.turn;
            return y;
        };
        [at[0] + laps * self.turn, at[1], at[2]]
    }
}

/// A desired motion βd(τ) with its first two derivatives.
#[derive(Debug, Clone)]
pub enum Target {
    /// βd = level.
    Level(f64),
    /// βd = A sin(ωτ + φ) + offset.
    Sinusoid {
        amplitude: f64,
        omega: f64,
        phase: f64,
        offset: f64,
    },
    /// A recorded periodic orbit.
    Orbit(Box<RecordedOrbit>),
}

impl Target {
    /// (βd, βd', βd'') at τ.
    #[inline]
    pub fn eval(&self, tau: f64) -> [f64; 3] {
        match self {
            Target::Level(b) => [*b, 0.0, 0.0],
            Target::Sinusoid {
                amplitude,
                omega,
                phase,
                offset,
            } => {
                let (s, c) = (omega * tau + phase).sin_cos();
                [
                    amplitude * s + offset,
                    amplitude * omega * c,
                    -amplitude * omega * omega * s,
                ]
            }
            Target::Orbit(o) => o.eval(tau),
        }
    }

    /// The target's period in section periods, when it has one commensurate with the section.
    pub fn period_sections(&self, section_period: f64) -> Option<usize> {
        match self {
            Target::Level(_) => Some(1),
            Target::Orbit(o) => Some(o.period_sections),
            Target::Sinusoid { omega, .. } => {
                let ratio = std::f64::consts::TAU / omega / section_period;
                let p = ratio.round();
                ((ratio - p).abs() < 1e-9 && p >= 1.0).then_some(p as usize)
            }
        }
    }
}
