//! Variable-structure (sliding-mode) control (Slotine & Li, *Applied Nonlinear Control*, ch. 7;
//! paper §12 with the sign typo of MODEL.md §2 item 6 corrected). With the tracking error
//! e = βd − β (wrapped to (−π, π] by default, MODEL.md §5) and the surface s = e' + λe,
//!
//! ```text
//! u = βd'' − f̂(τ, β, v) + λ e' + (F + η) sat(s/Φ)      (sgn(s) when Φ = 0)
//! ```
//!
//! gives s' = −(f − f̂) − (F + η) sat(s/Φ), so s s' ≤ −η|s| outside the boundary layer |s| ≤ Φ
//! whenever |f − f̂| ≤ F: |s| reaches the layer within |s(0)|/η and stays, and then
//! |e| ≤ Φ/λ up to a transient decaying like e^{−λτ}. f̂ is the model's own right-hand side
//! with c, γ and ρ all off by the relative `model_error`, so the robustness is real.

use crate::control::spec::{ControlSpec, Difference};
use crate::control::target::Target;
use crate::error::Result;
use crate::integrate::Torque;
use crate::model::{Model, Params};

/// The sliding-mode law.
#[derive(Debug, Clone)]
pub struct SlidingMode {
    /// Surface slope λ > 0.
    pub lambda: f64,
    /// Reaching gain η > 0.
    pub eta: f64,
    /// Bound F on |f − f̂|.
    pub f_bound: f64,
    /// Boundary layer thickness Φ (0: sgn).
    pub phi: f64,
    /// The controller's model f̂.
    pub fhat: Model,
    pub target: Target,
    pub difference: Difference,
}

/// The parameters of the controller's model: c, γ and ρ scaled by (1 + error).
pub fn perturbed_params(p: &Params, error: f64) -> Params {
    let mut q = *p;
    q.c *= 1.0 + error;
    q.gamma *= 1.0 + error;
    q.rho *= 1.0 + error;
    q
}

/// sat(x) = x on [−1, 1], sgn(x) outside.
#[inline(always)]
pub fn sat(x: f64) -> f64 {
    x.clamp(-1.0, 1.0)
}

impl SlidingMode {
    /// The law of `spec` (λ, η, F, Φ, difference) for `model`, with f̂ off by
    /// `spec.model_error`.
    pub fn new(model: &Model, spec: &ControlSpec, target: Target) -> Result<Self> {
        Ok(SlidingMode {
            lambda: spec.lambda,
            eta: spec.eta,
            f_bound: spec.f_bound,
            phi: spec.phi,
            fhat: Model::new(perturbed_params(&model.params, spec.model_error))?,
            target,
            difference: spec.difference,
        })
    }

    /// (e, e', s) at (τ, β, v): e = βd − β, s = e' + λe (equation (12.6)).
    #[inline(always)]
    pub fn surface(&self, tau: f64, beta: f64, v: f64) -> (f64, f64, f64, f64) {
        let [bd, vd, ad] = self.target.eval(tau);
        let e = self.difference.apply(bd - beta);
        let ed = vd - v;
        (e, ed, ed + self.lambda * e, ad)
    }

    /// The switching term sat(s/Φ), or sgn(s) without a boundary layer.
    #[inline(always)]
    pub fn switching(&self, s: f64) -> f64 {
        if self.phi > 0.0 {
            sat(s / self.phi)
        } else if s > 0.0 {
            1.0
        } else if s < 0.0 {
            -1.0
        } else {
            0.0
        }
    }
}

impl Torque for SlidingMode {
    /// u = βd'' − f̂ + λe' + (F + η) sat(s/Φ) (MODEL.md §2 item 6).
    #[inline]
    fn torque(&self, tau: f64, beta: f64, v: f64) -> f64 {
        let (_e, ed, s, ad) = self.surface(tau, beta, v);
        ad - self.fhat.f(tau, beta, v)
            + self.lambda * ed
            + (self.f_bound + self.eta) * self.switching(s)
    }
}
