//! Melnikov thresholds for transverse homoclinic / heteroclinic intersections (paper §5,
//! docs/model.md §4; Guckenheimer & Holmes, *Nonlinear Oscillations…*, §4.5).
//!
//! For d = 0 the equation of motion is the conservative system β'' = F(β) = −U'(β) (paper (5.2))
//! perturbed by γ sin(ητ) sin β − c v (paper (5.1)). Along an orbit (β0(τ), v0(τ)) of the
//! unperturbed system that joins hyperbolic saddles (maxima of U), the Melnikov function (5.4) is
//!
//! ```text
//! M(τ0) = ∫ v0 [−c v0 + γ sin β0 sin η(τ + τ0)] dτ = −c A + γ (Bs cos ητ0 + Bc sin ητ0)
//! A = ∫ v0² dτ,  Bs = ∫ v0 sin β0 sin ητ dτ,  Bc = ∫ v0 sin β0 cos ητ dτ
//! ```
//!
//! and M has simple zeros, hence the stable and unstable manifolds intersect transversely, when
//! γ/c > A / sqrt(Bs² + Bc²) (paper (5.9); the paper keeps only Bs because on its symmetric orbit
//! Bc = 0). The orbits are computed numerically for any a, j23, ρ: from the saddle along the
//! unstable eigenvector (1, λ) with the adaptive Dormand–Prince integrator at rtol 1e-12, and
//! backwards from the end saddle along its stable eigenvector, both to a section in the middle
//! of the orbit (the mid-angle for orbits that pass from one saddle to the next, the turning
//! point v = 0 for loops), where τ = 0. The integrals use the trapezoid rule on a uniform τ grid
//! (spectrally accurate for these smooth, exponentially decaying integrands) plus the exact
//! integrals of the linearised tails beyond the ends.
//!
//! Closed form (j23 = 0, upright saddle, k = aρ² > −1, λ = sqrt(1 + k), τ = 0 at β = π):
//! β0 = 2 arccos[−tanh(λτ)/sqrt(1 + k sech²(λτ))] = 2 atan2(λ sech λτ, −tanh λτ),
//! v0 = 2λ² sech(λτ)/(1 + k sech²(λτ)), A = 4λ + 4 artanh(sqrt(k)/λ)/sqrt(k) = 4λ + 4 asinh(√k)/√k
//! (for −1 < k < 0 the same analytic function, 4λ + 4 arcsin(√−k)/√−k; A = 8 at k = 0).

use serde::Serialize;

use super::equilibria::{relative_equilibria, Stability};
use super::Unperturbed;
use crate::error::{Error, Result};
use crate::integrate::{dopri5, DenseStep, DopriOptions};
use crate::model::Params;

/// Distance from the saddle along the eigenvector at which an orbit branch starts.
pub const START_OFFSET: f64 = 1e-10;

/// Tolerances of the orbit integration (in coordinates relative to the saddle).
pub const ORBIT_TOLERANCES: DopriOptions = DopriOptions {
    rtol: 1e-12,
    atol: 1e-15,
    h_max: 0.0,
    max_steps: 5_000_000,
};

/// A hyperbolic saddle of the unperturbed system: a non-degenerate maximum of U.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Saddle {
    /// β in (−π, π].
    pub beta: f64,
    /// Unstable eigenvalue λ = sqrt(−U''(β)).
    pub lambda: f64,
    /// Energy H = U(β) of its separatrices.
    pub energy: f64,
}

/// The hyperbolic saddles of the unperturbed system, from the relative equilibria.
pub fn saddles(u: &Unperturbed) -> Vec<Saddle> {
    let conservative = Unperturbed { c: 0.0, ..*u };
    relative_equilibria(&conservative)
        .into_iter()
        .filter(|e| e.stability == Stability::Saddle)
        .map(|e| Saddle {
            beta: e.beta,
            lambda: (-e.curvature).sqrt(),
            energy: e.potential,
        })
        .collect()
}

/// What an orbit joins.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OrbitKind {
    /// From a saddle once around the circle back to it (a rotation-type homoclinic orbit).
    Homoclinic,
    /// From one saddle to another.
    Heteroclinic,
    /// From a saddle to a turning point and back to the same saddle (a homoclinic loop).
    HomoclinicLoop,
}

/// A homoclinic or heteroclinic orbit sampled on a uniform τ grid, τ = 0 at its middle section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Orbit {
    pub kind: OrbitKind,
    /// The saddle it leaves (β in (−π, π]).
    pub from: f64,
    /// The saddle it reaches (unwrapped: from + 2π for a rotation), or the turning point of a loop.
    pub to: f64,
    /// +1 if it leaves with v > 0 (β increasing), −1 otherwise.
    pub direction: f64,
    /// Its energy H (= U at the saddles).
    pub energy: f64,
    /// Unstable eigenvalue of the saddle it leaves, stable rate of the one it reaches.
    pub lambda_from: f64,
    pub lambda_to: f64,
    /// β of the saddle it reaches (for a loop, of the one it leaves).
    pub beta_end_saddle: f64,
    /// Grid spacing and first time of the samples.
    pub dtau: f64,
    pub tau0: f64,
    pub beta: Vec<f64>,
    pub v: Vec<f64>,
    /// Disagreement of the forward and backward branches at the section, |Δβ| + |Δv|.
    pub junction_mismatch: f64,
    /// Largest |H − energy| over the samples.
    pub energy_error: f64,
}

impl Orbit {
    /// Sample times τ_k = tau0 + k dtau.
    pub fn tau(&self, k: usize) -> f64 {
        self.tau0 + k as f64 * self.dtau
    }

    /// A short name, e.g. "homoclinic of β = 0.0000 (+)".
    pub fn label(&self) -> String {
        let sign = if self.direction > 0.0 { "+" } else { "−" };
        match self.kind {
            OrbitKind::Homoclinic => {
                format!("homoclinic rotation of β = {:.4} ({sign})", self.from)
            }
            OrbitKind::Heteroclinic => format!(
                "heteroclinic β = {:.4} → {:.4} ({sign})",
                self.from, self.to
            ),
            OrbitKind::HomoclinicLoop => format!(
                "homoclinic loop of β = {:.4} to {:.4} ({sign})",
                self.from, self.to
            ),
        }
    }

    /// The unwrapped angle of the saddle it ends at (for a loop, the one it leaves).
    pub fn beta_end_saddle_unwrapped(&self) -> f64 {
        if self.kind == OrbitKind::HomoclinicLoop {
            self.from
        } else {
            self.to
        }
    }

    /// True for orbits whose mirror (β, −v, −τ) is a different orbit with the same threshold.
    pub fn has_mirror(&self) -> bool {
        self.kind != OrbitKind::HomoclinicLoop
    }
}

/// Where an orbit leaving `s` in direction `sigma` ends: (distance along β, kind, end saddle).
fn orbit_end(
    u: &Unperturbed,
    s: &Saddle,
    all: &[Saddle],
    sigma: f64,
) -> (f64, OrbitKind, Option<Saddle>) {
    use std::f64::consts::TAU;
    let tol_e = 1e-10 * u.scale();
    // the nearest saddle of equal energy ahead; at the latest itself, one turn later
    let mut best = (TAU, *s);
    for q in all {
        if (q.energy - s.energy).abs() > tol_e || (q.beta - s.beta).abs() < 1e-12 {
            continue;
        }
        let t = (sigma * (q.beta - s.beta)).rem_euclid(TAU);
        if t > 1e-9 && t < best.0 {
            best = (t, *q);
        }
    }
    // the first turning point E − U = 0 crossed downward before it
    let limit = best.0;
    let n = 8192;
    let gap = |t: f64| s.energy - u.potential(s.beta + sigma * t);
    let h = limit / n as f64;
    for i in 0..n {
        let (t0, t1) = (i as f64 * h, (i + 1) as f64 * h);
        if gap(t1) < -tol_e {
            let (mut lo, mut hi) = (t0, t1);
            for _ in 0..200 {
                let m = 0.5 * (lo + hi);
                if gap(m) > 0.0 {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            return (0.5 * (lo + hi), OrbitKind::HomoclinicLoop, None);
        }
    }
    let (t, q) = best;
    if (q.beta - s.beta).abs() < 1e-12 {
        (t, OrbitKind::Homoclinic, Some(q))
    } else {
        (t, OrbitKind::Heteroclinic, Some(q))
    }
}

/// Integrate y' = rhs(y) from y0 until g(y) changes sign; returns the dense steps up to the
/// crossing and the crossing time.
fn branch_to_section(
    rhs: impl Fn(&[f64; 2]) -> [f64; 2],
    y0: [f64; 2],
    g: impl Fn(&[f64; 2]) -> f64,
    chunk: f64,
) -> Result<(Vec<DenseStep<2>>, f64)> {
    let max_time = 1e4;
    let mut steps: Vec<DenseStep<2>> = Vec::new();
    let (mut t, mut y) = (0.0, y0);
    while t < max_time {
        let mut fresh = Vec::new();
        y = dopri5(
            |_, x| rhs(x),
            t,
            y,
            t + chunk,
            &ORBIT_TOLERANCES,
            |st| fresh.push(st.clone()),
        )?;
        t += chunk;
        for st in fresh {
            let (ta, tb) = (st.t0, st.t0 + st.h);
            let (ga, gb) = (g(&st.eval(ta)), g(&st.eval(tb)));
            if ga * gb <= 0.0 && ga != 0.0 {
                let (mut lo, mut hi) = (ta, tb);
                for _ in 0..200 {
                    let m = 0.5 * (lo + hi);
                    if g(&st.eval(m)) * ga > 0.0 {
                        lo = m;
                    } else {
                        hi = m;
                    }
                    if hi - lo <= 1e-16 * (1.0 + hi.abs()) {
                        break;
                    }
                }
                steps.push(st);
                return Ok((steps, 0.5 * (lo + hi)));
            }
            steps.push(st);
        }
    }
    Err(Error::NoConvergence(format!(
        "separatrix integration did not reach its middle section within τ = {max_time}"
    )))
}

/// The dense solution at time t (clamped to the covered span).
fn dense_at(steps: &[DenseStep<2>], t: f64) -> [f64; 2] {
    let i = steps
        .partition_point(|s| s.t0 + s.h < t)
        .min(steps.len() - 1);
    steps[i].eval(t)
}

/// A sample spacing fine enough for Melnikov integrals up to `eta_max` on orbits of `u`.
pub fn default_dtau(u: &Unperturbed, eta_max: f64) -> f64 {
    let rate = u.scale().sqrt().max(1.0);
    (0.01 / rate).min(0.2 / eta_max.max(1e-9))
}

/// All homoclinic and heteroclinic orbits of the hyperbolic saddles of `u`, sampled every
/// `dtau` (mirror images (β, −v, −τ) of orbits that pass between saddles are left out: they
/// have the same A and |B|). Error if there is no hyperbolic saddle.
pub fn homoclinic_orbits(u: &Unperturbed, dtau: f64) -> Result<Vec<Orbit>> {
    if !(dtau > 0.0 && dtau.is_finite()) {
        return Err(Error::Input(format!(
            "orbit sample spacing must be > 0, got {dtau}"
        )));
    }
    let u = Unperturbed { c: 0.0, ..*u };
    let all = saddles(&u);
    if all.is_empty() {
        let eqs: Vec<String> = relative_equilibria(&u)
            .iter()
            .map(|e| format!("β = {:.6}: {}", e.beta, e.stability.label()))
            .collect();
        return Err(Error::Input(format!(
            "no hyperbolic saddle (non-degenerate maximum of U) for a = {}, j23 = {}, ρ = {}: \
             Melnikov's method needs one with a homoclinic or heteroclinic orbit; the equilibria are {}",
            u.a,
            u.j23,
            u.rho,
            eqs.join("; ")
        )));
    }
    let mut out = Vec::new();
    for s in &all {
        for sigma in [1.0, -1.0] {
            let (t_end, kind, end) = orbit_end(&u, s, &all, sigma);
            if kind != OrbitKind::HomoclinicLoop && sigma < 0.0 {
                continue; // the mirror of another saddle's (or this one's) rightward orbit
            }
            out.push(orbit(&u, s, sigma, t_end, kind, end, dtau)?);
        }
    }
    Ok(out)
}

/// The most samples one orbit may have (two f64 each: 4 GiB).
pub const MAX_ORBIT_SAMPLES: usize = 1 << 28;

/// Compute one orbit: forward branch from `s`, backward branch from its end, joined at τ = 0.
fn orbit(
    u: &Unperturbed,
    s: &Saddle,
    sigma: f64,
    t_end: f64,
    kind: OrbitKind,
    end: Option<Saddle>,
    dtau: f64,
) -> Result<Orbit> {
    let d = START_OFFSET;
    let loop_ = kind == OrbitKind::HomoclinicLoop;
    let e = end.unwrap_or(*s);
    // unwrapped angle of the end saddle
    let beta_e = if loop_ {
        s.beta
    } else {
        s.beta + sigma * t_end
    };
    let chunk = 2.0 / s.lambda.min(e.lambda).max(1e-3);
    let fwd_rhs = |y: &[f64; 2]| [y[1], u.force(s.beta + y[0])];
    let bwd_rhs = |y: &[f64; 2]| [-y[1], -u.force(beta_e + y[0])];
    let y_fwd = [sigma * d, sigma * s.lambda * d];
    // arriving side: from behind (−σ) for passing orbits, from the same side (σ) for loops
    let side = if loop_ { sigma } else { -sigma };
    let y_bwd = [side * d, -e.lambda * side * d];
    let half = 0.5 * sigma * t_end;
    let (f_steps, f_cross, b_steps, b_cross) = if loop_ {
        let (fs, fc) = branch_to_section(fwd_rhs, y_fwd, |y| y[1], chunk)?;
        let (bs, bc) = branch_to_section(bwd_rhs, y_bwd, |y| y[1], chunk)?;
        (fs, fc, bs, bc)
    } else {
        let (fs, fc) = branch_to_section(fwd_rhs, y_fwd, |y| y[0] - half, chunk)?;
        let (bs, bc) = branch_to_section(bwd_rhs, y_bwd, |y| y[0] + half, chunk)?;
        (fs, fc, bs, bc)
    };
    let samples = (f_cross / dtau).floor() + (b_cross / dtau).floor() + 1.0;
    if samples > MAX_ORBIT_SAMPLES as f64 {
        return Err(Error::Input(format!(
            "the orbit from the saddle at β = {:.6} needs {samples:.3e} samples at spacing \
             {dtau:.3e}, more than {MAX_ORBIT_SAMPLES}; the spacing shrinks as 1/η: lower the \
             largest η",
            s.beta
        )));
    }
    let nf = (f_cross / dtau).floor() as usize;
    let nb = (b_cross / dtau).floor() as usize;
    let mut beta = Vec::with_capacity(nf + nb + 1);
    let mut v = Vec::with_capacity(nf + nb + 1);
    for k in (0..=nf).rev() {
        let y = dense_at(&f_steps, f_cross - k as f64 * dtau);
        beta.push(s.beta + y[0]);
        v.push(y[1]);
    }
    let yb0 = dense_at(&b_steps, b_cross);
    let (bm, vm) = (beta[nf], v[nf]);
    let junction_mismatch = (bm - (beta_e + yb0[0])).abs() + (vm - yb0[1]).abs();
    if junction_mismatch > 1e-6 {
        return Err(Error::NoConvergence(format!(
            "the branches of the orbit from β = {:.6} do not meet at its middle (mismatch {junction_mismatch:.1e}): \
             the saddles' energies agree only to within the tolerance, so this is no exact connection",
            s.beta
        )));
    }
    for k in 1..=nb {
        let y = dense_at(&b_steps, b_cross - k as f64 * dtau);
        beta.push(beta_e + y[0]);
        v.push(y[1]);
    }
    let energy_error = beta
        .iter()
        .zip(&v)
        .map(|(&b, &w)| (0.5 * w * w + u.potential(b) - s.energy).abs())
        .fold(0.0, f64::max);
    Ok(Orbit {
        kind,
        from: s.beta,
        to: if loop_ {
            s.beta + sigma * t_end
        } else {
            beta_e
        },
        direction: sigma,
        energy: s.energy,
        lambda_from: s.lambda,
        lambda_to: e.lambda,
        beta_end_saddle: if loop_ { s.beta } else { e.beta },
        dtau,
        tau0: -(nf as f64) * dtau,
        beta,
        v,
        junction_mismatch,
        energy_error,
    })
}

/// A, Bs, Bc and the threshold (γ/c)_crit = A/|B| of one orbit at one η (paper (5.6)–(5.9)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MelnikovIntegrals {
    pub eta: f64,
    pub a: f64,
    pub bs: f64,
    pub bc: f64,
    /// sqrt(Bs² + Bc²).
    pub b: f64,
    /// A / sqrt(Bs² + Bc²) (infinite when B = 0).
    pub ratio: f64,
}

/// The Melnikov integrals of `orbit` at frequency `eta`: trapezoid rule on the samples plus the
/// linearised tails v ∝ e^{±λτ} beyond the first and last sample.
pub fn melnikov_integrals(orbit: &Orbit, eta: f64) -> MelnikovIntegrals {
    let n = orbit.v.len();
    let h = orbit.dtau;
    let (mut a, mut zc, mut zs) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let w = if k == 0 || k + 1 == n { 0.5 * h } else { h };
        let (vk, bk) = (orbit.v[k], orbit.beta[k]);
        let (s, c) = (eta * orbit.tau(k)).sin_cos();
        let g = vk * bk.sin();
        a += w * vk * vk;
        zc += w * g * c;
        zs += w * g * s;
    }
    // tails: v = v_L e^{λ(τ − τ_L)} before the first sample, v_R e^{−λ'(τ − τ_R)} after the last
    let (tl, tr) = (orbit.tau(0), orbit.tau(n - 1));
    let (vl, vr) = (orbit.v[0], orbit.v[n - 1]);
    let (ll, lr) = (orbit.lambda_from, orbit.lambda_to);
    a += vl * vl / (2.0 * ll) + vr * vr / (2.0 * lr);
    // ∫_{−∞}^{τL} e^{λ(τ−τL)} e^{iητ} dτ = e^{iητL}/(λ + iη); ∫_{τR}^{∞} … = e^{iητR}/(λ' − iη)
    let tail = |amp: f64, t: f64, lam: f64, sgn: f64| {
        let (s, c) = (eta * t).sin_cos();
        let den = lam * lam + eta * eta;
        // (c + i s)(lam − i sgn η)/den
        (
            amp * (c * lam + sgn * s * eta) / den,
            amp * (s * lam - sgn * c * eta) / den,
        )
    };
    let (c1, s1) = tail(vl * orbit.from.sin(), tl, ll, 1.0);
    let (c2, s2) = tail(vr * orbit.beta_end_saddle.sin(), tr, lr, -1.0);
    zc += c1 + c2;
    zs += s1 + s2;
    let b = zc.hypot(zs);
    MelnikovIntegrals {
        eta,
        a,
        bs: zs,
        bc: zc,
        b,
        ratio: if b > 0.0 { a / b } else { f64::INFINITY },
    }
}

/// M(τ0) = −c A + γ (Bs cos ητ0 + Bc sin ητ0) (docs/model.md §4).
pub fn melnikov_function(m: &MelnikovIntegrals, c: f64, gamma: f64, tau0: f64) -> f64 {
    let (s, co) = (m.eta * tau0).sin_cos();
    -c * m.a + gamma * (m.bs * co + m.bc * s)
}

/// A = ∫ |v| dβ = ∫ sqrt(2(H − U(β))) dβ over the orbit's angle range (twice for a loop), by
/// tanh-sinh quadrature: an integral independent of the time integration.
pub fn action_integral(u: &Unperturbed, orbit: &Orbit) -> f64 {
    let gap = |b: f64| (2.0 * (orbit.energy - u.potential(b))).max(0.0).sqrt();
    let (lo, hi) = if orbit.to > orbit.from {
        (orbit.from, orbit.to)
    } else {
        (orbit.to, orbit.from)
    };
    let one_way = tanh_sinh(gap, lo, hi);
    if orbit.kind == OrbitKind::HomoclinicLoop {
        2.0 * one_way
    } else {
        one_way
    }
}

/// ∫_a^b f by the tanh-sinh (double exponential) rule, step 1/64, |t| ≤ 3.2 (Takahasi & Mori 1974).
fn tanh_sinh(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    use std::f64::consts::FRAC_PI_2;
    let half = 0.5 * (b - a);
    let h = 1.0 / 64.0;
    let mut sum = 0.0;
    let m = (3.2 / h) as i64;
    for j in -m..=m {
        let t = j as f64 * h;
        let s = FRAC_PI_2 * t.sinh();
        let ch = s.cosh();
        // 1 − |x| = 1/(e^{|s|} cosh s), computed without cancellation
        let comp = 1.0 / ((s.abs()).exp() * ch);
        let x_from_end = half * comp;
        let w = FRAC_PI_2 * t.cosh() / (ch * ch);
        let point = if s >= 0.0 {
            b - x_from_end
        } else {
            a + x_from_end
        };
        sum += w * f(point);
    }
    sum * h * half
}

/// The closed-form upright separatrix (j23 = 0, k = aρ² > −1): (β0(τ), v0(τ)) with τ = 0 at β = π.
pub fn upright_separatrix(k: f64, tau: f64) -> (f64, f64) {
    let lam = (1.0 + k).sqrt();
    let x = lam * tau;
    let (s, t) = (1.0 / x.cosh(), x.tanh());
    let beta = 2.0 * (lam * s).atan2(-t);
    let v = 2.0 * lam * lam * s / (1.0 + k * s * s);
    (beta, v)
}

/// The arccos form of the same separatrix, β0 = 2 arccos[−tanh(λτ)/sqrt(1 + k sech²(λτ))].
pub fn upright_separatrix_arccos(k: f64, tau: f64) -> f64 {
    let lam = (1.0 + k).sqrt();
    let x = lam * tau;
    let s = 1.0 / x.cosh();
    2.0 * (-x.tanh() / (1.0 + k * s * s).sqrt()).acos()
}

/// A on the upright separatrix: 4λ + 4 asinh(√k)/√k (k > 0), 4λ + 4 arcsin(√−k)/√−k
/// (−1 < k < 0), 8 at k = 0; asinh(√k) = artanh(√k/λ), the same number written with artanh.
pub fn upright_a(k: f64) -> f64 {
    let lam = (1.0 + k).sqrt();
    let ratio = if k > 0.0 {
        k.sqrt().asinh() / k.sqrt()
    } else if k < 0.0 {
        (-k).sqrt().asin() / (-k).sqrt()
    } else {
        1.0
    };
    4.0 * lam + 4.0 * ratio
}

/// The parametrically excited simple pendulum (k = 0): |B| = 2πη²/sinh(πη/2).
pub fn pendulum_b(eta: f64) -> f64 {
    use std::f64::consts::PI;
    2.0 * PI * eta * eta / (0.5 * PI * eta).sinh()
}

/// The parametrically excited simple pendulum (k = 0): (γ/c)_crit = 4 sinh(πη/2)/(πη²).
pub fn pendulum_ratio(eta: f64) -> f64 {
    use std::f64::consts::PI;
    4.0 * (0.5 * PI * eta).sinh() / (PI * eta * eta)
}

/// Melnikov's method here assumes d = 0 and η > 0: the error names the field and says why.
pub fn check_applicable(params: &Params) -> Result<()> {
    params.validate()?;
    if params.d != 0.0 {
        return Err(Error::InvalidParameter {
            field: "d".into(),
            rule:
                "0 for Melnikov's method: it assumes a constant spin rate (paper §5 sets d = 0), \
                   the spin modulation would be a third perturbation that M(τ0) leaves out; \
                   rerun with --set d=0"
                    .into(),
            value: params.d,
        });
    }
    Ok(())
}

fn check_etas(etas: &[f64]) -> Result<()> {
    if etas.is_empty() {
        return Err(Error::Input("no η values given".into()));
    }
    for &eta in etas {
        if !(eta > 0.0 && eta.is_finite()) {
            return Err(Error::InvalidParameter {
                field: "eta".into(),
                rule: "> 0 (the vibration frequency of the Melnikov threshold)".into(),
                value: eta,
            });
        }
    }
    Ok(())
}

/// One orbit's threshold curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrbitCurve {
    pub label: String,
    pub kind: OrbitKind,
    pub from: f64,
    pub to: f64,
    pub energy: f64,
    /// A (independent of η) and its cross-check ∫|v| dβ by quadrature.
    pub a: f64,
    pub a_quadrature: f64,
    pub junction_mismatch: f64,
    pub energy_error: f64,
    pub has_mirror: bool,
    pub points: Vec<MelnikovIntegrals>,
}

/// The Melnikov threshold curves of every orbit over `etas`, and their minimum.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThresholdCurves {
    pub etas: Vec<f64>,
    pub c: f64,
    pub orbits: Vec<OrbitCurve>,
    /// min over orbits of A/|B| at each η: the threshold (γ/c)_crit of the system.
    pub min_ratio: Vec<f64>,
}

/// Thresholds (γ/c)_crit(η) = A/sqrt(Bs² + Bc²) for every orbit of `params` (d must be 0).
pub fn threshold_curves(params: &Params, etas: &[f64]) -> Result<ThresholdCurves> {
    check_applicable(params)?;
    check_etas(etas)?;
    let u = Unperturbed::from_params(params)?;
    let eta_max = etas.iter().copied().fold(0.0, f64::max);
    let orbits = homoclinic_orbits(&u, default_dtau(&u, eta_max))?;
    let curves: Vec<OrbitCurve> = orbits
        .iter()
        .map(|o| {
            let points: Vec<MelnikovIntegrals> =
                etas.iter().map(|&e| melnikov_integrals(o, e)).collect();
            OrbitCurve {
                label: o.label(),
                kind: o.kind,
                from: o.from,
                to: o.to,
                energy: o.energy,
                a: points[0].a,
                a_quadrature: action_integral(&u, o),
                junction_mismatch: o.junction_mismatch,
                energy_error: o.energy_error,
                has_mirror: o.has_mirror(),
                points,
            }
        })
        .collect();
    let min_ratio = (0..etas.len())
        .map(|i| {
            curves
                .iter()
                .map(|c| c.points[i].ratio)
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    Ok(ThresholdCurves {
        etas: etas.to_vec(),
        c: params.c,
        orbits: curves,
        min_ratio,
    })
}

/// The smallest threshold (γ/c)_crit at one η and the orbit that gives it (None if every B = 0).
pub fn threshold_at(params: &Params, eta: f64) -> Result<Option<(f64, String)>> {
    let t = threshold_curves(params, &[eta])?;
    Ok(t.orbits
        .iter()
        .map(|o| (o.points[0].ratio, o.label.clone()))
        .filter(|(r, _)| r.is_finite())
        .min_by(|p, q| p.0.total_cmp(&q.0)))
}
