//! The k largest Lyapunov exponents of a delay system and of the adaptive law's (β, v, μ)
//! (docs/model.md §4–5, docs/control.md "Exponents of the delay system").
//!
//! A delay equation x' = F(τ, x, y(τ − τd)) has the history segment of one delay as its state.
//! On the RK4 grid that segment is the state x at the newest grid time plus the samples (y, y')
//! at the ⌈τd/h⌉ grid times before it — the discretised state the stepper actually advances,
//! of dimension N + 2⌈τd/h⌉. Benettin's method runs on it as on an ordinary map (Farmer 1982,
//! "Chaotic attractors of an infinite-dimensional dynamical system", Physica D 4, 366; the
//! `lyapunov` of jitcdde, Ansmann 2018, Chaos 28, 043116): k tangent vectors, each a function
//! on the history segment ([`DelayTangent`]), are advanced by the variational equation of the
//! same RK4 step with the same Hermite interpolation of the delayed tangent, and
//! Gram–Schmidt-orthonormalised once per section period in the inner product of the history
//! segment, δx·δx' plus the mean of the sample products over [τ − τd, τ) (the norm the
//! two-trajectory separation uses). λi is the mean growth rate of the i-th Gram–Schmidt norm.
//!
//! The adaptive law's state (β, v, μ) is finite: [`AdaptiveSpectrum`] runs Benettin on its
//! tangent frame with the same orthonormalisation and accumulation.

use crate::analysis::lyapunov::{gram_schmidt, Benettin, Frame, FrameFlow};
pub use crate::analysis::lyapunov::{kaplan_yorke, SpectrumEstimate};
use crate::control::delayed::DelayTangent;
use crate::control::ControlledTrajectory;
use crate::error::{Error, Result};
use crate::integrate::Rk4;

/// A deterministic stream of values in [−1, 1) (SplitMix64) for the initial tangent vectors:
/// generic directions, the same on every run.
#[derive(Debug, Clone)]
struct Directions(u64);

impl Directions {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// A delay system on the RK4 grid whose tangent functions are stepped with it: what
/// [`DelaySpectrum`] needs. The delay-controlled [`ControlledTrajectory`] is one; any
/// [`DelayRhs`](crate::control::delayed::DelayRhs) stepped by
/// [`step_delay`](crate::control::delayed::step_delay) can be.
pub trait DelayTangentFlow<const N: usize> {
    /// The stepper (its period and steps per period set the orthonormalisation).
    fn stepper(&self) -> &Rk4;
    /// Current time τ and state.
    fn tau(&self) -> f64;
    fn state(&self) -> [f64; N];
    /// Samples of one delay on the grid, m = ⌈τd/h⌉.
    fn window(&self) -> Result<usize>;
    /// Index of the newest history sample (steps since the history began).
    fn history_index(&self) -> u64;
    /// A tangent function at the current state with values from `fill`.
    fn start_tangent(&self, fill: &mut dyn FnMut() -> f64) -> Result<DelayTangent<N>>;
    /// One grid step of the state with the tangent functions.
    fn step_tangents(&mut self, tangents: &mut [DelayTangent<N>]) -> Result<()>;
}

impl DelayTangentFlow<2> for ControlledTrajectory {
    fn stepper(&self) -> &Rk4 {
        &self.rk
    }

    fn tau(&self) -> f64 {
        ControlledTrajectory::tau(self)
    }

    fn state(&self) -> [f64; 2] {
        ControlledTrajectory::state(self)
    }

    fn window(&self) -> Result<usize> {
        self.delay_window()
    }

    fn history_index(&self) -> u64 {
        self.delay_history_index()
    }

    fn start_tangent(&self, fill: &mut dyn FnMut() -> f64) -> Result<DelayTangent<2>> {
        self.start_delay_tangent(fill)
    }

    fn step_tangents(&mut self, tangents: &mut [DelayTangent<2>]) -> Result<()> {
        self.step_delay_tangents(tangents)
    }
}

/// The dimension of a delay system's discretised state: N + 2m (the state and m samples of
/// (y, y')).
pub fn discretised_dimension(n: usize, window: usize) -> usize {
    n + 2 * window
}

/// Refuse k exponents of a state of dimension `dim`: k must be in 1..=dim.
pub fn check_exponent_count(k: usize, dim: usize, what: &str) -> Result<()> {
    if k == 0 || k > dim {
        return Err(Error::Input(format!(
            "--exponents must be between 1 and {dim} ({what}), got {k}"
        )));
    }
    Ok(())
}

/// Bytes the tangent functions of k exponents keep: k rings of `capacity` samples (y, y').
pub fn delay_tangent_bytes(k: usize, capacity: usize) -> f64 {
    k as f64 * capacity as f64 * std::mem::size_of::<[f64; 2]>() as f64
}

/// The frame of a delay system: k tangent functions on the history segment of `window`
/// samples, Gram–Schmidt-orthonormalised in the segment's inner product
/// ([`DelayTangent::dot`]).
#[derive(Debug, Clone)]
pub struct DelayFrame<const N: usize> {
    pub tangents: Vec<DelayTangent<N>>,
    pub window: usize,
}

impl<const N: usize> Frame for DelayFrame<N> {
    fn count(&self) -> usize {
        self.tangents.len()
    }

    fn orthonormalise(&mut self, r: &mut [f64]) {
        let window = self.window;
        gram_schmidt(
            &mut self.tangents,
            r,
            |a, b| a.dot(b, window),
            |a, s, b| a.add_scaled(s, b, window),
            |a, s| a.scale(s, window),
        );
    }

    /// Euclidean Gram–Schmidt norms of the first min(k, N) vectors' δx.
    fn state_norms(&self) -> Option<Vec<f64>> {
        let mut dx: Vec<[f64; N]> = self.tangents.iter().take(N).map(|t| t.dx).collect();
        let mut r = vec![0.0; dx.len()];
        gram_schmidt(
            &mut dx,
            &mut r,
            |a, b| a.iter().zip(b).map(|(x, y)| x * y).sum(),
            |a, s, b| a.iter_mut().zip(b).for_each(|(x, y)| *x += s * y),
            |a, s| a.iter_mut().for_each(|x| *x *= s),
        );
        Some(r)
    }

    fn check_sums(&self, log_sums: &[f64], tau: f64) -> Result<()> {
        if log_sums.iter().any(|s| !s.is_finite()) {
            return Err(Error::NoConvergence(format!(
                "the delay system's tangent functions overflowed at τ = {tau:.6}; raise \
                 --steps-per-period"
            )));
        }
        Ok(())
    }
}

/// A delay system is a flow with its history functions as the frame (no pointwise divergence:
/// the history segment's contraction is not the trace of a Jacobian).
impl<const N: usize, T: DelayTangentFlow<N>> FrameFlow<DelayFrame<N>> for T {
    type Point = [f64; N];

    fn stepper(&self) -> &Rk4 {
        DelayTangentFlow::stepper(self)
    }

    fn tau(&self) -> f64 {
        DelayTangentFlow::tau(self)
    }

    fn point(&self) -> [f64; N] {
        self.state()
    }

    fn step_frame(&mut self, frame: &mut DelayFrame<N>) -> Result<f64> {
        self.step_tangents(&mut frame.tangents)?;
        Ok(f64::NAN)
    }

    fn check_point(&self) -> Result<()> {
        Ok(())
    }
}

/// Whole section periods of `n` steps that cover one delay of `window` steps and the step after
/// it: how long the delay system's frame is advanced before its logarithms count.
pub fn alignment_periods(window: usize, n: usize) -> usize {
    (window + 1).div_ceil(n.max(1))
}

/// Benettin's method on a discretised delay system ([`Benettin`] with the [`DelayFrame`]):
/// k tangent functions, orthonormalised once per section period in the inner product of the
/// history segment.
pub type DelaySpectrum<F, const N: usize> = Benettin<F, DelayFrame<N>>;

impl<const N: usize, F: DelayTangentFlow<N>> Benettin<F, DelayFrame<N>> {
    /// k tangent functions of generic direction at the flow's state, orthonormalised. The
    /// flow is first advanced by whole section periods until its history holds one delay (the
    /// tangent functions live on the whole segment), then with the frame for
    /// [`alignment_periods`] before the accumulation starts. k must not exceed the
    /// discretised dimension N + 2m.
    pub fn start(mut flow: F, k: usize) -> Result<Self> {
        let window = flow.window()?;
        check_exponent_count(
            k,
            discretised_dimension(N, window),
            &format!("the delay system's discretised dimension {N} + 2·{window} on the RK4 grid"),
        )?;
        // whole section periods, so that the section points stay on the section
        let n = DelayTangentFlow::stepper(&flow).steps_per_period;
        while flow.history_index() <= window as u64 {
            for _ in 0..n {
                flow.step_tangents(&mut [])?;
            }
        }
        let mut dirs = Directions(0x005E_ED0F_DE1A_u64);
        let mut fill = || dirs.next();
        let tangents = (0..k)
            .map(|_| flow.start_tangent(&mut fill))
            .collect::<Result<Vec<_>>>()?;
        let mut frame = DelayFrame { tangents, window };
        frame.orthonormalise(&mut vec![0.0; k]);
        let mut b = Benettin::with_frame(flow, frame, n);
        // align the frame before the logarithms count: after one delay the functions' history
        // parts are the past of their own δx, not the random values they started with
        for _ in 0..alignment_periods(window, n) {
            b.advance_period()?;
        }
        b.clear();
        Ok(b)
    }

    /// The current estimate of the k exponents.
    pub fn estimate(&self) -> SpectrumEstimate {
        self.spectrum()
    }

    /// The dimension of the discretised state the exponents are of.
    pub fn dimension(&self) -> usize {
        discretised_dimension(N, self.frame().window)
    }
}

/// The adaptive law's frame: k ≤ 3 tangent vectors (δβ, δv, δμ), Euclidean Gram–Schmidt.
#[derive(Debug, Clone)]
pub struct AdaptiveFrame(pub Vec<[f64; 3]>);

impl Frame for AdaptiveFrame {
    fn count(&self) -> usize {
        self.0.len()
    }

    fn orthonormalise(&mut self, r: &mut [f64]) {
        gram_schmidt(
            &mut self.0,
            r,
            |a, b| a.iter().zip(b).map(|(x, y)| x * y).sum(),
            |a, s, b| a.iter_mut().zip(b).for_each(|(x, y)| *x += s * y),
            |a, s| a.iter_mut().for_each(|x| *x *= s),
        );
    }
}

/// The adaptive run with its frame of (β, v, μ), advanced by the variational equation of the
/// same RK4 step ([`ControlledTrajectory::step_adaptive_tangent`]).
impl FrameFlow<AdaptiveFrame> for ControlledTrajectory {
    type Point = [f64; 2];

    fn stepper(&self) -> &Rk4 {
        &self.rk
    }

    fn tau(&self) -> f64 {
        ControlledTrajectory::tau(self)
    }

    fn point(&self) -> [f64; 2] {
        self.state()
    }

    fn step_frame(&mut self, frame: &mut AdaptiveFrame) -> Result<f64> {
        // the frame as columns of W (rows δβ, δv, δμ); missing columns stay zero
        let mut w = [[0.0; 3]; 3];
        for (c, v) in frame.0.iter().enumerate() {
            for r in 0..3 {
                w[r][c] = v[r];
            }
        }
        let (wn, div) = self.step_adaptive_tangent(w)?;
        for (c, v) in frame.0.iter_mut().enumerate() {
            *v = std::array::from_fn(|r| wn[r][c]);
        }
        Ok(div)
    }

    fn check_point(&self) -> Result<()> {
        self.rk.check_state(self.tau(), self.state())
    }
}

/// Benettin's method on the adaptive law's state (β, v, μ) ([`Benettin`] with the
/// [`AdaptiveFrame`]), Gram–Schmidt once per section period, with the mean divergence
/// −c + ⟨∂u/∂v⟩ that λ1 + λ2 + λ3 equals while μ stays off its bounds.
pub type AdaptiveSpectrum = Benettin<ControlledTrajectory, AdaptiveFrame>;

impl Benettin<ControlledTrajectory, AdaptiveFrame> {
    /// k ∈ 1..=3 orthonormal tangent vectors (the first k unit vectors) at the run's state.
    pub fn start(traj: ControlledTrajectory, k: usize) -> Result<Self> {
        check_exponent_count(k, 3, "the adaptive law's state (β, v, μ)")?;
        let n = traj.rk.steps_per_period;
        let frame = AdaptiveFrame(
            (0..k)
                .map(|i| std::array::from_fn(|r| if r == i { 1.0 } else { 0.0 }))
                .collect(),
        );
        Ok(Benettin::with_frame(traj, frame, n))
    }

    /// The current estimate of the k exponents.
    pub fn estimate(&self) -> SpectrumEstimate {
        self.spectrum()
    }
}
