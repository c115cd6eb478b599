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

use crate::analysis::lyapunov::{error_bar, RunningMean, MIN_ERROR_BAR_PERIODS};
use crate::control::delayed::DelayTangent;
use crate::control::ControlledTrajectory;
use crate::error::{Error, Result};
use crate::integrate::Rk4;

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
    /// [`LyapunovEstimate::checked_error`](crate::analysis::LyapunovEstimate::checked_error)).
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

/// The running sums of ln r_ii of k Gram–Schmidt norms and their running means per period
/// (kept two exponents to a [`RunningMean`], so that the error bar rule is the engine's).
#[derive(Debug, Clone)]
struct Accumulator {
    log_sums: Vec<f64>,
    /// Running (λ_{2i+1}, λ_{2i+2}) after each period, λ NaN past k.
    pairs: Vec<RunningMean>,
    period: f64,
}

impl Accumulator {
    fn new(k: usize, period: f64) -> Self {
        Accumulator {
            log_sums: vec![0.0; k],
            pairs: vec![RunningMean::default(); k.div_ceil(2)],
            period,
        }
    }

    fn clear(&mut self) {
        let k = self.log_sums.len();
        *self = Accumulator::new(k, self.period);
    }

    fn periods(&self) -> usize {
        self.pairs[0].running.len()
    }

    /// Add one period's norms and record the running means.
    fn push(&mut self, norms: &[f64]) {
        for (s, r) in self.log_sums.iter_mut().zip(norms) {
            *s += r.max(f64::MIN_POSITIVE).ln();
        }
        let t = (self.periods() + 1) as f64 * self.period;
        let value = |i: usize| self.log_sums.get(i).map_or(f64::NAN, |s| s / t);
        let values: Vec<[f64; 2]> = (0..self.pairs.len())
            .map(|p| [value(2 * p), value(2 * p + 1)])
            .collect();
        for (pair, v) in self.pairs.iter_mut().zip(values) {
            pair.running.push(v);
        }
    }

    fn estimate(&self) -> SpectrumEstimate {
        let k = self.log_sums.len();
        let flat = |f: &dyn Fn(&RunningMean) -> [f64; 2]| -> Vec<f64> {
            self.pairs.iter().flat_map(f).take(k).collect()
        };
        SpectrumEstimate {
            exponents: flat(&|p| p.running.last().copied().unwrap_or([f64::NAN; 2])),
            error: flat(&|p| error_bar(&p.running)),
            periods: self.periods(),
        }
    }
}

/// Modified Gram–Schmidt of `vs` in the inner product `dot`: the vectors become orthonormal
/// in order, and the norms r_ii (the diagonal of R in W = QR) are returned.
fn gram_schmidt<V>(
    vs: &mut [V],
    dot: impl Fn(&V, &V) -> f64,
    add_scaled: impl Fn(&mut V, f64, &V),
    scale: impl Fn(&mut V, f64),
) -> Vec<f64> {
    let mut norms = Vec::with_capacity(vs.len());
    for i in 0..vs.len() {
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
        norms.push(n);
    }
    norms
}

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

/// Benettin's method on a discretised delay system: k tangent functions, orthonormalised once
/// per section period in the inner product of the history segment. Read the running estimate
/// at any time.
#[derive(Debug, Clone)]
pub struct DelaySpectrum<F, const N: usize> {
    pub flow: F,
    tangents: Vec<DelayTangent<N>>,
    window: usize,
    acc: Accumulator,
}

impl<const N: usize, F: DelayTangentFlow<N>> DelaySpectrum<F, N> {
    /// k tangent functions of generic direction at the flow's state, orthonormalised. The
    /// flow is first advanced by whole section periods until its history holds one delay (the
    /// tangent functions live on the whole segment). k must not exceed the discretised dimension N + 2m.
    pub fn new(mut flow: F, k: usize) -> Result<Self> {
        let window = flow.window()?;
        check_exponent_count(
            k,
            discretised_dimension(N, window),
            &format!("the delay system's discretised dimension {N} + 2·{window} on the RK4 grid"),
        )?;
        // whole section periods, so that the section points stay on the section
        let n = flow.stepper().steps_per_period;
        while flow.history_index() <= window as u64 {
            for _ in 0..n {
                flow.step_tangents(&mut [])?;
            }
        }
        let mut dirs = Directions(0x005E_ED0F_DE1A_u64);
        let mut fill = || dirs.next();
        let mut tangents = (0..k)
            .map(|_| flow.start_tangent(&mut fill))
            .collect::<Result<Vec<_>>>()?;
        orthonormalise(&mut tangents, window);
        let period = flow.stepper().period;
        Ok(DelaySpectrum {
            flow,
            tangents,
            window,
            acc: Accumulator::new(k, period),
        })
    }

    /// Forget the accumulated sums, keeping the state and the tangent functions (a warm-up of
    /// the tangent directions).
    pub fn clear(&mut self) {
        self.acc.clear();
    }

    /// Integrate one section period with the tangent functions, orthonormalise them and
    /// accumulate; returns the section point.
    pub fn advance_period(&mut self) -> Result<[f64; N]> {
        self.advance_period_sampled(None, |_, _| {})
    }

    /// [`Self::advance_period`], handing (τ, state) to `sample` every `stride` steps when a
    /// stride is given.
    pub fn advance_period_sampled(
        &mut self,
        stride: Option<usize>,
        mut sample: impl FnMut(f64, [f64; N]),
    ) -> Result<[f64; N]> {
        let n = self.flow.stepper().steps_per_period;
        let stride = stride.map_or(usize::MAX, |s| s.max(1));
        for j in 0..n {
            self.flow.step_tangents(&mut self.tangents)?;
            if (j + 1).is_multiple_of(stride) {
                sample(self.flow.tau(), self.flow.state());
            }
        }
        let norms = orthonormalise(&mut self.tangents, self.window);
        if norms.iter().any(|r| !r.is_finite()) {
            return Err(Error::NoConvergence(format!(
                "the delay system's tangent functions overflowed at τ = {:.6}; raise \
                 --steps-per-period",
                self.flow.tau()
            )));
        }
        self.acc.push(&norms);
        Ok(self.flow.state())
    }

    /// The current estimate.
    pub fn estimate(&self) -> SpectrumEstimate {
        self.acc.estimate()
    }

    /// The dimension of the discretised state the exponents are of.
    pub fn dimension(&self) -> usize {
        discretised_dimension(N, self.window)
    }
}

/// Gram–Schmidt of tangent functions in the inner product of the history segment.
fn orthonormalise<const N: usize>(ts: &mut [DelayTangent<N>], window: usize) -> Vec<f64> {
    gram_schmidt(
        ts,
        |a, b| a.dot(b, window),
        |a, s, b| a.add_scaled(s, b, window),
        |a, s| a.scale(s, window),
    )
}

/// Benettin's method on the adaptive law's state (β, v, μ): k ≤ 3 tangent vectors advanced by
/// the variational equation of the same RK4 step ([`ControlledTrajectory::step_adaptive_tangent`]),
/// Gram–Schmidt-orthonormalised once per section period, with the mean divergence
/// −c + ⟨∂u/∂v⟩ that λ1 + λ2 + λ3 equals while μ stays off its bounds.
#[derive(Debug, Clone)]
pub struct AdaptiveSpectrum {
    pub traj: ControlledTrajectory,
    /// Tangent vectors (δβ, δv, δμ).
    vectors: Vec<[f64; 3]>,
    acc: Accumulator,
    divergence_sum: f64,
    steps: u64,
}

impl AdaptiveSpectrum {
    /// k ∈ 1..=3 orthonormal tangent vectors (the first k unit vectors) at the run's state.
    pub fn new(traj: ControlledTrajectory, k: usize) -> Result<Self> {
        check_exponent_count(k, 3, "the adaptive law's state (β, v, μ)")?;
        let period = traj.rk.period;
        Ok(AdaptiveSpectrum {
            traj,
            vectors: (0..k)
                .map(|i| std::array::from_fn(|r| if r == i { 1.0 } else { 0.0 }))
                .collect(),
            acc: Accumulator::new(k, period),
            divergence_sum: 0.0,
            steps: 0,
        })
    }

    /// Forget the accumulated sums, keeping state and frame.
    pub fn clear(&mut self) {
        self.acc.clear();
        self.divergence_sum = 0.0;
        self.steps = 0;
    }

    /// Integrate one section period with the frame, orthonormalise, accumulate; returns the
    /// section point.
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
        let n = self.traj.rk.steps_per_period;
        let stride = stride.map_or(usize::MAX, |s| s.max(1));
        for j in 0..n {
            // the frame as columns of W (rows δβ, δv, δμ); missing columns stay zero
            let mut w = [[0.0; 3]; 3];
            for (c, v) in self.vectors.iter().enumerate() {
                for r in 0..3 {
                    w[r][c] = v[r];
                }
            }
            let (wn, div) = self.traj.step_adaptive_tangent(w)?;
            for (c, v) in self.vectors.iter_mut().enumerate() {
                *v = std::array::from_fn(|r| wn[r][c]);
            }
            self.divergence_sum += div;
            self.steps += 1;
            if (j + 1).is_multiple_of(stride) {
                sample(self.traj.tau(), self.traj.state());
            }
        }
        let x = self.traj.state();
        self.traj.rk.check_state(self.traj.tau(), x)?;
        let norms = gram_schmidt(
            &mut self.vectors,
            |a, b| a.iter().zip(b).map(|(x, y)| x * y).sum(),
            |a, s, b| a.iter_mut().zip(b).for_each(|(x, y)| *x += s * y),
            |a, s| a.iter_mut().for_each(|x| *x *= s),
        );
        self.acc.push(&norms);
        Ok(x)
    }

    /// The current estimate.
    pub fn estimate(&self) -> SpectrumEstimate {
        self.acc.estimate()
    }

    /// The mean divergence −c + ⟨∂u/∂v⟩ over the accumulated steps (None before the first).
    pub fn mean_divergence(&self) -> Option<f64> {
        (self.steps > 0).then(|| self.divergence_sum / self.steps as f64)
    }
}
