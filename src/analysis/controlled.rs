//! Lyapunov exponents under control (docs/model.md §4–5): the largest from two nearby
//! trajectories renormalised once per section period (Wolf, Swift, Swinney & Vastano 1985), in
//! natural-log units per unit τ, for every law; the full spectrum by [`Benettin`] for the
//! stateless laws.
//!
//! The separation is taken in the controlled system's whole state: with delayed feedback that
//! state is the history segment of one delay, so the distance includes the mean squared
//! difference of (β, v) over [τ − τd, τ] and the renormalisation rescales the whole segment (as
//! jitcdde does for delay equations); the result is the largest exponent of the delay system.
//! With adaptive control μ is part of the state.
//!
//! The laws with a state of their own have their spectrum too ([`stateful_lyapunov_spectrum`]):
//! the k largest exponents of the delay system on its discretised history segment, and the
//! three of (β, v, μ) under adaptive control, by Benettin's method ([`crate::analysis::delay_lyapunov`]).

use crate::analysis::classify::{classify, classify_checked, PERIOD_TOL};
use crate::analysis::delay_lyapunov::{
    alignment_periods, delay_tangent_bytes, discretised_dimension, AdaptiveSpectrum, DelaySpectrum,
    SpectrumEstimate,
};
use crate::analysis::lyapunov::{require_periods, Benettin, RunningMean};
use crate::analysis::{Attractor, LyapunovEstimate};
use crate::control::delayed::{delay_window, history_samples};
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
    /// Running estimate (λ1, NaN) after each period.
    pub history: RunningMean,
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
            history: RunningMean::default(),
        }
    }

    /// Advance both one section period, accumulate ln(d/d0) and renormalise the separation of
    /// the whole state. Returns the fiducial section point.
    pub fn advance_period(&mut self) -> Result<[f64; 2]> {
        self.advance_period_sampled(None, |_, _| {})
    }

    /// [`Self::advance_period`], handing the fiducial (τ, state) to `sample` every `stride`
    /// steps when a stride is given.
    pub fn advance_period_sampled(
        &mut self,
        stride: Option<usize>,
        sample: impl FnMut(f64, [f64; 2]),
    ) -> Result<[f64; 2]> {
        let a = self
            .fiducial
            .advance_pair_period_sampled(&mut self.other, stride, sample)?;
        let d = self.other.separation_sq(&self.fiducial).sqrt().max(1e-300);
        self.log_sum += (d / self.d0).ln();
        self.other.rescale_towards(&self.fiducial, self.d0 / d);
        let t = (self.history.running.len() + 1) as f64 * self.fiducial.rk.period;
        self.history.running.push([self.log_sum / t, f64::NAN]);
        Ok(a)
    }

    /// The current estimate (λ2 NaN); the error bar is the largest deviation of the running
    /// value from the final one over the last quarter of the run (the engine's rule).
    pub fn estimate(&self) -> LyapunovEstimate {
        let running = &self.history.running;
        LyapunovEstimate {
            exponents: [running.last().map_or(f64::NAN, |r| r[0]), f64::NAN],
            error: [self.history.error()[0], f64::NAN],
            periods: running.len(),
        }
    }
}

/// Initial (and renormalised) separation of the two trajectories. Larger than the engine's 1e-8:
/// strongly contracting controls (sliding mode, λ1 ≈ −λ = −2) shrink the separation by
/// e^{λ1 Ts} ≈ 2e-3 per period, and with β unwrapped to |β| ~ 1e3 on a rotation the
/// separation must stay well above the round-off of β (~1e-13); 1e-6 keeps it at ~1e-9.
pub const TWO_TRAJECTORY_D0: f64 = 1e-6;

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
}

/// λ1 by two trajectories, the classification and the effort of the preset's controlled run:
/// `transient` periods discarded (the control switches on at its `start`), then `periods`
/// averaged.
pub fn controlled_lyapunov(p: &Preset) -> Result<ControlledLyapunov> {
    require_periods(p.run.periods)?;
    let mut traj = p.controlled_trajectory()?;
    traj.skip_periods(p.run.transient)?;
    let mut two = ControlledTwoTrajectory::new(traj, TWO_TRAJECTORY_D0);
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

/// The full spectrum (λ1, λ2) of the controlled flow by Benettin's method with the law's
/// Jacobian (QR after every step), and the mean divergence −c + ⟨∂u/∂v⟩ that λ1 + λ2 must equal.
#[derive(Debug, Clone)]
pub struct ControlledSpectrum {
    pub estimate: LyapunovEstimate,
    pub mean_divergence: f64,
}

/// Benettin's spectrum of the preset's controlled flow when the law is stateless (none, torque,
/// periodic, sliding); `None` for delayed and adaptive control, whose state is larger.
pub fn controlled_lyapunov_spectrum(p: &Preset) -> Result<Option<ControlledSpectrum>> {
    require_periods(p.run.periods)?;
    let mut traj = p.controlled_trajectory()?;
    if !traj.is_stateless() {
        return Ok(None);
    }
    traj.skip_periods(p.run.transient)?;
    // re-orthonormalise every step: inside a sliding boundary layer λ2 ≈ −(F + η)/Φ, and over
    // a whole period the two columns would become parallel to round-off
    let mut b = Benettin::with_reorth(traj, 1);
    for _ in 0..p.run.periods {
        b.advance_period()?;
    }
    Ok(Some(ControlledSpectrum {
        estimate: b.estimate(),
        mean_divergence: b.mean_divergence().unwrap_or(f64::NAN),
    }))
}

/// The classification of a controlled run by the exponents of the controlled flow (docs/model.md
/// §4, "Classification"): λ1 of Benettin's spectrum with the law's Jacobian when the law is
/// stateless and the spectrum was computed, else λ1 by two trajectories over the whole
/// controlled state; or why there is none (a run too short for an error bar, a λ1 that is not
/// finite).
pub fn classify_controlled(
    points: &[[f64; 2]],
    two_trajectory: &LyapunovEstimate,
    spectrum: Option<&ControlledSpectrum>,
) -> std::result::Result<Attractor, String> {
    let est = spectrum.map_or(two_trajectory, |s| &s.estimate);
    let error = est.checked_error().map(|e| e[0]);
    classify_checked(points, est.exponents[0], error, PERIOD_TOL)
}

/// Section points of a preset's controlled run after its transient (β unwrapped).
pub fn controlled_section_points(p: &Preset) -> Result<Vec<[f64; 2]>> {
    let mut traj = p.controlled_trajectory()?;
    traj.skip_periods(p.run.transient)?;
    (0..p.run.periods).map(|_| traj.advance_period()).collect()
}

/// Exponents the delay system's spectrum has by default.
pub const DELAY_EXPONENTS: usize = 4;

/// How many exponents the spectrum of a law with a state of its own has by default: 4 of the
/// delay system, the 3 of (β, v, μ) under adaptive control; `None` for the stateless laws
/// (their spectrum is the 2 of (β, v)).
pub fn default_exponent_count(scheme: SchemeKind) -> Option<usize> {
    match scheme {
        SchemeKind::Delayed => Some(DELAY_EXPONENTS),
        SchemeKind::Adaptive => Some(3),
        _ => None,
    }
}

/// The k largest exponents of a controlled run whose law has a state of its own.
#[derive(Debug, Clone)]
pub struct StatefulSpectrum {
    pub estimate: SpectrumEstimate,
    /// −c + ⟨∂u/∂v⟩ of adaptive control, what λ1 + λ2 + λ3 equals while μ stays off its
    /// bounds; `None` for the delay system.
    pub mean_divergence: Option<f64>,
    /// The dimension of the state the exponents are of (N + 2⌈τd/h⌉ for the delay system).
    pub dimension: usize,
}

/// What the spectrum of k exponents of a preset's stateful law costs before anything is
/// allocated: (bytes of tangent functions and running values kept, RK4 steps with a tangent
/// step counted as one); `None` for a stateless law.
pub fn stateful_spectrum_cost(p: &Preset, k: usize) -> Result<Option<(f64, f64)>> {
    let running = (p.run.periods * k) as f64 * 8.0;
    let (spp, periods) = (p.run.steps_per_period as f64, p.run.periods as f64);
    let steps = (p.run.transient as f64 + periods * (1 + k) as f64) * spp;
    match p.control.scheme {
        SchemeKind::Delayed => {
            let rk = p.rk4()?;
            let tau_d = p.control.tau_d.resolve(rk.period);
            crate::control::delayed::check_delay(tau_d, rk.h)?;
            let capacity = history_samples(tau_d, rk.h).unwrap_or(usize::MAX);
            // the steps to fill one delay of history after the transient, and the frame's
            // alignment before its logarithms count
            let window = delay_window(tau_d, rk.h);
            let align = alignment_periods(window, p.run.steps_per_period) as f64;
            let fill = window as f64 + align * (1 + k) as f64 * spp;
            Ok(Some((
                delay_tangent_bytes(k, capacity) + running,
                steps + fill,
            )))
        }
        SchemeKind::Adaptive => Ok(Some((running, steps))),
        _ => Ok(None),
    }
}

/// The dimension of the state a preset's stateful law's exponents are of: N + 2⌈τd/h⌉ for the
/// delay system, 3 for adaptive control; `None` for a stateless law.
pub fn stateful_dimension(p: &Preset) -> Result<Option<usize>> {
    match p.control.scheme {
        SchemeKind::Delayed => {
            let rk = p.rk4()?;
            let w = delay_window(p.control.tau_d.resolve(rk.period), rk.h);
            Ok(Some(discretised_dimension(2, w)))
        }
        SchemeKind::Adaptive => Ok(Some(3)),
        _ => Ok(None),
    }
}

/// Benettin's spectrum of k exponents of the preset's controlled run when the law has a state
/// of its own: the delay system on its discretised history ([`DelaySpectrum`]) or (β, v, μ)
/// under adaptive control ([`AdaptiveSpectrum`]); `transient` periods discarded, then
/// `periods` averaged. `None` for the stateless laws.
pub fn stateful_lyapunov_spectrum(p: &Preset, k: usize) -> Result<Option<StatefulSpectrum>> {
    require_periods(p.run.periods)?;
    let scheme = p.control.scheme;
    if default_exponent_count(scheme).is_none() {
        return Ok(None);
    }
    let mut traj = p.controlled_trajectory()?;
    traj.skip_periods(p.run.transient)?;
    Ok(Some(if scheme == SchemeKind::Delayed {
        let mut s = DelaySpectrum::start(traj, k)?;
        for _ in 0..p.run.periods {
            s.advance_period()?;
        }
        StatefulSpectrum {
            estimate: s.estimate(),
            mean_divergence: None,
            dimension: s.dimension(),
        }
    } else {
        let mut s = AdaptiveSpectrum::start(traj, k)?;
        for _ in 0..p.run.periods {
            s.advance_period()?;
        }
        StatefulSpectrum {
            estimate: s.estimate(),
            mean_divergence: s.mean_divergence(),
            dimension: 3,
        }
    }))
}
