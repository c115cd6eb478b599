//! Delayed feedback control (Pyragas 1992; paper §10, equation (10.1), docs/model.md §5):
//! u = K (β(τ − τd) − β(τ)), the difference wrapped to (−π, π] by default so that it can vanish
//! on rotating orbits too (the raw difference is the labelled alternative).
//!
//! The control turns the ODE into a delay differential equation. Its history is kept at the RK4
//! step resolution, each sample holding β and its derivative v = β', and β(τ − τd) at the RK4
//! stage times comes from cubic Hermite interpolation between the two samples around τ − τd
//! (the continuous extension used by DDE solvers, e.g. Bellen & Zennaro, *Numerical Methods
//! for Delay Differential Equations*, §4.1). Before the history starts, β is the initial β0.

use crate::control::spec::Difference;
use crate::error::{Error, Result};
use crate::integrate::{Rhs, Rk4, Stage};

/// Most samples a delay history may hold: 2^24 samples of (β, β'), 256 MiB. A delay needing
/// more RK4 steps of history is refused by [`check_delay`] before anything is allocated.
pub const MAX_HISTORY_SAMPLES: usize = 1 << 24;

/// Bytes of one history sample (β and β').
const SAMPLE_BYTES: usize = std::mem::size_of::<[f64; 2]>();

/// Samples a history on step `h` reaching back `max_delay` holds: ⌈max_delay/h⌉ + 3 rounded up
/// to a power of two; `None` beyond [`MAX_HISTORY_SAMPLES`] (or for a non-finite ratio).
pub fn history_samples(max_delay: f64, h: f64) -> Option<usize> {
    let steps = (max_delay / h).ceil();
    if !(steps >= 0.0 && steps + 3.0 <= MAX_HISTORY_SAMPLES as f64) {
        return None;
    }
    Some((steps as usize + 3).next_power_of_two())
}

/// The delay τd on RK4 step h can be run: at least one step (the past is interpolated between
/// samples), and its history within [`MAX_HISTORY_SAMPLES`].
pub fn check_delay(tau_d: f64, h: f64) -> Result<()> {
    if tau_d < h * (1.0 - 1e-9) {
        return Err(Error::InvalidParameter {
            field: "control.tau_d".into(),
            rule: format!(">= the RK4 step h = {h}"),
            value: tau_d,
        });
    }
    if history_samples(tau_d, h).is_none() {
        let steps = MAX_HISTORY_SAMPLES - 3;
        return Err(Error::InvalidParameter {
            field: "control.tau_d".into(),
            rule: format!(
                "at most {steps} RK4 steps of history (τd/h ≤ {steps}, τd ≤ {:.6} at h = {h}; \
                 about {} MiB); lower tau_d or steps_per_period",
                steps as f64 * h,
                (MAX_HISTORY_SAMPLES * SAMPLE_BYTES) >> 20
            ),
            value: tau_d,
        });
    }
    Ok(())
}

/// Cubic Hermite interpolation on [t_i, t_i + h] at θ = (t − t_i)/h ∈ [0, 1] from the values
/// y0, y1 and derivatives d0, d1 at the ends.
#[inline(always)]
pub fn hermite(theta: f64, h: f64, y0: f64, d0: f64, y1: f64, d1: f64) -> f64 {
    let t2 = theta * theta;
    let t3 = t2 * theta;
    let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    let h10 = t3 - 2.0 * t2 + theta;
    let h01 = -2.0 * t3 + 3.0 * t2;
    let h11 = t3 - t2;
    h00 * y0 + h * h10 * d0 + h01 * y1 + h * h11 * d1
}

/// The time derivative of [`hermite`] at θ.
#[inline(always)]
pub fn hermite_derivative(theta: f64, h: f64, y0: f64, d0: f64, y1: f64, d1: f64) -> f64 {
    let t2 = theta * theta;
    let h00 = 6.0 * t2 - 6.0 * theta;
    let h10 = 3.0 * t2 - 4.0 * theta + 1.0;
    let h11 = 3.0 * t2 - 2.0 * theta;
    (h00 * (y0 - y1)) / h + h10 * d0 + h11 * d1
}

/// Where one RK4 stage time t_j + a h (a = 0, ½, 1) falls in the past: τ − τd lies `back`
/// samples before step j plus θ of an interval, with the Hermite weights of θ precomputed
/// (on a fixed grid with a fixed delay they are the same for every step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageInterp {
    /// The left sample is j − back.
    pub back: u64,
    /// Fraction a of the step (0, ½ or 1).
    pub stage: f64,
    /// Weights of (y_i, y'_i, y_{i+1}, y'_{i+1}), h included.
    pub weights: [f64; 4],
}

/// The interpolation of the delayed value at the three RK4 stage times of every step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DelayStencil {
    pub h: f64,
    pub tau_d: f64,
    pub stages: [StageInterp; 3],
}

impl DelayStencil {
    /// The stencil for step h and delay τd ≥ h (a delay within 1e-9 steps of a whole number of
    /// steps is taken as exactly that number).
    pub fn new(h: f64, tau_d: f64) -> Self {
        let mut d = tau_d / h;
        if (d - d.round()).abs() < 1e-9 {
            d = d.round();
        }
        let stage = |a: f64| {
            // t_j + a h − τd = t_{j − back} + θ h
            let offset = a - d; // in steps, relative to j
            let left = offset.floor();
            let theta = offset - left;
            let t2 = theta * theta;
            let t3 = t2 * theta;
            StageInterp {
                back: (-left) as u64,
                stage: a,
                weights: [
                    2.0 * t3 - 3.0 * t2 + 1.0,
                    h * (t3 - 2.0 * t2 + theta),
                    -2.0 * t3 + 3.0 * t2,
                    h * (t3 - t2),
                ],
            }
        };
        DelayStencil {
            h,
            tau_d,
            stages: [stage(0.0), stage(0.5), stage(1.0)],
        }
    }
}

/// The past of one scalar y on the grid t_j = t0 + j h: a ring buffer of (y, y') samples long
/// enough to reach back one delay (plus one interval), constant `y_before` before t0.
#[derive(Debug, Clone)]
pub struct DelayHistory {
    t0: f64,
    h: f64,
    y_before: f64,
    /// (y, y') at grid index j, stored at slot j mod capacity (a power of two).
    samples: Vec<[f64; 2]>,
    mask: u64,
    /// Grid index of the newest sample (valid when `count > 0`).
    newest: u64,
    count: u64,
}

impl DelayHistory {
    /// An empty history on the grid (t0, h) reaching back `max_delay`, equal to `y_before` for
    /// t ≤ t0; refused when it would hold more than [`MAX_HISTORY_SAMPLES`] samples.
    pub fn new(t0: f64, h: f64, max_delay: f64, y_before: f64) -> Result<Self> {
        let capacity = history_samples(max_delay, h).ok_or_else(|| Error::InvalidParameter {
            field: "delay history".into(),
            rule: format!("at most {MAX_HISTORY_SAMPLES} samples of step h = {h} long"),
            value: max_delay,
        })?;
        Ok(DelayHistory {
            t0,
            h,
            y_before,
            samples: vec![[y_before, 0.0]; capacity],
            mask: capacity as u64 - 1,
            newest: 0,
            count: 0,
        })
    }

    /// Append the sample at grid index `j` (the next one after the newest).
    #[inline(always)]
    pub fn push(&mut self, j: u64, y: f64, dy: f64) {
        debug_assert!(self.count == 0 || j == self.newest + 1);
        self.samples[(j & self.mask) as usize] = [y, dy];
        self.newest = j;
        self.count += 1;
    }

    /// y at the three stage times of step j (the newest sample) minus τd, by the precomputed
    /// Hermite weights of `stencil`; the first τd of the history goes through [`Self::eval`].
    #[inline(always)]
    pub fn delayed_at_stages(&self, j: u64, stencil: &DelayStencil) -> [f64; 3] {
        let mut out = [0.0; 3];
        for (o, st) in out.iter_mut().zip(&stencil.stages) {
            *o = if j > st.back {
                let i = j - st.back;
                let a = self.samples[(i & self.mask) as usize];
                let w = &st.weights;
                if w[2] == 0.0 && w[3] == 0.0 {
                    a[0]
                } else {
                    let b = self.samples[((i + 1) & self.mask) as usize];
                    w[0] * a[0] + w[1] * a[1] + w[2] * b[0] + w[3] * b[1]
                }
            } else {
                self.eval(self.t0 + (j as f64 + st.stage) * self.h - stencil.tau_d)
            };
        }
        out
    }

    /// Replace the newest sample (after the state was displaced by hand).
    pub fn set_newest(&mut self, y: f64, dy: f64) {
        self.samples[(self.newest & self.mask) as usize] = [y, dy];
    }

    /// Number of samples kept (the ring's length).
    pub fn capacity(&self) -> usize {
        self.samples.len()
    }

    /// y(t) for t ≤ the newest sample's time: `y_before` up to t0, otherwise the cubic Hermite
    /// interpolant of the two samples around t. Times older than the ring's reach return the
    /// oldest kept sample (never reached when the delay fits the capacity).
    #[inline(always)]
    pub fn eval(&self, t: f64) -> f64 {
        let s = (t - self.t0) / self.h;
        if s <= 0.0 || self.count == 0 {
            return self.y_before;
        }
        let n = self.samples.len() as u64;
        let mut i = s.floor() as u64;
        let slot = |j: u64| (j & self.mask) as usize;
        let mut theta = s - i as f64;
        if i >= self.newest {
            // at (or, by rounding, a hair past) the newest sample
            i = self.newest.saturating_sub(1);
            theta = if self.newest == 0 { 0.0 } else { 1.0 };
            if self.newest == 0 {
                return self.samples[0][0];
            }
        }
        let oldest = (self.newest + 1).saturating_sub(n.min(self.count));
        if i < oldest {
            return self.samples[slot(oldest)][0];
        }
        let a = self.samples[slot(i)];
        let b = self.samples[slot(i + 1)];
        hermite(theta, self.h, a[0], a[1], b[0], b[1])
    }

    /// Mean of |Δ|² over the samples of one delay `window` back from the newest (excluding the
    /// newest), Δ the difference to `other` on the same grid — the history part of the delay
    /// system's separation norm.
    pub fn mean_square_difference(&self, other: &DelayHistory, window: usize) -> f64 {
        let n = self.samples.len() as u64;
        let m = (window as u64).min(self.count.saturating_sub(1)).min(n - 1);
        if m == 0 {
            return 0.0;
        }
        let mut sum = 0.0;
        for back in 1..=m {
            let j = ((self.newest - back) & self.mask) as usize;
            let (a, b) = (self.samples[j], other.samples[j]);
            sum += (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
        }
        sum / m as f64
    }

    /// Move every sample of `self` towards `fiducial`: y ← y_f + scale (y − y_f) (the
    /// renormalisation of the whole history segment in the two-trajectory method).
    pub fn rescale_towards(&mut self, fiducial: &DelayHistory, scale: f64) {
        for (a, f) in self.samples.iter_mut().zip(&fiducial.samples) {
            a[0] = f[0] + scale * (a[0] - f[0]);
            a[1] = f[1] + scale * (a[1] - f[1]);
        }
        self.y_before = fiducial.y_before + scale * (self.y_before - fiducial.y_before);
    }
}

/// One RK4 step of a two-component delay system x' = F(stage, x, y(τ − τd)), with the delayed
/// values at the start, middle and end of the step taken from the history before the step
/// ([`DelayHistory::delayed_at_stages`]).
pub struct WithDelayed<F> {
    /// y(τ − τd) at the three stage times.
    pub delayed: [f64; 3],
    pub f: F,
}

impl<F: Fn(&Stage, [f64; 2], f64) -> [f64; 2]> Rhs for WithDelayed<F> {
    type State = [f64; 2];

    #[inline(always)]
    fn deriv(&self, s: &Stage, x: &[f64; 2]) -> [f64; 2] {
        (self.f)(s, *x, self.delayed[s.index])
    }
}

/// Pyragas control with its history of β.
#[derive(Debug, Clone)]
pub struct DelayedFeedback {
    /// Gain K.
    pub gain: f64,
    /// Delay τd in units of τ.
    pub tau_d: f64,
    pub difference: Difference,
    /// Control on for τ ≥ start.
    pub start: f64,
    pub history: DelayHistory,
    pub stencil: DelayStencil,
}

impl DelayedFeedback {
    /// The control with an empty history starting at grid step `k0` of `rk` from state `x0`
    /// (β = β0 before); τd must pass [`check_delay`].
    pub fn new(
        rk: &Rk4,
        k0: u64,
        x0: [f64; 2],
        gain: f64,
        tau_d: f64,
        difference: Difference,
        start: f64,
    ) -> Result<Self> {
        check_delay(tau_d, rk.h)?;
        let mut history = DelayHistory::new(rk.tau(k0), rk.h, tau_d, x0[0])?;
        history.push(0, x0[0], x0[1]);
        Ok(DelayedFeedback {
            gain,
            tau_d,
            difference,
            start,
            history,
            stencil: DelayStencil::new(rk.h, tau_d),
        })
    }

    /// u = K · diff(β(τ − τd) − β(τ)) when on (equation (10.1)).
    #[inline(always)]
    pub fn torque(&self, tau: f64, beta_delayed: f64, beta: f64) -> f64 {
        if tau >= self.start {
            self.gain * self.difference.apply(beta_delayed - beta)
        } else {
            0.0
        }
    }

    /// One RK4 step of the pendulum with delayed feedback from grid step `k` (history index
    /// `j` = steps since the history began); records the new sample. Returns the new state and
    /// u at the step start.
    #[inline(always)]
    pub fn step(&mut self, rk: &Rk4, k: u64, j: u64, x: [f64; 2]) -> ([f64; 2], f64) {
        let delayed = self.history.delayed_at_stages(j, &self.stencil);
        let m = &rk.model;
        let system = WithDelayed {
            delayed,
            // x' = (v, f + K diff(β(τ − τd) − β)) (equation (10.1))
            f: |s: &Stage, x: [f64; 2], yd: f64| {
                [
                    x[1],
                    m.accel(s.drive, x[0], x[1]) + self.torque(s.tau, yd, x[0]),
                ]
            },
        };
        let xn = rk.step_with(k, x, &system);
        self.history.push(j + 1, xn[0], xn[1]);
        (xn, self.torque(rk.tau(k), delayed[0], x[0]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_is_exact_for_cubics() {
        let p = |t: f64| 1.0 - 2.0 * t + 0.5 * t * t - 0.3 * t * t * t;
        let dp = |t: f64| -2.0 + t - 0.9 * t * t;
        let (a, h) = (0.7, 0.4);
        for i in 0..=10 {
            let th = i as f64 / 10.0;
            let t = a + th * h;
            let y = hermite(th, h, p(a), dp(a), p(a + h), dp(a + h));
            let d = hermite_derivative(th, h, p(a), dp(a), p(a + h), dp(a + h));
            assert!((y - p(t)).abs() < 1e-14, "{th}");
            assert!((d - dp(t)).abs() < 1e-13, "{th}");
        }
    }

    #[test]
    fn history_before_start_and_ring_reach() {
        let mut hist = DelayHistory::new(0.0, 0.1, 0.5, 2.0).unwrap();
        assert_eq!(hist.eval(-1.0), 2.0);
        for j in 0..100u64 {
            let t = j as f64 * 0.1;
            hist.push(j, t * t, 2.0 * t);
        }
        // within reach of the newest sample (t = 9.9) by one delay: exact for a quadratic
        for t in [9.4, 9.45, 9.63, 9.9] {
            assert!((hist.eval(t) - t * t).abs() < 1e-12, "{t}");
        }
    }
}
