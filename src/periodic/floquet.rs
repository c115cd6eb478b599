//! Floquet stability of a periodic orbit (docs/model.md §4; Nayfeh & Balachandran, *Applied
//! Nonlinear Dynamics*, §7.1–7.4; Seydel, *Practical Bifurcation and Stability Analysis*, §7.4).
//!
//! The monodromy matrix Φ(T) solves the variational equation W' = A(τ) W, W(0) = I along the
//! orbit, A = [[0, 1], [∂f/∂β(τ, β(τ)), −c]] (docs/model.md §1, "Jacobian"). Its eigenvalues are the
//! Floquet multipliers. Liouville's formula fixes det Φ(T) = exp(∫ tr A) = e^{−c T}: a check of
//! the integration. A real multiplier through +1 is a fold (cyclic fold), through −1 a period
//! doubling, a complex pair through the unit circle a Neimark–Sacker bifurcation. Here the
//! pair's modulus is always √det = e^{−cT/2}, so with damping c > 0 a Neimark–Sacker
//! bifurcation cannot happen in this model; it is still detected if it ever does (c = 0 is
//! conservative: the pair sits on the circle).

use rustfft::num_complex::Complex64;

use crate::integrate::{Rhs, Rk4, Stage};
use crate::model::Model;
use crate::periodic::ihb::HbOrbit;

/// A 2×2 monodromy matrix, row-major: rows δβ, δv; columns the two tangent vectors.
pub type Monodromy = [[f64; 2]; 2];

/// How an orbit loses (or has) stability.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stability {
    /// All multipliers inside the unit circle.
    Stable,
    /// A real multiplier > 1 (saddle): the side of a fold.
    UnstableSaddle,
    /// A real multiplier < −1 (flip saddle): beyond a period doubling.
    UnstableFlip,
    /// A complex pair outside the unit circle: beyond a Neimark–Sacker bifurcation.
    UnstableFocus,
}

impl Stability {
    pub fn is_stable(self) -> bool {
        self == Stability::Stable
    }

    pub fn label(self) -> &'static str {
        match self {
            Stability::Stable => "stable",
            Stability::UnstableSaddle => "unstable (multiplier > +1)",
            Stability::UnstableFlip => "unstable (multiplier < -1)",
            Stability::UnstableFocus => "unstable (complex pair outside the unit circle)",
        }
    }
}

/// Floquet multipliers of one orbit and the checks that go with them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Floquet {
    pub monodromy: Monodromy,
    /// The two multipliers, real ones sorted by decreasing modulus.
    pub multipliers: [Complex64; 2],
    /// Period T the monodromy spans.
    pub period: f64,
    /// e^{−c T}, what det Φ must equal (Liouville).
    pub det_expected: f64,
    /// |det Φ − e^{−cT}| / e^{−cT}.
    pub det_error: f64,
    pub stability: Stability,
}

impl Floquet {
    /// Multipliers and stability from a monodromy matrix over period T with damping c.
    pub fn from_monodromy(m: Monodromy, c: f64, period: f64) -> Self {
        let tr = m[0][0] + m[1][1];
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let disc = 0.25 * tr * tr - det;
        let multipliers = if disc >= 0.0 {
            let s = disc.sqrt();
            // stable formula: the larger-modulus root first, the other from det
            let big = 0.5 * tr + s.copysign(tr);
            let small = if big != 0.0 { det / big } else { 0.5 * tr - s };
            [Complex64::new(big, 0.0), Complex64::new(small, 0.0)]
        } else {
            let s = (-disc).sqrt();
            [Complex64::new(0.5 * tr, s), Complex64::new(0.5 * tr, -s)]
        };
        let det_expected = (-c * period).exp();
        let stability = classify(&multipliers);
        Floquet {
            monodromy: m,
            multipliers,
            period,
            det_expected,
            det_error: (det - det_expected).abs() / det_expected,
            stability,
        }
    }

    /// det Φ = μ1 μ2.
    pub fn det(&self) -> f64 {
        let m = &self.monodromy;
        m[0][0] * m[1][1] - m[0][1] * m[1][0]
    }

    /// tr Φ = μ1 + μ2.
    pub fn trace(&self) -> f64 {
        self.monodromy[0][0] + self.monodromy[1][1]
    }

    /// Fold test function det(Φ − I) = (1 − μ1)(1 − μ2): changes sign where a real multiplier
    /// crosses +1.
    pub fn fold_test(&self) -> f64 {
        1.0 - self.trace() + self.det()
    }

    /// Period-doubling test function det(Φ + I) = (1 + μ1)(1 + μ2): changes sign where a real
    /// multiplier crosses −1.
    pub fn flip_test(&self) -> f64 {
        1.0 + self.trace() + self.det()
    }

    /// Neimark–Sacker test function det Φ − 1 = |μ|² − 1 while the multipliers are complex
    /// (None when they are real).
    pub fn neimark_sacker_test(&self) -> Option<f64> {
        (self.multipliers[0].im != 0.0).then(|| self.det() - 1.0)
    }

    /// Largest modulus of the multipliers.
    pub fn spectral_radius(&self) -> f64 {
        self.multipliers[0].norm().max(self.multipliers[1].norm())
    }
}

fn classify(mu: &[Complex64; 2]) -> Stability {
    if mu[0].im != 0.0 {
        return if mu[0].norm() > 1.0 {
            Stability::UnstableFocus
        } else {
            Stability::Stable
        };
    }
    let (a, b) = (mu[0].re, mu[1].re);
    if a > 1.0 || b > 1.0 {
        Stability::UnstableSaddle
    } else if a < -1.0 || b < -1.0 {
        Stability::UnstableFlip
    } else {
        Stability::Stable
    }
}

/// Default RK4 steps per drive period Ts for the variational equation.
pub const FLOQUET_STEPS_PER_PERIOD: usize = 1000;

/// The variational equation along a given orbit β(τ): W' = [[0, 1], [∂f/∂β(τ, β(τ)), −c]] W,
/// W row-major (w00, w01, w10, w11). sin β and cos β of the orbit are tabulated on the
/// half-step grid of the stepper that integrates it (the orbit is evaluated twice per step).
struct AlongOrbit<'a> {
    model: &'a Model,
    /// (sin β, cos β) at τ0 + i h/2.
    sc: Vec<(f64, f64)>,
}

impl Rhs for AlongOrbit<'_> {
    type State = [f64; 4];

    #[inline(always)]
    fn deriv(&self, s: &Stage, w: &[f64; 4]) -> [f64; 4] {
        let (sb, cb) = self.sc[2 * s.k as usize + s.index];
        let p = self.model.df_dbeta_sc(s.drive, sb, cb);
        let c = self.model.params.c;
        [w[2], w[3], p * w[0] - c * w[2], p * w[1] - c * w[3]]
    }
}

/// Monodromy matrix of the variational equation along β(τ) (any function of τ giving β) over
/// [τ0, τ0 + T], integrated by the RK4 stepper with `steps` equal steps, W(τ0) = I.
pub fn monodromy_along(
    model: &Model,
    beta: impl Fn(f64) -> f64,
    tau0: f64,
    period: f64,
    steps: usize,
) -> Monodromy {
    let rk = Rk4::over(*model, tau0, period, steps);
    let sc = (0..=2 * rk.steps_per_period)
        .map(|i| beta(tau0 + 0.5 * rk.h * i as f64).sin_cos())
        .collect();
    let rhs = AlongOrbit { model, sc };
    let mut w = [1.0, 0.0, 0.0, 1.0];
    for k in 0..rk.steps_per_period as u64 {
        w = rk.step_with(k, w, &rhs);
    }
    [[w[0], w[1]], [w[2], w[3]]]
}

/// Floquet multipliers of a harmonic-balance orbit: the variational equation integrated along
/// the series β(τ) with `steps_per_period` RK4 steps per drive period Ts.
pub fn floquet_hb(model: &Model, orbit: &HbOrbit, steps_per_period: usize) -> Floquet {
    let periods = (orbit.period / model.drive_period()).round().max(1.0) as usize;
    let m = monodromy_along(
        model,
        |tau| orbit.state(tau)[0],
        0.0,
        orbit.period,
        steps_per_period * periods,
    );
    Floquet::from_monodromy(m, model.params.c, orbit.period)
}

/// The Floquet eigenvector of the multiplier nearest −1 (for a branch switch at a period
/// doubling): the initial (δβ, δv) whose solution is anti-periodic over T.
pub fn flip_eigenvector(f: &Floquet) -> Option<[f64; 2]> {
    if f.multipliers[0].im != 0.0 {
        return None;
    }
    let mu = if (f.multipliers[0].re + 1.0).abs() < (f.multipliers[1].re + 1.0).abs() {
        f.multipliers[0].re
    } else {
        f.multipliers[1].re
    };
    let m = &f.monodromy;
    // (Φ − μ I) x = 0: use the row with the larger entries
    let (a, b) = (m[0][0] - mu, m[0][1]);
    let (c, d) = (m[1][0], m[1][1] - mu);
    let x = if a.hypot(b) >= c.hypot(d) {
        [-b, a]
    } else {
        [-d, c]
    };
    let n = x[0].hypot(x[1]);
    (n > 0.0).then(|| [x[0] / n, x[1] / n])
}
