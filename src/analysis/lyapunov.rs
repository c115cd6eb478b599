//! Lyapunov exponents (docs/model.md §4): the full spectrum (λ1, λ2) by Benettin's method — the
//! variational equation integrated with the state and re-orthonormalised by QR once per section
//! period (Benettin, Galgani, Giorgilli & Strelcyn 1980) — and the largest exponent from two
//! nearby trajectories with renormalisation (Wolf, Swift, Swinney & Vastano 1985), in natural-log
//! units per unit τ. Kaplan–Yorke dimensions of the flow and of the section map.

use nalgebra::Matrix2;

use crate::analysis::poincare::dopri_advance;
use crate::control::ControlledTrajectory;
use crate::error::{Error, Result};
use crate::integrate::{check_finite, dopri5, tangent_rhs, DopriOptions, Rk4, Trajectory};
use crate::model::Model;

/// A converging estimate: the current values, their error bars and the running history.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LyapunovEstimate {
    /// (λ1, λ2) per unit τ (for the two-trajectory method λ2 is NaN).
    pub exponents: [f64; 2],
    /// Error bar of each exponent: the largest deviation of the running value from the final one
    /// over the last quarter of the run.
    pub error: [f64; 2],
    /// Section periods over which the exponents were averaged.
    pub periods: usize,
}

impl LyapunovEstimate {
    /// Kaplan–Yorke dimension of the flow with exponents (λ1, 0, λ2): 2 + λ1/|λ2| when λ1 ≥ 0,
    /// 1 for a limit cycle (λ1 < 0).
    pub fn kaplan_yorke_flow(&self) -> f64 {
        kaplan_yorke_flow(self.exponents)
    }

    /// Kaplan–Yorke dimension of the section map: 1 + λ1/|λ2| when λ1 ≥ 0, 0 otherwise.
    pub fn kaplan_yorke_map(&self) -> f64 {
        kaplan_yorke_map(self.exponents)
    }

    /// The error bars ([`error_bar`]), or why the run is too short to have them: fewer than
    /// [`MIN_ERROR_BAR_PERIODS`] periods leave fewer than four running values in the last
    /// quarter, and a deviation from so few is no error bar.
    pub fn checked_error(&self) -> std::result::Result<[f64; 2], String> {
        if self.periods < MIN_ERROR_BAR_PERIODS {
            return Err(format!(
                "run too short for an error bar: {} periods, need ≥ {MIN_ERROR_BAR_PERIODS}",
                self.periods
            ));
        }
        Ok(self.error)
    }
}

/// The fewest averaged periods an error bar is given for: the last quarter of the run must
/// hold at least four running values (docs/model.md §4, "Classification").
pub const MIN_ERROR_BAR_PERIODS: usize = 16;

/// Refuse a Lyapunov run that averages nothing: `periods` = 0 leaves no exponent to report.
pub fn require_periods(periods: usize) -> Result<()> {
    if periods == 0 {
        return Err(Error::Input(
            "--periods must be at least 1 to average Lyapunov exponents, got 0".into(),
        ));
    }
    Ok(())
}

/// D_KY of the flow (λ1, 0, λ2) (docs/model.md §4); NaN when an exponent is not finite.
pub fn kaplan_yorke_flow(l: [f64; 2]) -> f64 {
    if !(l[0].is_finite() && l[1].is_finite()) {
        f64::NAN
    } else if l[0] >= 0.0 {
        2.0 + l[0] / l[1].abs()
    } else {
        1.0
    }
}

/// D_KY of the section map (λ1, λ2) (docs/model.md §4); NaN when an exponent is not finite.
pub fn kaplan_yorke_map(l: [f64; 2]) -> f64 {
    if !(l[0].is_finite() && l[1].is_finite()) {
        f64::NAN
    } else if l[0] >= 0.0 {
        1.0 + l[0] / l[1].abs()
    } else {
        0.0
    }
}

/// The running history of an estimate, with the error bar rule shared by both methods.
#[derive(Debug, Clone, Default)]
pub struct RunningMean {
    /// Running value after each period.
    pub running: Vec<[f64; 2]>,
}

impl RunningMean {
    /// The error bar of each exponent ([`error_bar`]).
    pub fn error(&self) -> [f64; 2] {
        error_bar(&self.running)
    }
}

/// The error bar of a running estimate: for each exponent the largest deviation of the running
/// value from the final one over the last quarter of the run (NaN before the first value).
pub fn error_bar(running: &[[f64; 2]]) -> [f64; 2] {
    let n = running.len();
    let Some(last) = running.last() else {
        return [f64::NAN; 2];
    };
    let from = n - (n / 4).max(1);
    let mut e = [0.0f64; 2];
    for r in &running[from..] {
        for i in 0..2 {
            e[i] = e[i].max((r[i] - last[i]).abs());
        }
    }
    e
}

/// A converging estimate of k exponents: the current values, their error bars (the engine's
/// rule, [`error_bar`]) and the periods averaged.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SpectrumEstimate {
    /// λ1 ≥ λ2 ≥ … per unit τ.
    pub exponents: Vec<f64>,
    /// Error bar of each exponent.
    pub error: Vec<f64>,
    pub periods: usize,
}

impl SpectrumEstimate {
    /// The error bars, or why the run is too short to have them (as
    /// [`LyapunovEstimate::checked_error`]).
    pub fn checked_error(&self) -> std::result::Result<&[f64], String> {
        if self.periods < MIN_ERROR_BAR_PERIODS {
            return Err(format!(
                "run too short for an error bar: {} periods, need ≥ {MIN_ERROR_BAR_PERIODS}",
                self.periods
            ));
        }
        Ok(&self.error)
    }

    /// λ1 + … + λk.
    pub fn sum(&self) -> f64 {
        self.exponents.iter().sum()
    }

    /// The Kaplan–Yorke dimension of the section map from these exponents,
    /// D = j + (λ1 + … + λj)/|λ_{j+1}| with j the largest index whose partial sum is ≥ 0
    /// (0 when λ1 < 0); or why there is none: every partial sum of the k exponents is ≥ 0, so
    /// more exponents are needed.
    pub fn kaplan_yorke_map(&self) -> std::result::Result<f64, String> {
        kaplan_yorke(&self.exponents)
    }

    /// The Kaplan–Yorke dimension of the flow: the section map's plus the time direction
    /// (docs/model.md §4), 1 for a limit cycle.
    pub fn kaplan_yorke_flow(&self) -> std::result::Result<f64, String> {
        kaplan_yorke(&self.exponents).map(|d| d + 1.0)
    }
}

/// D_KY of the exponents λ1 ≥ λ2 ≥ … (Kaplan & Yorke 1979), or why there is none.
pub fn kaplan_yorke(l: &[f64]) -> std::result::Result<f64, String> {
    if l.iter().any(|x| !x.is_finite()) {
        return Err("an exponent is not finite".into());
    }
    let mut partial = 0.0;
    for (j, &x) in l.iter().enumerate() {
        if partial + x < 0.0 {
            return Ok(j as f64 + partial / x.abs());
        }
        partial += x;
    }
    Err(format!(
        "the sum of all {} exponents is ≥ 0: more exponents are needed (raise --exponents)",
        l.len()
    ))
}

/// Modified Gram–Schmidt of `vs` in the inner product `dot`: the vectors become orthonormal
/// in order, and the norms r_ii (the diagonal of R in W = QR) are written to `norms`.
pub fn gram_schmidt<V>(
    vs: &mut [V],
    norms: &mut [f64],
    dot: impl Fn(&V, &V) -> f64,
    add_scaled: impl Fn(&mut V, f64, &V),
    scale: impl Fn(&mut V, f64),
) {
    for (i, norm) in norms.iter_mut().enumerate().take(vs.len()) {
        let (done, rest) = vs.split_at_mut(i);
        let v = &mut rest[0];
        for q in done.iter() {
            let r = dot(v, q);
            add_scaled(v, -r, q);
        }
        let n = dot(v, v).sqrt();
        if n > 0.0 && n.is_finite() {
            scale(v, 1.0 / n);
        }
        *norm = n;
    }
}

/// A tangent frame that Benettin's method advances and re-orthonormalises: k tangent vectors
/// of the state space the flow lives on, with that space's inner product. The 2×2 frame of
/// (δβ, δv) (columns), the 3×3 of the adaptive law's (δβ, δv, δμ) and the k functions on a
/// delay system's history segment are frames.
pub trait Frame {
    /// The number of vectors (of exponents).
    fn count(&self) -> usize;
    /// QR in the frame's inner product: the vectors become orthonormal in order and the
    /// diagonal of R (the norms r_ii) is written to `r` (length [`Self::count`]).
    fn orthonormalise(&mut self, r: &mut [f64]);
    /// Refuse the running sums of ln r_ii at the end of a period at time `tau` when the frame
    /// needs them finite (default: accept; a non-finite exponent is reported as such).
    fn check_sums(&self, _log_sums: &[f64], _tau: f64) -> Result<()> {
        Ok(())
    }
    /// For a frame whose inner product weights more than the state (the delay system's
    /// history segment): the Gram–Schmidt norms of the leading vectors' state parts, in which
    /// the growth is measured at the two ends of the accumulation (see [`Benettin`]); `None`
    /// (the default) when the frame's norm is the state's own.
    fn state_norms(&self) -> Option<Vec<f64>> {
        None
    }
}

/// The (δβ, δv) frame: two columns, QR by nalgebra.
impl Frame for [[f64; 2]; 2] {
    fn count(&self) -> usize {
        2
    }

    #[inline]
    fn orthonormalise(&mut self, r: &mut [f64]) {
        let (q, d) = qr(*self);
        *self = q;
        r[..2].copy_from_slice(&d);
    }
}

/// A flow stepped on the RK4 grid together with a tangent frame `W`: what Benettin's method
/// ([`Benettin`]) needs. Every [`TangentFlow`] is one with the 2×2 frame; the delay system
/// (with its history functions) and the adaptive law (with its 3×3 frame) are others
/// ([`crate::analysis::delay_lyapunov`]).
pub trait FrameFlow<W: Frame> {
    /// The section point the method hands back after each period.
    type Point: Copy;
    /// The stepper (its period and steps per period set the sampling).
    fn stepper(&self) -> &Rk4;
    /// Current time τ.
    fn tau(&self) -> f64;
    /// Current state.
    fn point(&self) -> Self::Point;
    /// One grid step of the state with the frame; returns the divergence of the flow at the
    /// start of the step (the trace of the Jacobian, NaN where the flow has none pointwise).
    fn step_frame(&mut self, frame: &mut W) -> Result<f64>;
    /// Check the state after a period (once a period, not per step).
    fn check_point(&self) -> Result<()>;
}

/// A flow whose 2×2 tangent frame is stepped together with its state on the RK4 grid. The
/// uncontrolled [`Trajectory`] and a [`ControlledTrajectory`] under a stateless law are such
/// flows.
pub trait TangentFlow {
    /// The stepper (its period and steps per period set the sampling).
    fn stepper(&self) -> &Rk4;
    /// Current time τ and state (β unwrapped, v).
    fn tau(&self) -> f64;
    fn state(&self) -> [f64; 2];
    /// One grid step of the state with the frame `w` (columns): the new frame and the
    /// divergence of the flow (trace of the Jacobian) at the start of the step.
    fn step_tangent(&mut self, w: [[f64; 2]; 2]) -> Result<([[f64; 2]; 2], f64)>;
}

impl<T: TangentFlow> FrameFlow<[[f64; 2]; 2]> for T {
    type Point = [f64; 2];

    fn stepper(&self) -> &Rk4 {
        TangentFlow::stepper(self)
    }

    fn tau(&self) -> f64 {
        TangentFlow::tau(self)
    }

    fn point(&self) -> [f64; 2] {
        self.state()
    }

    #[inline(always)]
    fn step_frame(&mut self, frame: &mut [[f64; 2]; 2]) -> Result<f64> {
        let (w, div) = self.step_tangent(*frame)?;
        *frame = w;
        Ok(div)
    }

    fn check_point(&self) -> Result<()> {
        TangentFlow::stepper(self).check_state(TangentFlow::tau(self), self.state())
    }
}

impl TangentFlow for Trajectory {
    fn stepper(&self) -> &Rk4 {
        &self.rk
    }

    fn tau(&self) -> f64 {
        Trajectory::tau(self)
    }

    fn state(&self) -> [f64; 2] {
        self.x
    }

    /// The uncontrolled flow: divergence −c everywhere. Divergence of the state is checked
    /// once per period by [`Benettin`], not per step.
    #[inline(always)]
    fn step_tangent(&mut self, w: [[f64; 2]; 2]) -> Result<([[f64; 2]; 2], f64)> {
        let (x, w) = self.rk.step_tangent(self.k, self.x, w);
        self.k += 1;
        self.x = x;
        Ok((w, -self.rk.model.params.c))
    }
}

impl TangentFlow for ControlledTrajectory {
    fn stepper(&self) -> &Rk4 {
        &self.rk
    }

    fn tau(&self) -> f64 {
        ControlledTrajectory::tau(self)
    }

    fn state(&self) -> [f64; 2] {
        ControlledTrajectory::state(self)
    }

    fn step_tangent(&mut self, w: [[f64; 2]; 2]) -> Result<([[f64; 2]; 2], f64)> {
        ControlledTrajectory::step_tangent(self, w)?.ok_or_else(|| {
            Error::Input(format!(
                "control.scheme: Benettin's method needs a stateless law (torque, periodic, \
                 sliding), not {}",
                self.spec().scheme.name()
            ))
        })
    }
}

/// Benettin's method (Benettin, Galgani, Giorgilli & Strelcyn 1980; docs/model.md §4): a
/// tangent frame integrated with the state and re-orthonormalised by QR every `reorth` steps
/// (and at the end of every section period), λi the mean growth rate of r_ii. The one
/// implementation: the 2×2 frame with and without control, the adaptive law's 3×3 frame and
/// the k functions on a delay system's history (the frame `W` says which, [`Frame`]). Read the
/// running estimate at any time (the dashboard plots it while it converges).
///
/// The sum of ln r_ii telescopes to the growth of the frame's volume measured in the frame's
/// norm at the two ends of the accumulation. When that norm weights more than the state (the
/// history segment of a delay system, [`Frame::state_norms`]) the ends add a boundary term
/// ln(‖·‖_segment/‖·‖_state), O(1)/(periods·T), which does not vanish with any finite run
/// (with K = 0 it made λ1 + λ2 + c ≈ ±1e-4 after 2000 periods). The leading exponents are
/// therefore measured in the state norm at both ends: the running value of λi adds
/// ln ρi(now) − ln ρi(start), ρi the Gram–Schmidt norms of the orthonormal frame's state parts
/// — a change of norm at the ends only, which leaves the limit unchanged and makes the sum of
/// the leading N exponents the growth of the state's N-volume (−c to the RK4 determinant's
/// error with K = 0). An end where a state part is nearly degenerate (ρi below
/// [`MIN_STATE_SHARE`]) keeps the segment norm for that period.
#[derive(Debug, Clone)]
pub struct Benettin<F = Trajectory, W = [[f64; 2]; 2]> {
    pub traj: F,
    /// The tangent frame (orthonormal after each QR).
    frame: W,
    /// ln r_ii summed since the last [`Self::clear`].
    log_sums: Vec<f64>,
    /// Product of |r_ii| since the last logarithm (one ln per 16 QRs).
    prod: Vec<f64>,
    /// The last QR's r_ii.
    r: Vec<f64>,
    qrs: u64,
    /// Steps between QRs: a section period without control; 1 step with a law whose
    /// boundary layer contracts fast (λ2 ≈ −(F + η)/Φ), where the columns would become parallel
    /// to round-off within a period.
    reorth: usize,
    divergence_sum: f64,
    steps: u64,
    /// Running (λ1, λ2) after each period (λ2 NaN for a frame of one vector).
    pub history: RunningMean,
    /// Running (λ3, λ4), (λ5, λ6), … after each period (λ NaN past k; empty for k ≤ 2).
    more: Vec<RunningMean>,
    /// The state-part norms ρi of the frame when the accumulation began (frames with
    /// [`Frame::state_norms`] only).
    start_norms: Option<Vec<f64>>,
}

/// The smallest state-part norm ρi (of an orthonormal frame vector) at which the ends of the
/// accumulation are measured in the state norm ([`Benettin`]).
pub const MIN_STATE_SHARE: f64 = 0.05;

impl Benettin<Trajectory> {
    /// The uncontrolled flow from the trajectory's current state, one QR per section period.
    pub fn new(traj: Trajectory) -> Self {
        let n = traj.rk.steps_per_period;
        Benettin::with_reorth(traj, n)
    }
}

impl<F: FrameFlow<[[f64; 2]; 2]>> Benettin<F> {
    /// Start from the flow's current state with the identity frame, a QR every `reorth` steps.
    pub fn with_reorth(traj: F, reorth: usize) -> Self {
        Benettin::with_frame(traj, [[1.0, 0.0], [0.0, 1.0]], reorth)
    }

    /// The current estimate of (λ1, λ2).
    pub fn estimate(&self) -> LyapunovEstimate {
        LyapunovEstimate {
            exponents: self
                .history
                .running
                .last()
                .copied()
                .unwrap_or([f64::NAN; 2]),
            error: self.history.error(),
            periods: self.history.running.len(),
        }
    }
}

impl<W: Frame, F: FrameFlow<W>> Benettin<F, W> {
    /// Start from the flow's current state with the frame `frame` (orthonormal), a QR every
    /// `reorth` steps and at the end of every section period.
    pub fn with_frame(traj: F, frame: W, reorth: usize) -> Self {
        let k = frame.count();
        Benettin {
            traj,
            frame,
            log_sums: vec![0.0; k],
            prod: vec![1.0; k],
            r: vec![0.0; k],
            qrs: 0,
            reorth: reorth.max(1),
            divergence_sum: 0.0,
            steps: 0,
            history: RunningMean::default(),
            more: vec![RunningMean::default(); k.saturating_sub(2).div_ceil(2)],
            start_norms: None,
        }
        .with_start_norms()
    }

    fn with_start_norms(mut self) -> Self {
        self.start_norms = self.frame.state_norms();
        self
    }

    /// The end correction ln ρi(now) − ln ρi(start) of exponent i (0 past the leading ones, or
    /// where an end is nearly degenerate).
    fn end_corrections(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.log_sums.len()];
        if let (Some(start), Some(now)) = (&self.start_norms, self.frame.state_norms()) {
            let ok = |r: f64| r >= MIN_STATE_SHARE && r.is_finite();
            if start.iter().chain(&now).all(|&r| ok(r)) {
                for ((o, a), b) in out.iter_mut().zip(start).zip(&now) {
                    *o = b.ln() - a.ln();
                }
            }
        }
        out
    }

    /// Forget the accumulated sums (e.g. after a parameter change, or after the frame's
    /// alignment), keeping state and frame.
    pub fn clear(&mut self) {
        self.log_sums.iter_mut().for_each(|s| *s = 0.0);
        self.prod.iter_mut().for_each(|p| *p = 1.0);
        self.divergence_sum = 0.0;
        self.steps = 0;
        self.history.running.clear();
        self.more.iter_mut().for_each(|m| m.running.clear());
        self.start_norms = self.frame.state_norms();
    }

    /// The tangent frame.
    pub fn frame(&self) -> &W {
        &self.frame
    }

    /// Integrate one section period with the tangent frame, re-orthonormalising on the way,
    /// and return the section point.
    pub fn advance_period(&mut self) -> Result<F::Point> {
        self.advance_period_sampled(None, |_, _| {})
    }

    /// [`Self::advance_period`], handing (τ, state) to `sample` every `stride` steps when a
    /// stride is given.
    pub fn advance_period_sampled(
        &mut self,
        stride: Option<usize>,
        mut sample: impl FnMut(f64, F::Point),
    ) -> Result<F::Point> {
        let rk = self.traj.stepper();
        let (n, period) = (rk.steps_per_period, rk.period);
        let stride = stride.map_or(usize::MAX, |s| s.max(1));
        for j in 0..n {
            self.divergence_sum += self.traj.step_frame(&mut self.frame)?;
            self.steps += 1;
            let last = j + 1 == n;
            if (j + 1).is_multiple_of(self.reorth) || last {
                self.frame.orthonormalise(&mut self.r);
                for (p, r) in self.prod.iter_mut().zip(&self.r) {
                    *p *= r.abs();
                }
                self.qrs += 1;
                if self.qrs.is_multiple_of(16) || last {
                    for (s, p) in self.log_sums.iter_mut().zip(&mut self.prod) {
                        // a norm at the round-off floor counts as the smallest positive one
                        *s += if p.is_nan() {
                            f64::NAN
                        } else {
                            p.max(f64::MIN_POSITIVE).ln()
                        };
                        *p = 1.0;
                    }
                }
            }
            if (j + 1).is_multiple_of(stride) {
                sample(self.traj.tau(), self.traj.point());
            }
        }
        self.traj.check_point()?;
        self.frame.check_sums(&self.log_sums, self.traj.tau())?;
        let t = (self.history.running.len() + 1) as f64 * period;
        let ends = self.end_corrections();
        let value = |i: usize| self.log_sums.get(i).map_or(f64::NAN, |s| (s + ends[i]) / t);
        self.history.running.push([value(0), value(1)]);
        let more: Vec<[f64; 2]> = (0..self.more.len())
            .map(|p| [value(2 * p + 2), value(2 * p + 3)])
            .collect();
        for (m, v) in self.more.iter_mut().zip(more) {
            m.running.push(v);
        }
        Ok(self.traj.point())
    }

    /// The current estimate of all k exponents.
    pub fn spectrum(&self) -> SpectrumEstimate {
        let k = self.log_sums.len();
        let pairs = std::iter::once(&self.history).chain(&self.more);
        let (mut exponents, mut error) = (Vec::with_capacity(k), Vec::with_capacity(k));
        for p in pairs {
            exponents.extend(p.running.last().copied().unwrap_or([f64::NAN; 2]));
            error.extend(p.error());
        }
        exponents.truncate(k);
        error.truncate(k);
        SpectrumEstimate {
            exponents,
            error,
            periods: self.history.running.len(),
        }
    }

    /// The mean divergence of the flow over the accumulated steps, what the sum of all the
    /// state's exponents must equal: −c without control, −c + ⟨∂u/∂v⟩ with a law (None
    /// before the first step, and for a flow without a pointwise divergence).
    pub fn mean_divergence(&self) -> Option<f64> {
        let d = self.divergence_sum / self.steps as f64;
        (self.steps > 0 && !d.is_nan()).then_some(d)
    }
}

/// QR of a 2×2 matrix by nalgebra: (Q columns, the diagonal of R).
fn qr(w: [[f64; 2]; 2]) -> ([[f64; 2]; 2], [f64; 2]) {
    let m = Matrix2::new(w[0][0], w[0][1], w[1][0], w[1][1]);
    let qr = m.qr();
    let (q, r) = (qr.q(), qr.r());
    (
        [[q[(0, 0)], q[(0, 1)]], [q[(1, 0)], q[(1, 1)]]],
        [r[(0, 0)], r[(1, 1)]],
    )
}

/// The full spectrum by Benettin on RK4: `transient` periods discarded, then `periods` averaged.
/// Returns the estimate and the section points of the averaged periods.
pub fn lyapunov_spectrum(
    rk: Rk4,
    x0: [f64; 2],
    transient: usize,
    periods: usize,
) -> Result<(LyapunovEstimate, Vec<[f64; 2]>)> {
    require_periods(periods)?;
    let mut traj = Trajectory::new(rk, x0);
    traj.skip_periods(transient)?;
    let mut b = Benettin::new(traj);
    let pts = (0..periods)
        .map(|_| b.advance_period())
        .collect::<Result<Vec<_>>>()?;
    Ok((b.estimate(), pts))
}

/// The full spectrum by Benettin with the adaptive reference integrator (state + tangent,
/// integrated to each section time exactly), with the section points of the averaged periods.
pub fn lyapunov_spectrum_dopri(
    model: &Model,
    x0: [f64; 2],
    tau0: f64,
    period: f64,
    transient: usize,
    periods: usize,
    opts: &DopriOptions,
) -> Result<(LyapunovEstimate, Vec<[f64; 2]>)> {
    require_periods(periods)?;
    let xs = dopri_advance(model, x0, tau0, period, transient, opts)?;
    let rhs = tangent_rhs(model);
    let mut w = [[1.0, 0.0], [0.0, 1.0]];
    let mut y = xs;
    let mut sums = [0.0; 2];
    let mut hist = RunningMean::default();
    let mut pts = Vec::with_capacity(periods);
    for k in 0..periods {
        let t0 = tau0 + (transient + k) as f64 * period;
        let z = [y[0], y[1], w[0][0], w[0][1], w[1][0], w[1][1]];
        let z = dopri5(&rhs, t0, z, t0 + period, opts, |_| {})?;
        y = [z[0], z[1]];
        check_finite(t0 + period, y)?;
        pts.push(y);
        let (q, r) = qr([[z[2], z[3]], [z[4], z[5]]]);
        w = q;
        sums[0] += r[0].abs().ln();
        sums[1] += r[1].abs().ln();
        let t = (k + 1) as f64 * period;
        hist.running.push([sums[0] / t, sums[1] / t]);
    }
    let est = LyapunovEstimate {
        exponents: hist.running.last().copied().unwrap_or([f64::NAN; 2]),
        error: hist.error(),
        periods,
    };
    Ok((est, pts))
}

/// The largest exponent from two trajectories `d0` apart, renormalised every section period
/// (Wolf's method in natural-log units; the paper's (7.1) is the same in bits).
#[derive(Debug, Clone)]
pub struct TwoTrajectory {
    pub fiducial: Trajectory,
    pub other: Trajectory,
    pub d0: f64,
    log_sum: f64,
    /// Whole turns taken out of both trajectories' β (so that their difference keeps full
    /// precision on rotating orbits, where β grows without bound).
    beta_offset: f64,
    pub history: RunningMean,
}

impl TwoTrajectory {
    /// Start with the second trajectory displaced by `d0` along (1, 1)/√2.
    pub fn new(traj: Trajectory, d0: f64) -> Self {
        let mut other = traj.clone();
        let s = d0 / std::f64::consts::SQRT_2;
        other.x = [traj.x[0] + s, traj.x[1] + s];
        TwoTrajectory {
            fiducial: traj,
            other,
            d0,
            log_sum: 0.0,
            beta_offset: 0.0,
            history: RunningMean::default(),
        }
    }

    /// Advance both one section period, accumulate ln(d/d0), renormalise the separation.
    /// Returns the fiducial section point with β unwrapped.
    pub fn advance_period(&mut self) -> Result<[f64; 2]> {
        let a = self.fiducial.advance_period()?;
        let b = self.other.advance_period()?;
        let (db, dv) = (b[0] - a[0], b[1] - a[1]);
        let d = db.hypot(dv).max(1e-300);
        self.log_sum += (d / self.d0).ln();
        let s = self.d0 / d;
        self.other.x = [a[0] + db * s, a[1] + dv * s];
        let t = (self.history.running.len() + 1) as f64 * self.fiducial.rk.period;
        self.history.running.push([self.log_sum / t, f64::NAN]);
        // f is 2π-periodic in β: move both trajectories back by whole turns
        let shift = std::f64::consts::TAU * (a[0] / std::f64::consts::TAU).round();
        self.fiducial.x[0] -= shift;
        self.other.x[0] -= shift;
        let point = [a[0] + self.beta_offset, a[1]];
        self.beta_offset += shift;
        Ok(point)
    }

    /// The current estimate of λ1 (λ2 is NaN).
    pub fn estimate(&self) -> LyapunovEstimate {
        let e = self.history.error();
        LyapunovEstimate {
            exponents: self
                .history
                .running
                .last()
                .copied()
                .unwrap_or([f64::NAN; 2]),
            error: [e[0], f64::NAN],
            periods: self.history.running.len(),
        }
    }
}

/// λ1 by two nearby trajectories (d0 = 1e-8) after a transient.
pub fn largest_lyapunov_two_trajectory(
    rk: Rk4,
    x0: [f64; 2],
    transient: usize,
    periods: usize,
) -> Result<LyapunovEstimate> {
    require_periods(periods)?;
    let mut traj = Trajectory::new(rk, x0);
    traj.skip_periods(transient)?;
    let mut t = TwoTrajectory::new(traj, 1e-8);
    for _ in 0..periods {
        t.advance_period()?;
    }
    Ok(t.estimate())
}
