//! Delayed feedback control (Pyragas 1992; paper §10, equation (10.1), docs/model.md §5):
//! u = K (β(τ − τd) − β(τ)), the difference wrapped to (−π, π] by default so that it can vanish
//! on rotating orbits too (the raw difference is the labelled alternative).
//!
//! The control turns the ODE into a delay differential equation. Its history is kept at the RK4
//! step resolution, each sample holding β and its derivative v = β', and β(τ − τd) at the RK4
//! stage times comes from cubic Hermite interpolation between the two samples around τ − τd
//! (the continuous extension used by DDE solvers, e.g. Bellen & Zennaro, *Numerical Methods
//! for Delay Differential Equations*, §4.1). Before the history starts, β is the initial β0.

use std::marker::PhantomData;

use crate::control::spec::Difference;
use crate::error::{Error, Result};
use crate::integrate::rhs::StateVector;
use crate::integrate::{Rhs, Rk4, Stage};
use crate::model::Model;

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

    /// An empty history on the same grid and ring length, zero before its first sample (for
    /// the tangent functions of a delay system).
    pub fn blank_like(&self) -> DelayHistory {
        DelayHistory {
            t0: self.t0,
            h: self.h,
            y_before: 0.0,
            samples: vec![[0.0; 2]; self.samples.len()],
            mask: self.mask,
            newest: 0,
            count: 0,
        }
    }

    /// Samples reached back from the newest by a window of `window`: at most the samples held.
    fn reach(&self, window: usize) -> u64 {
        (window as u64)
            .min(self.count.saturating_sub(1))
            .min(self.samples.len() as u64 - 1)
    }

    /// The ring slots of the samples `from` to `to` (≥ `from`, < the ring's length) samples
    /// before the newest, as at most two contiguous ranges (the second empty when the samples
    /// do not wrap around the ring's end).
    #[inline(always)]
    fn slots_back(&self, from: u64, to: u64) -> [std::ops::Range<usize>; 2] {
        let lo = ((self.newest - to) & self.mask) as usize;
        let hi = ((self.newest - from) & self.mask) as usize;
        if lo <= hi {
            [lo..hi + 1, 0..0]
        } else {
            [lo..self.samples.len(), 0..hi + 1]
        }
    }

    /// Mean of the products of the (y, y') samples with `other`'s over the `window` samples
    /// before the newest (the history part of [`DelayTangent::dot`], the inner product whose
    /// norm [`Self::mean_square_difference`] is).
    pub fn window_dot(&self, other: &DelayHistory, window: usize) -> f64 {
        let m = self.reach(window);
        if m == 0 {
            return 0.0;
        }
        // newest first, as the samples lie back from the newest
        let mut sum = 0.0;
        for r in self.slots_back(1, m).into_iter().rev() {
            for (a, b) in self.samples[r.clone()].iter().zip(&other.samples[r]).rev() {
                sum += a[0] * b[0] + a[1] * b[1];
            }
        }
        sum / m as f64
    }

    /// self ← self + a · other on the newest sample and the `window` before it.
    pub fn window_add_scaled(&mut self, a: f64, other: &DelayHistory, window: usize) {
        for r in self.slots_back(0, self.reach(window)) {
            for (s, o) in self.samples[r.clone()].iter_mut().zip(&other.samples[r]) {
                s[0] += a * o[0];
                s[1] += a * o[1];
            }
        }
    }

    /// self ← s · self on the newest sample and the `window` before it.
    pub fn window_scale(&mut self, s: f64, window: usize) {
        for r in self.slots_back(0, self.reach(window)) {
            for y in &mut self.samples[r] {
                y[0] *= s;
                y[1] *= s;
            }
        }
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

    /// The right-hand side of the pendulum under this law on the model of `rk`.
    #[inline(always)]
    pub fn rhs<'a>(&self, model: &'a Model) -> PyragasRhs<'a> {
        PyragasRhs {
            model,
            gain: self.gain,
            difference: self.difference,
            start: self.start,
        }
    }

    /// u = K · diff(β(τ − τd) − β(τ)) when on (equation (10.1)).
    #[inline(always)]
    pub fn torque(&self, tau: f64, beta_delayed: f64, beta: f64) -> f64 {
        pyragas_torque(
            self.gain,
            self.difference,
            self.start,
            tau,
            beta_delayed,
            beta,
        )
    }

    /// One RK4 step of the pendulum with delayed feedback from grid step `k` (history index
    /// `j` = steps since the history began); records the new sample. Returns the new state and
    /// u at the step start.
    #[inline(always)]
    pub fn step(&mut self, rk: &Rk4, k: u64, j: u64, x: [f64; 2]) -> ([f64; 2], f64) {
        self.step_with_tangents(rk, k, j, x, &mut [])
    }

    /// [`Self::step`] with tangent functions advanced by the linearised delay equation of the
    /// same step ([`step_delay`]).
    #[inline(always)]
    pub fn step_with_tangents(
        &mut self,
        rk: &Rk4,
        k: u64,
        j: u64,
        x: [f64; 2],
        tangents: &mut [DelayTangent<2>],
    ) -> ([f64; 2], f64) {
        let sys = self.rhs(&rk.model);
        let (xn, delayed0) = step_delay(
            rk,
            k,
            j,
            &sys,
            x,
            &mut self.history,
            &self.stencil,
            tangents,
        );
        (xn, self.torque(rk.tau(k), delayed0, x[0]))
    }

    /// Samples of one delay on the grid: ⌈τd/h⌉, the reach of the stencil back from the newest
    /// sample (the history part of the delay system's state and of its separation norm).
    pub fn window(&self) -> usize {
        delay_window(self.tau_d, self.stencil.h)
    }
}

/// u = K · diff(β(τ − τd) − β(τ)) for τ ≥ start, 0 before (equation (10.1)).
#[inline(always)]
fn pyragas_torque(
    gain: f64,
    difference: Difference,
    start: f64,
    tau: f64,
    beta_delayed: f64,
    beta: f64,
) -> f64 {
    if tau >= start {
        gain * difference.apply(beta_delayed - beta)
    } else {
        0.0
    }
}

/// Samples of one delay τd on a grid of step h: ⌈τd/h⌉ (a delay within 1e-9 steps of a whole
/// number of steps counts as that number, as in [`DelayStencil::new`]).
pub fn delay_window(tau_d: f64, h: f64) -> usize {
    let d = tau_d / h;
    if (d - d.round()).abs() < 1e-9 {
        d.round() as usize
    } else {
        d.ceil() as usize
    }
}

/// A delay differential equation x' = F(τ, x, y(τ − τd)) in ℝᴺ whose delayed argument is the
/// scalar y = x₀, kept on the RK4 grid by a [`DelayHistory`] of samples (y, y'), with its
/// variational equation δx' = ∂F/∂x δx + ∂F/∂y_d δy_d. The pendulum under Pyragas control
/// ([`PyragasRhs`]) is one; the linear scalar equation x' = a x + b x(τ − τd) is another.
pub trait DelayRhs<const N: usize> {
    /// F at a stage with the delayed value y_d = y(τ − τd).
    fn deriv(&self, s: &Stage, x: [f64; N], yd: f64) -> [f64; N];
    /// F and the variational right-hand side at (x, y_d) for the tangent (δx, δy_d).
    fn deriv_tangent(
        &self,
        s: &Stage,
        x: [f64; N],
        yd: f64,
        dx: [f64; N],
        dyd: f64,
    ) -> ([f64; N], [f64; N]);
    /// F and the variational right-hand sides of K tangents at once (δx_i, δy_d,i) — what one
    /// stage of [`step_delay`] needs. The default takes them one by one from
    /// [`Self::deriv_tangent`]; a system overrides it to share the work the tangents have in
    /// common (the pendulum's sin β, cos β and ∂f/∂β).
    #[inline(always)]
    fn deriv_tangents<const K: usize>(
        &self,
        s: &Stage,
        x: [f64; N],
        yd: f64,
        dx: &[[f64; N]; K],
        dyd: &[f64; K],
    ) -> ([f64; N], [[f64; N]; K]) {
        let mut out = [[0.0; N]; K];
        for (o, (d, dd)) in out.iter_mut().zip(dx.iter().zip(dyd)) {
            *o = self.deriv_tangent(s, x, yd, *d, *dd).1;
        }
        (self.deriv(s, x, yd), out)
    }
    /// The history sample (y, y') of state x at time τ (y_d the delayed value at τ).
    fn sample(&self, tau: f64, x: [f64; N], yd: f64) -> [f64; 2];
    /// The tangent history sample (δy, δy') of the tangent δx (δy_d its delayed value at τ).
    fn sample_tangent(&self, tau: f64, x: [f64; N], yd: f64, dx: [f64; N], dyd: f64) -> [f64; 2];
}

/// The pendulum under Pyragas control as a delay equation: x = (β, v),
/// x' = (v, f(τ, β, v) + K diff(β(τ − τd) − β)) (equation (10.1), docs/model.md §5); the
/// history sample is (β, v), and the variational equation
/// δx' = (δv, (∂f/∂β − K') δβ − c δv + K' δβ(τ − τd)), K' = K when on (diff' = 1).
#[derive(Debug, Clone, Copy)]
pub struct PyragasRhs<'a> {
    pub model: &'a Model,
    pub gain: f64,
    pub difference: Difference,
    pub start: f64,
}

impl DelayRhs<2> for PyragasRhs<'_> {
    #[inline(always)]
    fn deriv(&self, s: &Stage, x: [f64; 2], yd: f64) -> [f64; 2] {
        let u = pyragas_torque(self.gain, self.difference, self.start, s.tau, yd, x[0]);
        [x[1], self.model.accel(s.drive, x[0], x[1]) + u]
    }

    #[inline(always)]
    fn deriv_tangent(
        &self,
        s: &Stage,
        x: [f64; 2],
        yd: f64,
        dx: [f64; 2],
        dyd: f64,
    ) -> ([f64; 2], [f64; 2]) {
        let m = self.model;
        let (sb, cb) = x[0].sin_cos();
        let on = s.tau >= self.start;
        let u = pyragas_torque(self.gain, self.difference, self.start, s.tau, yd, x[0]);
        let k = if on { self.gain } else { 0.0 };
        let jb = m.df_dbeta_sc(s.drive, sb, cb) - k;
        (
            [x[1], m.accel_sc(s.drive, sb, cb, x[1]) + u],
            [dx[1], jb * dx[0] - m.params.c * dx[1] + k * dyd],
        )
    }

    /// One sin β, cos β and one ∂f/∂β for the state and all K tangents.
    #[inline(always)]
    fn deriv_tangents<const K: usize>(
        &self,
        s: &Stage,
        x: [f64; 2],
        yd: f64,
        dx: &[[f64; 2]; K],
        dyd: &[f64; K],
    ) -> ([f64; 2], [[f64; 2]; K]) {
        let m = self.model;
        let (sb, cb) = x[0].sin_cos();
        let on = s.tau >= self.start;
        let u = pyragas_torque(self.gain, self.difference, self.start, s.tau, yd, x[0]);
        let k = if on { self.gain } else { 0.0 };
        let jb = m.df_dbeta_sc(s.drive, sb, cb) - k;
        let c = m.params.c;
        let mut out = [[0.0; 2]; K];
        for (o, (d, dd)) in out.iter_mut().zip(dx.iter().zip(dyd)) {
            *o = [d[1], jb * d[0] - c * d[1] + k * dd];
        }
        ([x[1], m.accel_sc(s.drive, sb, cb, x[1]) + u], out)
    }

    #[inline(always)]
    fn sample(&self, _tau: f64, x: [f64; 2], _yd: f64) -> [f64; 2] {
        x
    }

    #[inline(always)]
    fn sample_tangent(
        &self,
        _tau: f64,
        _x: [f64; 2],
        _yd: f64,
        dx: [f64; 2],
        _dyd: f64,
    ) -> [f64; 2] {
        dx
    }
}

/// A delay equation's right-hand side with the delayed values of one step's three stage times.
struct DelayStep<'a, S, const N: usize> {
    sys: &'a S,
    delayed: [f64; 3],
    dim: PhantomData<[f64; N]>,
}

impl<const N: usize, S: DelayRhs<N>> Rhs for DelayStep<'_, S, N> {
    type State = [f64; N];

    #[inline(always)]
    fn deriv(&self, s: &Stage, x: &[f64; N]) -> [f64; N] {
        self.sys.deriv(s, *x, self.delayed[s.index])
    }
}

/// A state with K tangent vectors, stepped together by the one RK4 stepper so that every
/// tangent follows the derivative of the very step the state takes.
#[derive(Debug, Clone, Copy)]
struct WithTangents<const N: usize, const K: usize> {
    x: [f64; N],
    dx: [[f64; N]; K],
}

impl<const N: usize, const K: usize> StateVector for WithTangents<N, K> {
    #[inline(always)]
    fn axpy(&self, a: f64, k: &Self) -> Self {
        WithTangents {
            x: self.x.axpy(a, &k.x),
            dx: std::array::from_fn(|i| self.dx[i].axpy(a, &k.dx[i])),
        }
    }

    #[inline(always)]
    fn rk4_combine(&self, s: f64, [k1, k2, k3, k4]: [&Self; 4]) -> Self {
        WithTangents {
            x: self.x.rk4_combine(s, [&k1.x, &k2.x, &k3.x, &k4.x]),
            dx: std::array::from_fn(|i| {
                self.dx[i].rk4_combine(s, [&k1.dx[i], &k2.dx[i], &k3.dx[i], &k4.dx[i]])
            }),
        }
    }
}

/// The variational equation of a delay step for K tangents: the delayed values of the state
/// and of each tangent at the three stage times.
struct DelayTangentStep<'a, S, const N: usize, const K: usize> {
    sys: &'a S,
    delayed: [f64; 3],
    /// Stage by stage, the K tangents' delayed values.
    delayed_tangent: [[f64; K]; 3],
    dim: PhantomData<[f64; N]>,
}

impl<const N: usize, const K: usize, S: DelayRhs<N>> Rhs for DelayTangentStep<'_, S, N, K> {
    type State = WithTangents<N, K>;

    #[inline(always)]
    fn deriv(&self, s: &Stage, y: &WithTangents<N, K>) -> WithTangents<N, K> {
        let (x, dx) = self.sys.deriv_tangents(
            s,
            y.x,
            self.delayed[s.index],
            &y.dx,
            &self.delayed_tangent[s.index],
        );
        WithTangents { x, dx }
    }
}

/// Tangents stepped with the state in one RK4 pass: at most this many share a pass (more are
/// taken in passes of this many, each repeating the same state step).
pub const TANGENTS_PER_PASS: usize = 4;

/// One RK4 step of the state with the K tangents of `tangents` (K = its length), recording
/// the tangents' new samples; returns the new state.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn step_tangent_pass<const N: usize, const K: usize, S: DelayRhs<N>>(
    rk: &Rk4,
    k: u64,
    j: u64,
    sys: &S,
    x: [f64; N],
    delayed: [f64; 3],
    stencil: &DelayStencil,
    tangents: &mut [DelayTangent<N>],
) -> [f64; N] {
    let mut delayed_tangent = [[0.0; K]; 3];
    for (i, t) in tangents.iter().enumerate() {
        let d = t.history.delayed_at_stages(j, stencil);
        for stage in 0..3 {
            delayed_tangent[stage][i] = d[stage];
        }
    }
    let rhs = DelayTangentStep {
        sys,
        delayed,
        delayed_tangent,
        dim: PhantomData,
    };
    let y0 = WithTangents {
        x,
        dx: std::array::from_fn(|i| tangents[i].dx),
    };
    let y = rk.step_with(k, y0, &rhs);
    let t1 = rk.tau(k) + rk.h;
    for (i, t) in tangents.iter_mut().enumerate() {
        t.dx = y.dx[i];
        let [a, b] = sys.sample_tangent(t1, y.x, delayed[2], y.dx[i], delayed_tangent[2][i]);
        t.history.push(j + 1, a, b);
    }
    y.x
}

/// A tangent vector of a delay system discretised on the RK4 grid: a function on the history
/// segment, its tangent state δx at the newest grid time and its samples (δy, δy') at the grid
/// times of one delay back (Farmer 1982), kept in a [`DelayHistory`] on the state's grid.
#[derive(Debug, Clone)]
pub struct DelayTangent<const N: usize> {
    pub dx: [f64; N],
    pub history: DelayHistory,
}

impl<const N: usize> DelayTangent<N> {
    /// The inner product of the history segment: δx · δx' plus the mean of the sample products
    /// over the `window` samples before the newest (the mean square over [τ − τd, τ) on the
    /// grid; the same norm as the two-trajectory separation).
    pub fn dot(&self, other: &Self, window: usize) -> f64 {
        let point: f64 = self.dx.iter().zip(&other.dx).map(|(a, b)| a * b).sum();
        point + self.history.window_dot(&other.history, window)
    }

    /// self ← self + a · other over the state and the samples the window reaches.
    pub fn add_scaled(&mut self, a: f64, other: &Self, window: usize) {
        for (x, y) in self.dx.iter_mut().zip(&other.dx) {
            *x += a * y;
        }
        self.history.window_add_scaled(a, &other.history, window);
    }

    /// self ← s · self over the state and the samples the window reaches.
    pub fn scale(&mut self, s: f64, window: usize) {
        for x in &mut self.dx {
            *x *= s;
        }
        self.history.window_scale(s, window);
    }
}

/// A tangent function of a delay system whose history (newest sample at index `j`) is full
/// for one delay: samples j − window … j − 1 from `fill`, δx from `fill`, and the newest sample
/// from δx as the system defines it (so that the tangent is a point of the same discretised
/// state space as the state).
#[allow(clippy::too_many_arguments)]
pub fn start_tangent<const N: usize, S: DelayRhs<N>>(
    sys: &S,
    tau: f64,
    x: [f64; N],
    history: &DelayHistory,
    stencil: &DelayStencil,
    j: u64,
    window: usize,
    mut fill: impl FnMut() -> f64,
) -> DelayTangent<N> {
    let mut th = history.blank_like();
    for back in (1..=window as u64).rev() {
        let (a, b) = (fill(), fill());
        th.push(j - back, a, b);
    }
    let dx = std::array::from_fn(|_| fill());
    let yd = history.delayed_at_stages(j, stencil)[0];
    let dyd = th.delayed_at_stages(j, stencil)[0];
    let [a, b] = sys.sample_tangent(tau, x, yd, dx, dyd);
    th.push(j, a, b);
    DelayTangent { dx, history: th }
}

/// One RK4 step of a delay system from grid step `k` (history index `j`, the newest sample)
/// with its tangent functions: the state by the one stepper with the delayed values at the
/// stage times from the precomputed Hermite stencil, each tangent by the variational equation
/// of the same step with its delayed values from the same stencil on its own samples (the
/// discretised linearised delay equation), the state and up to [`TANGENTS_PER_PASS`] tangents
/// in one pass of the stepper ([`DelayRhs::deriv_tangents`]). Records the new samples; returns
/// the new state and the delayed value at the step start.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn step_delay<const N: usize, S: DelayRhs<N>>(
    rk: &Rk4,
    k: u64,
    j: u64,
    sys: &S,
    x: [f64; N],
    history: &mut DelayHistory,
    stencil: &DelayStencil,
    tangents: &mut [DelayTangent<N>],
) -> ([f64; N], f64) {
    let delayed = history.delayed_at_stages(j, stencil);
    let mut xn = None;
    for pass in tangents.chunks_mut(TANGENTS_PER_PASS) {
        let y = match pass.len() {
            1 => step_tangent_pass::<N, 1, S>(rk, k, j, sys, x, delayed, stencil, pass),
            2 => step_tangent_pass::<N, 2, S>(rk, k, j, sys, x, delayed, stencil, pass),
            3 => step_tangent_pass::<N, 3, S>(rk, k, j, sys, x, delayed, stencil, pass),
            _ => step_tangent_pass::<N, TANGENTS_PER_PASS, S>(
                rk, k, j, sys, x, delayed, stencil, pass,
            ),
        };
        xn.get_or_insert(y);
    }
    let xn = xn.unwrap_or_else(|| {
        let step = DelayStep {
            sys,
            delayed,
            dim: PhantomData,
        };
        rk.step_with(k, x, &step)
    });
    let t1 = rk.tau(k) + rk.h;
    let [a, b] = sys.sample(t1, xn, delayed[2]);
    history.push(j + 1, a, b);
    (xn, delayed[0])
}

/// The refusal of a delay-system operation on a run under another scheme.
fn not_delayed(scheme: super::SchemeKind) -> Error {
    Error::Input(format!(
        "control.scheme: the delay system's tangent functions need delayed feedback, not {}",
        scheme.name()
    ))
}

/// The delay-controlled run as a discretised delay system: its state is (β, v) plus the
/// history of one delay on the RK4 grid, and its tangent vectors are [`DelayTangent`]s.
impl super::ControlledTrajectory {
    /// The delayed law of this run, or a one-line refusal naming the scheme.
    fn delayed(&self) -> Result<&DelayedFeedback> {
        match &self.law {
            super::Law::Delayed(d) => Ok(d),
            _ => Err(not_delayed(self.spec.scheme)),
        }
    }

    /// Samples of one delay on the grid (the history part of the state).
    pub fn delay_window(&self) -> Result<usize> {
        Ok(self.delayed()?.window())
    }

    /// Steps since the delay history began (the index of its newest sample).
    pub fn delay_history_index(&self) -> u64 {
        self.run.k - self.k_law
    }

    /// A tangent function at the current state, its values drawn from `fill`
    /// ([`start_tangent`]); the history must hold one delay (see [`Self::delay_history_index`]).
    pub fn start_delay_tangent(&self, fill: impl FnMut() -> f64) -> Result<DelayTangent<2>> {
        let d = self.delayed()?;
        let j = self.delay_history_index();
        let window = d.window();
        if j <= window as u64 {
            return Err(Error::Input(format!(
                "the delay history holds {j} steps, the tangent functions need more than one                  delay ({window} steps)"
            )));
        }
        Ok(start_tangent(
            &d.rhs(&self.rk.model),
            self.tau(),
            self.run.x,
            &d.history,
            &d.stencil,
            j,
            window,
            fill,
        ))
    }

    /// One grid step with the tangent functions advanced by the linearised delay equation of
    /// the same step ([`step_delay`]); the state, the history and the effort advance as
    /// [`Self::advance`] advances them.
    pub fn step_delay_tangents(&mut self, tangents: &mut [DelayTangent<2>]) -> Result<()> {
        let (rk, run) = (&self.rk, &mut self.run);
        let super::Law::Delayed(d) = &mut self.law else {
            return Err(not_delayed(self.spec.scheme));
        };
        let t = rk.tau(run.k);
        let (xn, u0) = d.step_with_tangents(rk, run.k, run.k - self.k_law, run.x, tangents);
        run.accept(rk, xn, u0, t >= d.start)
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
