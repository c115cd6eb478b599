//! Incremental harmonic balance (IHB) for periodic solutions of period q·T_c (docs/model.md §4,
//! paper §4; Lau & Cheung, "Amplitude incremental variational principle for nonlinear
//! vibration of elastic systems", J. Appl. Mech. 48 (1981); the alternating frequency–time
//! scheme of Cameron & Griffin, J. Appl. Mech. 56 (1989)).
//!
//! The orbit is the truncated Fourier series (θ = ητ, T_c the common period of the drive,
//! T = q·T_c, Ω = 2π/T; with η_s = η, T_c = Ts and Ω = η/q)
//!
//! ```text
//! β(τ) = a0 + r Ω τ + Σ_{j=1..N} a_j cos(jΩτ) + b_j sin(jΩτ)
//! ```
//!
//! with r whole turns per period for running (rotating) solutions. The residual
//! e(τ) = β'' − f(τ, β, β') is projected on the 2N+1 basis functions (Galerkin):
//! R = Ω²D²·c − P[f], where P[f] are the Fourier coefficients of f evaluated in the time
//! domain on M ≥ 4N+1 samples and transformed with an FFT (alternating frequency–time). The
//! Jacobian is ∂R/∂c = Ω²D² + c·D − P[∂f/∂β · φ_l], with the product by ∂f/∂β assembled
//! from the FFT of ∂f/∂β (Toeplitz + Hankel structure) — analytic, no finite differences.
//! Newton–Raphson on the increments Δc (with backtracking) runs until ‖R‖ < tol.

use std::f64::consts::TAU;
use std::sync::Arc;

use nalgebra::{DMatrix, DVector};
use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};

use crate::error::{Error, Result};
use crate::model::{Drive, Model, Params};

/// Settings of one harmonic-balance solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HbConfig {
    /// Number of harmonics N.
    pub harmonics: usize,
    /// Subharmonic order q: the orbit's period is q times the drive's common period.
    pub subharmonic: usize,
    /// Whole turns of β per orbit period (0 for oscillations).
    pub rotation: i64,
    /// Time samples M for the nonlinear terms (0: automatic, a power of two ≥ max(8N, 64)).
    pub samples: usize,
    /// Newton stops when the Euclidean norm of the Galerkin residual is below this.
    pub tol: f64,
    /// Newton iterations allowed.
    pub max_iter: usize,
    /// Largest accepted residual in the harmonics above N (the truncation error indicator):
    /// beyond it the orbit is rejected as under-resolved (`Error::NoConvergence`).
    pub truncation_tol: f64,
}

impl Default for HbConfig {
    fn default() -> Self {
        HbConfig {
            harmonics: 12,
            subharmonic: 1,
            rotation: 0,
            samples: 0,
            tol: 1e-10,
            max_iter: 40,
            truncation_tol: 1e-3,
        }
    }
}

impl HbConfig {
    /// Number of unknowns 2N + 1.
    pub fn unknowns(&self) -> usize {
        2 * self.harmonics + 1
    }

    /// The number of time samples actually used (≥ 4N + 1).
    pub fn sample_count(&self) -> usize {
        if self.samples > 4 * self.harmonics {
            self.samples
        } else {
            (8 * self.harmonics).max(64).next_power_of_two()
        }
    }

    /// Err(Input) naming the setting that cannot be used.
    pub fn check(&self) -> Result<()> {
        if self.harmonics == 0 {
            return Err(Error::Input("harmonics must be >= 1".into()));
        }
        if self.subharmonic == 0 {
            return Err(Error::Input("subharmonic order q must be >= 1".into()));
        }
        if self.samples != 0 && self.samples < 4 * self.harmonics + 1 {
            return Err(Error::Input(format!(
                "samples must be >= 4N+1 = {} for N = {} harmonics, got {}",
                4 * self.harmonics + 1,
                self.harmonics,
                self.samples
            )));
        }
        if self.tol.is_nan() || self.tol <= 0.0 {
            return Err(Error::Input(format!("tol must be > 0, got {}", self.tol)));
        }
        Ok(())
    }
}

/// The number of drive periods Ts = 2π/η in the common period of the drive: 1 when η_s = η
/// (equation (2.7)) or when the spin is not modulated (d = 0); k when η_s/η = l/k in lowest
/// terms with k ≤ 16 (equation (2.8) with a rational ratio); an error otherwise.
pub fn common_period_multiple(p: &Params) -> Result<usize> {
    if p.eta_s == p.eta || p.d == 0.0 || p.rho == 0.0 {
        return Ok(1);
    }
    let ratio = p.eta_s / p.eta;
    for k in 1..=16usize {
        let l = ratio * k as f64;
        if (l - l.round()).abs() < 1e-9 * l.max(1.0) && l.round() >= 1.0 {
            return Ok(k);
        }
    }
    Err(Error::Input(format!(
        "eta_s/eta = {ratio} is not a ratio l/k of integers with k <= 16: harmonic balance \
         needs a common period of the drive"
    )))
}

/// A converged harmonic-balance orbit.
#[derive(Debug, Clone, PartialEq)]
pub struct HbOrbit {
    /// The parameters it solves.
    pub params: Params,
    pub config: HbConfig,
    /// Coefficients [a0, a1, b1, a2, b2, …, aN, bN].
    pub coeffs: Vec<f64>,
    /// Fundamental angular frequency Ω = 2π/T.
    pub omega: f64,
    /// Period T = q·T_c.
    pub period: f64,
    /// ‖R‖ of the Galerkin residual at the solution.
    pub residual: f64,
    /// Norm of the residual's harmonics above N (what the truncation leaves out).
    pub truncation: f64,
    /// Newton iterations used.
    pub iterations: usize,
}

impl HbOrbit {
    /// a_j (j = 0..=N).
    pub fn a(&self, j: usize) -> f64 {
        if j == 0 {
            self.coeffs[0]
        } else {
            self.coeffs[2 * j - 1]
        }
    }

    /// b_j (j = 1..=N).
    pub fn b(&self, j: usize) -> f64 {
        self.coeffs[2 * j]
    }

    /// (β, β') at time τ by direct summation of the series.
    pub fn state(&self, tau: f64) -> [f64; 2] {
        series_state(&self.coeffs, self.omega, self.config.rotation, tau)
    }

    /// Amplitude of the oscillating part: half the peak-to-peak of β − a0 − rΩτ over the orbit.
    pub fn amplitude(&self) -> f64 {
        let n = 4 * self.config.sample_count();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..n {
            let tau = self.period * i as f64 / n as f64;
            let x = self.state(tau)[0] - self.coeffs[0] - self.rotation_rate() * tau;
            lo = lo.min(x);
            hi = hi.max(x);
        }
        0.5 * (hi - lo)
    }

    /// The mean of β over the orbit, a0 (for rotating orbits the value at τ = 0 of the mean line).
    pub fn mean(&self) -> f64 {
        self.coeffs[0]
    }

    /// rΩ: the mean angular velocity of a running orbit.
    pub fn rotation_rate(&self) -> f64 {
        self.config.rotation as f64 * self.omega
    }

    /// `n` samples (τ, β, v) over one period, τ_i = i T / n.
    pub fn samples(&self, n: usize) -> Vec<[f64; 3]> {
        (0..n)
            .map(|i| {
                let tau = self.period * i as f64 / n as f64;
                let [b, v] = self.state(tau);
                [tau, b, v]
            })
            .collect()
    }

    /// The amplitude sqrt(a_j² + b_j²) of each harmonic j = 1..=N (their decay shows the
    /// spectral convergence).
    pub fn harmonic_amplitudes(&self) -> Vec<f64> {
        (1..=self.config.harmonics)
            .map(|j| self.a(j).hypot(self.b(j)))
            .collect()
    }

    /// The least subharmonic order of the orbit: the smallest divisor p of q such that only
    /// harmonics j that are multiples of q/p are present (relative size 1e-8) and the rotation
    /// is a multiple of q/p. A q = 2 solve can land on a period-1 orbit; this says so.
    pub fn least_subharmonic(&self) -> usize {
        let q = self.config.subharmonic;
        let scale = self
            .harmonic_amplitudes()
            .iter()
            .fold(1e-300_f64, |a, &b| a.max(b));
        (1..=q)
            .filter(|&p| q.is_multiple_of(p))
            .find(|&p| {
                let step = q / p;
                self.config.rotation % step as i64 == 0
                    && (1..=self.config.harmonics)
                        .filter(|j| !j.is_multiple_of(step))
                        .all(|j| self.a(j).hypot(self.b(j)) <= 1e-8 * scale)
            })
            .unwrap_or(q)
    }

    /// The same orbit written with `harmonics` harmonics (padded with zeros or truncated).
    pub fn resized(&self, harmonics: usize) -> Vec<f64> {
        let mut c = vec![0.0; 2 * harmonics + 1];
        let n = self.coeffs.len().min(c.len());
        c[..n].copy_from_slice(&self.coeffs[..n]);
        c
    }

    /// The coefficients of this period-T orbit seen as a period-2T series (harmonic j → 2j):
    /// the starting point of a branch switch q → 2q at a period doubling.
    pub fn doubled_coeffs(&self, harmonics: usize) -> Vec<f64> {
        let mut c = vec![0.0; 2 * harmonics + 1];
        c[0] = self.coeffs[0];
        for j in 1..=self.config.harmonics {
            if 2 * j > harmonics {
                break;
            }
            c[4 * j - 1] = self.a(j);
            c[4 * j] = self.b(j);
        }
        c
    }
}

/// (β, β') of the series `coeffs` with fundamental Ω and r turns per period, at τ.
pub fn series_state(coeffs: &[f64], omega: f64, rotation: i64, tau: f64) -> [f64; 2] {
    let n = (coeffs.len() - 1) / 2;
    let (s1, c1) = (omega * tau).sin_cos();
    let (mut cj, mut sj) = (1.0, 0.0);
    let mut beta = coeffs[0] + rotation as f64 * omega * tau;
    let mut v = rotation as f64 * omega;
    for j in 1..=n {
        // (cos jx, sin jx) by the rotation recurrence
        let c = cj * c1 - sj * s1;
        sj = sj * c1 + cj * s1;
        cj = c;
        let (a, b) = (coeffs[2 * j - 1], coeffs[2 * j]);
        let jw = j as f64 * omega;
        beta += a * cj + b * sj;
        v += jw * (b * cj - a * sj);
    }
    [beta, v]
}

/// The discretised harmonic-balance problem for one configuration: FFT plans, buffers and the
/// drive tabulated at the sample times (re-tabulated when the parameters change).
pub struct HarmonicBalance {
    pub config: HbConfig,
    m: usize,
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
    buf: Vec<Complex64>,
    scratch: Vec<Complex64>,
    drives: Vec<Drive>,
    drive_params: Option<Params>,
    omega: f64,
    period: f64,
    /// Fourier coefficients (complex, normalised) of f and ∂f/∂β at the last evaluation.
    f_hat: Vec<Complex64>,
    p_hat: Vec<Complex64>,
}

impl std::fmt::Debug for HarmonicBalance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HarmonicBalance")
            .field("config", &self.config)
            .field("samples", &self.m)
            .finish()
    }
}

impl HarmonicBalance {
    /// Plan the FFTs for `config`.
    pub fn new(config: HbConfig) -> Result<Self> {
        config.check()?;
        let m = config.sample_count();
        let mut planner = FftPlanner::new();
        let fwd = planner.plan_fft_forward(m);
        let inv = planner.plan_fft_inverse(m);
        let scratch_len = fwd
            .get_inplace_scratch_len()
            .max(inv.get_inplace_scratch_len());
        Ok(HarmonicBalance {
            config,
            m,
            fwd,
            inv,
            buf: vec![Complex64::default(); m],
            scratch: vec![Complex64::default(); scratch_len],
            drives: Vec::with_capacity(m),
            drive_params: None,
            omega: 0.0,
            period: 0.0,
            f_hat: vec![Complex64::default(); m],
            p_hat: vec![Complex64::default(); m],
        })
    }

    /// Sample count M.
    pub fn samples(&self) -> usize {
        self.m
    }

    /// Tabulate the drive at τ_i = i T / M for `model` (only when its parameters changed).
    fn prepare(&mut self, model: &Model) -> Result<()> {
        if self.drive_params == Some(model.params) {
            return Ok(());
        }
        let k = common_period_multiple(&model.params)?;
        self.period = (self.config.subharmonic * k) as f64 * TAU / model.params.eta;
        self.omega = TAU / self.period;
        self.drives.clear();
        for i in 0..self.m {
            self.drives
                .push(model.drive(self.period * i as f64 / self.m as f64));
        }
        self.drive_params = Some(model.params);
        Ok(())
    }

    /// Fundamental Ω and period T for `model` (after `prepare`).
    pub fn omega_period(&mut self, model: &Model) -> Result<(f64, f64)> {
        self.prepare(model)?;
        Ok((self.omega, self.period))
    }

    /// Evaluate f and ∂f/∂β along the series `coeffs` on the samples and transform them
    /// (the "time" half of AFT). Returns the truncation indicator (norm of f's harmonics > N).
    fn transform(&mut self, model: &Model, coeffs: &[f64]) -> Result<f64> {
        self.prepare(model)?;
        let (m, n, w) = (self.m, self.config.harmonics, self.omega);
        let rot = self.config.rotation as f64 * w;
        // spectrum of z = β̃ + iβ̃' (periodic part), one inverse FFT for both
        self.buf.iter_mut().for_each(|z| *z = Complex64::default());
        self.buf[0] = Complex64::new(coeffs[0], 0.0);
        for j in 1..=n {
            let (a, b) = (coeffs[2 * j - 1], coeffs[2 * j]);
            let jw = j as f64 * w;
            // β: B_j = (a − i b)/2, β': a' = jΩ b, b' = −jΩ a, D_j = (a' − i b')/2
            let bj = Complex64::new(0.5 * a, -0.5 * b);
            let dj = Complex64::new(0.5 * jw * b, 0.5 * jw * a);
            let i = Complex64::i();
            self.buf[j] = bj + i * dj;
            self.buf[m - j] = bj.conj() + i * dj.conj();
        }
        self.inv
            .process_with_scratch(&mut self.buf, &mut self.scratch);
        // time domain: w_i = f_i + i ∂f/∂β_i
        for (i, z) in self.buf.iter_mut().enumerate() {
            let tau = self.period * i as f64 / m as f64;
            let beta = z.re + rot * tau;
            let v = z.im + rot;
            let dr = &self.drives[i];
            let (sb, cb) = beta.sin_cos();
            let f = model.accel_sc(dr, sb, cb, v);
            let p = model.df_dbeta_sc(dr, sb, cb);
            if !(f.is_finite() && p.is_finite()) {
                return Err(Error::NoConvergence(format!(
                    "harmonic balance: non-finite acceleration at tau = {tau} (beta = {beta}, v = {v})"
                )));
            }
            *z = Complex64::new(f, p);
        }
        self.fwd
            .process_with_scratch(&mut self.buf, &mut self.scratch);
        let inv_m = 1.0 / m as f64;
        for k in 0..m {
            let zk = self.buf[k];
            let zc = self.buf[(m - k) % m].conj();
            self.f_hat[k] = 0.5 * (zk + zc) * inv_m;
            self.p_hat[k] = Complex64::new(0.0, -0.5) * (zk - zc) * inv_m;
        }
        let mut trunc = 0.0;
        for k in n + 1..=m / 2 {
            let weight = if 2 * k == m { 1.0 } else { 4.0 };
            trunc += weight * self.f_hat[k].norm_sqr();
        }
        Ok(trunc.sqrt())
    }

    /// The Galerkin residual R (length 2N+1) of `coeffs`, and the truncation indicator.
    pub fn residual(&mut self, model: &Model, coeffs: &[f64]) -> Result<(DVector<f64>, f64)> {
        let trunc = self.transform(model, coeffs)?;
        Ok((self.assemble_residual(coeffs), trunc))
    }

    fn assemble_residual(&self, coeffs: &[f64]) -> DVector<f64> {
        let n = self.config.harmonics;
        let w = self.omega;
        let mut r = DVector::zeros(2 * n + 1);
        r[0] = -self.f_hat[0].re;
        for j in 1..=n {
            let w2 = (j as f64 * w).powi(2);
            r[2 * j - 1] = -w2 * coeffs[2 * j - 1] - 2.0 * self.f_hat[j].re;
            r[2 * j] = -w2 * coeffs[2 * j] + 2.0 * self.f_hat[j].im;
        }
        r
    }

    /// R and its analytic Jacobian ∂R/∂c at `coeffs`, and the truncation indicator.
    pub fn residual_jacobian(
        &mut self,
        model: &Model,
        coeffs: &[f64],
    ) -> Result<(DVector<f64>, DMatrix<f64>, f64)> {
        let trunc = self.transform(model, coeffs)?;
        let r = self.assemble_residual(coeffs);
        let n = self.config.harmonics;
        let (m, w, c) = (self.m as isize, self.omega, model.params.c);
        let ph = |k: isize| self.p_hat[k.rem_euclid(m) as usize];
        let dim = 2 * n + 1;
        let mut jac = DMatrix::zeros(dim, dim);
        // −P[∂f/∂β · φ_l]: the complex coefficients G_k of the product, projected on
        // 1 (G_0), cos kx (2 Re G_k) and sin kx (−2 Im G_k).
        let mut put_column = |col: usize, g: &dyn Fn(isize) -> Complex64| {
            jac[(0, col)] -= g(0).re;
            for k in 1..=n {
                let gk = g(k as isize);
                jac[(2 * k - 1, col)] -= 2.0 * gk.re;
                jac[(2 * k, col)] += 2.0 * gk.im;
            }
        };
        put_column(0, &|k| ph(k));
        for l in 1..=n as isize {
            put_column(2 * l as usize - 1, &|k| 0.5 * (ph(k - l) + ph(k + l)));
            put_column(2 * l as usize, &|k| {
                Complex64::new(0.0, -0.5) * (ph(k - l) - ph(k + l))
            });
        }
        // linear part Ω²D² + c D
        for j in 1..=n {
            let jw = j as f64 * w;
            jac[(2 * j - 1, 2 * j - 1)] -= jw * jw;
            jac[(2 * j, 2 * j)] -= jw * jw;
            // cos_j' = −jΩ sin_j, sin_j' = jΩ cos_j
            jac[(2 * j, 2 * j - 1)] += c * (-jw);
            jac[(2 * j - 1, 2 * j)] += c * jw;
        }
        Ok((r, jac, trunc))
    }

    /// The Galerkin matrix of the variational operator δβ ↦ δβ'' + c δβ' − ∂f/∂β(τ, β(τ)) δβ on
    /// the functions anti-periodic over T, δβ = Σ_{j<N} α_j cos((j+½)Ωτ) + β_j sin((j+½)Ωτ)
    /// (unknowns ordered α_0, β_0, α_1, β_1, …): Hill's form of the period-doubling condition.
    /// The variational equation has an anti-periodic solution exactly when a Floquet
    /// multiplier is −1, so this 2N × 2N matrix is singular at a period doubling of the orbit
    /// `coeffs` (Nayfeh & Balachandran §7.2; docs/model.md §4), as ∂R/∂c, the same operator on
    /// the T-periodic functions, is singular at a fold (multiplier +1).
    pub fn flip_matrix(&mut self, model: &Model, coeffs: &[f64]) -> Result<DMatrix<f64>> {
        self.transform(model, coeffs)?;
        Ok(self.assemble_flip(model.params.c))
    }

    fn assemble_flip(&self, c: f64) -> DMatrix<f64> {
        let n = self.config.harmonics;
        let (m, w) = (self.m as isize, self.omega);
        let ph = |k: isize| self.p_hat[k.rem_euclid(m) as usize];
        let mut h = DMatrix::zeros(2 * n, 2 * n);
        for l in 0..n {
            let wl = (l as f64 + 0.5) * w;
            for row in 0..n {
                // p · e^{±i(l+½)Ωτ} has the coefficient P_{row−l} + P_{row+l+1} at (row+½)Ω
                let (lo, hi) = (ph(row as isize - l as isize), ph((row + l + 1) as isize));
                let gc = 0.5 * (lo + hi);
                let gs = Complex64::new(0.0, -0.5) * (lo - hi);
                h[(2 * row, 2 * l)] -= 2.0 * gc.re;
                h[(2 * row + 1, 2 * l)] += 2.0 * gc.im;
                h[(2 * row, 2 * l + 1)] -= 2.0 * gs.re;
                h[(2 * row + 1, 2 * l + 1)] += 2.0 * gs.im;
            }
            h[(2 * l, 2 * l)] -= wl * wl;
            h[(2 * l + 1, 2 * l + 1)] -= wl * wl;
            h[(2 * l + 1, 2 * l)] -= c * wl;
            h[(2 * l, 2 * l + 1)] += c * wl;
        }
        h
    }

    /// Newton–Raphson on the increments from `guess` until ‖R‖ < tol (backtracking when a full
    /// step does not reduce ‖R‖). The error reports the residual reached.
    pub fn solve(&mut self, model: &Model, guess: &[f64]) -> Result<HbOrbit> {
        let dim = self.config.unknowns();
        if guess.len() != dim {
            return Err(Error::Input(format!(
                "harmonic balance guess has {} coefficients, expected 2N+1 = {dim}",
                guess.len()
            )));
        }
        let mut c = DVector::from_column_slice(guess);
        let (mut r, mut jac, mut trunc) = self.residual_jacobian(model, c.as_slice())?;
        let mut norm = r.norm();
        let mut it = 0;
        while norm >= self.config.tol {
            if it >= self.config.max_iter {
                return Err(self.no_convergence(norm, it, "the iteration limit was reached"));
            }
            it += 1;
            let delta = match jac.clone().lu().solve(&r) {
                Some(d) => -d,
                None => {
                    return Err(self.no_convergence(norm, it, "the Jacobian is singular"));
                }
            };
            let mut lambda = 1.0;
            let mut accepted = false;
            for _ in 0..12 {
                let trial = &c + lambda * &delta;
                if let Ok((rt, jt, tt)) = self.residual_jacobian(model, trial.as_slice()) {
                    let nt = rt.norm();
                    if nt.is_finite() && (nt < norm || nt < self.config.tol) {
                        c = trial;
                        r = rt;
                        jac = jt;
                        trunc = tt;
                        norm = nt;
                        accepted = true;
                        break;
                    }
                }
                lambda *= 0.5;
            }
            if !accepted {
                return Err(self.no_convergence(
                    norm,
                    it,
                    "no Newton step (down to 1/2048 of the increment) reduces the residual",
                ));
            }
        }
        if trunc > self.config.truncation_tol {
            return Err(Error::NoConvergence(format!(
                "harmonic balance with N = {} harmonics converged on the Galerkin residual \
                 (||R|| = {norm:.3e}) but the harmonics above N leave a residual of {trunc:.3e} \
                 > {:.1e}: the orbit is under-resolved, increase --harmonics",
                self.config.harmonics, self.config.truncation_tol
            )));
        }
        Ok(HbOrbit {
            params: model.params,
            config: self.config,
            coeffs: c.as_slice().to_vec(),
            omega: self.omega,
            period: self.period,
            residual: norm,
            truncation: trunc,
            iterations: it,
        })
    }

    fn no_convergence(&self, norm: f64, it: usize, why: &str) -> Error {
        Error::NoConvergence(format!(
            "harmonic balance did not converge: ||R|| = {norm:.3e} (tolerance {:.1e}) after {it} \
             Newton iterations, {why} (N = {}, q = {}, rotation = {}); try a guess from \
             simulation, more harmonics or another subharmonic order",
            self.config.tol, self.config.harmonics, self.config.subharmonic, self.config.rotation
        ))
    }
}

/// Least-squares (discrete Fourier) fit of N harmonics to `beta[i]` sampled at τ_i = i T/len
/// over one period, after removing the rotation r Ω τ.
pub fn fit_series(
    beta: &[f64],
    harmonics: usize,
    rotation: i64,
    omega: f64,
    period: f64,
) -> Vec<f64> {
    let len = beta.len();
    let mut c = vec![0.0; 2 * harmonics + 1];
    for (i, &b) in beta.iter().enumerate() {
        let tau = period * i as f64 / len as f64;
        let x = b - rotation as f64 * omega * tau;
        c[0] += x / len as f64;
        for j in 1..=harmonics.min(len / 2 - 1) {
            let (s, co) = (j as f64 * omega * tau).sin_cos();
            c[2 * j - 1] += 2.0 * x * co / len as f64;
            c[2 * j] += 2.0 * x * s / len as f64;
        }
    }
    c
}

/// A starting guess from simulation: RK4 from `x0` at τ = 0 for `transient` orbit periods,
/// then one orbit period sampled (M samples) and fitted; the rotation is the whole number of
/// turns β gained over that period. Returns (coefficients, rotation).
pub fn guess_from_simulation(
    model: &Model,
    x0: [f64; 2],
    config: &HbConfig,
    transient: usize,
    steps_per_period: usize,
) -> Result<(Vec<f64>, i64)> {
    use crate::integrate::{Rk4, Section, Trajectory};
    config.check()?;
    let k = common_period_multiple(&model.params)?;
    let periods = config.subharmonic * k;
    let period = periods as f64 * model.drive_period();
    let omega = TAU / period;
    let m = config.sample_count();
    // steps per drive period a multiple of M / gcd(M, periods) so the M samples fall on steps
    let per = m / gcd(m, periods);
    let spp = steps_per_period.div_ceil(per).max(1) * per;
    let rk = Rk4::new(*model, Section::Eta, spp, 0.0);
    let mut traj = Trajectory::new(rk, x0);
    traj.skip_periods(transient * periods)?;
    let stride = spp * periods / m;
    let start = traj.x[0];
    let mut beta = Vec::with_capacity(m);
    for _ in 0..m {
        beta.push(traj.x[0]);
        traj.advance(stride)?;
    }
    let rotation = ((traj.x[0] - start) / TAU).round() as i64;
    // the series is in absolute time: the samples start at τ = transient·T, a whole period
    let coeffs = fit_series(&beta, config.harmonics, rotation, omega, period);
    let mut c = coeffs;
    // remove the rotation's offset r Ω τ_start accumulated over the transient (a multiple of 2π)
    c[0] -= rotation as f64 * TAU * (transient as f64);
    c[0] -= TAU * (c[0] / TAU).round();
    Ok((c, rotation))
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}
