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

/// A flow whose tangent frame is stepped together with its state on the RK4 grid: what
/// Benettin's method needs. The uncontrolled [`Trajectory`] and a [`ControlledTrajectory`]
/// under a stateless law are such flows.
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

/// Benettin's method (Benettin, Galgani, Giorgilli & Strelcyn 1980; docs/model.md §4): the
/// tangent frame integrated with the state and re-orthonormalised by QR every `reorth` steps,
/// λi the mean growth rate of diag(R). The one implementation, with and without control; read
/// the running estimate at any time (the dashboard plots it while it converges).
#[derive(Debug, Clone)]
pub struct Benettin<F = Trajectory> {
    pub traj: F,
    /// Orthonormal tangent frame (columns).
    w: [[f64; 2]; 2],
    log_sums: [f64; 2],
    /// Product of |r_ii| since the last logarithm (one ln per 16 QRs).
    prod: [f64; 2],
    qrs: u64,
    /// Steps between QRs: a section period without control; 1 step with a law whose
    /// boundary layer contracts fast (λ2 ≈ −(F + η)/Φ), where the columns would become parallel
    /// to round-off within a period.
    reorth: usize,
    divergence_sum: f64,
    steps: u64,
    pub history: RunningMean,
}

impl Benettin<Trajectory> {
    /// The uncontrolled flow from the trajectory's current state, one QR per section period.
    pub fn new(traj: Trajectory) -> Self {
        let n = traj.rk.steps_per_period;
        Benettin::with_reorth(traj, n)
    }
}

impl<F: TangentFlow> Benettin<F> {
    /// Start from the flow's current state with the identity frame, a QR every `reorth` steps.
    pub fn with_reorth(traj: F, reorth: usize) -> Self {
        Benettin {
            traj,
            w: [[1.0, 0.0], [0.0, 1.0]],
            log_sums: [0.0; 2],
            prod: [1.0; 2],
            qrs: 0,
            reorth: reorth.max(1),
            divergence_sum: 0.0,
            steps: 0,
            history: RunningMean::default(),
        }
    }

    /// Forget the accumulated sums (e.g. after a parameter change), keeping state and frame.
    pub fn clear(&mut self) {
        self.log_sums = [0.0; 2];
        self.prod = [1.0; 2];
        self.divergence_sum = 0.0;
        self.steps = 0;
        self.history.running.clear();
    }

    /// Integrate one section period with the tangent frame, re-orthonormalising on the way,
    /// and return the section point.
    pub fn advance_period(&mut self) -> Result<[f64; 2]> {
        self.advance_period_sampled(None, |_, _| {})
    }

    /// [`Self::advance_period`], handing (τ, state) to `sample` every `stride` steps when a
    /// stride is given.
    pub fn advance_period_sampled(
        &mut self,
        stride: Option<usize>,
        mut sample: impl FnMut(f64, [f64; 2]),
    ) -> Result<[f64; 2]> {
        let rk = self.traj.stepper();
        let (n, period) = (rk.steps_per_period, rk.period);
        let stride = stride.map_or(usize::MAX, |s| s.max(1));
        for j in 0..n {
            let (w, div) = self.traj.step_tangent(self.w)?;
            self.w = w;
            self.divergence_sum += div;
            self.steps += 1;
            let last = j + 1 == n;
            if (j + 1).is_multiple_of(self.reorth) || last {
                let (q, r) = qr(self.w);
                self.w = q;
                self.prod[0] *= r[0].abs();
                self.prod[1] *= r[1].abs();
                self.qrs += 1;
                if self.qrs.is_multiple_of(16) || last {
                    self.log_sums[0] += self.prod[0].ln();
                    self.log_sums[1] += self.prod[1].ln();
                    self.prod = [1.0; 2];
                }
            }
            if (j + 1).is_multiple_of(stride) {
                sample(self.traj.tau(), self.traj.state());
            }
        }
        let x = self.traj.state();
        self.traj.stepper().check_state(self.traj.tau(), x)?;
        let t = (self.history.running.len() + 1) as f64 * period;
        self.history
            .running
            .push([self.log_sums[0] / t, self.log_sums[1] / t]);
        Ok(x)
    }

    /// The current estimate.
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

    /// The mean divergence of the flow over the accumulated steps, what λ1 + λ2 must equal:
    /// −c without control, −c + ⟨∂u/∂v⟩ with a law (None before the first step).
    pub fn mean_divergence(&self) -> Option<f64> {
        (self.steps > 0).then(|| self.divergence_sum / self.steps as f64)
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
