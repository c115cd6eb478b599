//! Variable-structure (sliding-mode) control (Slotine & Li, *Applied Nonlinear Control*, ch. 7;
//! paper §12 with the sign typo of docs/model.md §2 item 6 corrected). With the tracking error
//! e = βd − β (wrapped to (−π, π] by default, docs/model.md §5) and the surface s = e' + λe,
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
use crate::integrate::{Rk4, Section, Torque, TorqueGradient};
use crate::model::{Drive, Model, Params};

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
    /// f̂'s drive tabulated on the run's grid (its `model` is f̂).
    fhat_grid: Rk4,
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
    /// The law of `spec` (λ, η, F, Φ, difference) for the run on `rk` (built with `section`),
    /// with f̂ off by `spec.model_error`.
    pub fn new(rk: &Rk4, section: Section, spec: &ControlSpec, target: Target) -> Result<Self> {
        let fhat = Model::new(perturbed_params(&rk.model.params, spec.model_error))?;
        Ok(SlidingMode {
            lambda: spec.lambda,
            eta: spec.eta,
            f_bound: spec.f_bound,
            phi: spec.phi,
            fhat,
            fhat_grid: Rk4::new(fhat, section, rk.steps_per_period, rk.tau0),
            target,
            difference: spec.difference,
        })
    }

    /// f̂'s drive at the start, middle and end of grid step `k` (tabulated on the run's grid).
    #[inline(always)]
    pub fn drive_hat(&self, k: u64) -> [Drive; 3] {
        self.fhat_grid.drives(k)
    }

    /// u and the surface s from the target (βd, βd', βd'') at the stage, f̂ there and the state:
    /// u = βd'' − f̂ + λe' + (F + η) sat(s/Φ) (equation (12.6) with the sign of docs/model.md
    /// §2 item 6).
    #[inline(always)]
    pub fn torque_from(&self, [bd, vd, ad]: [f64; 3], fhat: f64, x: [f64; 2]) -> (f64, f64) {
        let e = self.difference.apply(bd - x[0]);
        let ed = vd - x[1];
        let s = ed + self.lambda * e;
        let u = ad - fhat + self.lambda * ed + (self.f_bound + self.eta) * self.switching(s);
        (u, s)
    }

    /// K/Φ inside the boundary layer |s| < Φ (the slope of the switching term there), 0
    /// outside it and for sgn.
    #[inline(always)]
    pub fn layer_gain(&self, s: f64) -> f64 {
        if self.phi > 0.0 && s.abs() < self.phi {
            (self.f_bound + self.eta) / self.phi
        } else {
            0.0
        }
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
    /// u = βd'' − f̂ + λe' + (F + η) sat(s/Φ) (docs/model.md §2 item 6).
    #[inline]
    fn torque(&self, tau: f64, beta: f64, v: f64) -> f64 {
        let (_e, ed, s, ad) = self.surface(tau, beta, v);
        ad - self.fhat.f(tau, beta, v)
            + self.lambda * ed
            + (self.f_bound + self.eta) * self.switching(s)
    }
}

impl TorqueGradient for SlidingMode {
    /// With e = βd − β (∂e/∂β = −1) and s = e' + λe: ∂u/∂β = −∂f̂/∂β − λ K/Φ and
    /// ∂u/∂v = ĉ − λ − K/Φ inside the boundary layer (K = F + η); outside it (and for sgn)
    /// the switching term is locally constant.
    fn gradient(&self, tau: f64, beta: f64, v: f64) -> [f64; 2] {
        let (_e, _ed, s, _ad) = self.surface(tau, beta, v);
        let layer = self.layer_gain(s);
        [
            -self.fhat.df_dbeta(tau, beta) - self.lambda * layer,
            self.fhat.params.c - self.lambda - layer,
        ]
    }
}
