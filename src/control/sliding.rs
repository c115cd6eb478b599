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

use std::cell::Cell;

use crate::control::spec::{ControlSpec, Difference};
use crate::control::target::Target;
use crate::error::Result;
use crate::integrate::{Rhs, Rk4, Section, Stage, Torque, TorqueGradient};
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

    /// f and u at one stage from the true and the controller's drive coefficients (one
    /// sin/cos of β for both models).
    #[inline(always)]
    fn accel_and_torque(
        &self,
        model: &Model,
        dr: &Drive,
        dr_hat: &Drive,
        tau: f64,
        beta: f64,
        v: f64,
    ) -> (f64, f64) {
        let (sb, cb) = beta.sin_cos();
        let f = model.accel_sc(dr, sb, cb, v);
        let fhat = self.fhat.accel_sc(dr_hat, sb, cb, v);
        let (_e, ed, s, ad) = self.surface(tau, beta, v);
        let u = ad - fhat + self.lambda * ed + (self.f_bound + self.eta) * self.switching(s);
        (f, u)
    }

    /// One RK4 step of the controlled pendulum from grid step `k` of `rk`, the control on for
    /// τ ≥ `start` (the pendulum with this law as the torque, but with f̂'s drive tabulated
    /// too). Returns the new state and u at the step start.
    #[inline(always)]
    pub fn step(&self, rk: &Rk4, k: u64, x: [f64; 2], start: f64) -> ([f64; 2], f64) {
        let system = SlidingStep {
            law: self,
            model: &rk.model,
            drive_hat: self.fhat_grid.drives(k),
            start,
            u0: Cell::new(0.0),
        };
        let xn = rk.step_with(k, x, &system);
        (xn, system.u0.get())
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

/// One step of the pendulum under sliding-mode control: x' = (v, f + u) with u from f̂'s own
/// tabulated drive; u at the start of the step is kept for the effort meter.
struct SlidingStep<'a> {
    law: &'a SlidingMode,
    model: &'a Model,
    drive_hat: [Drive; 3],
    start: f64,
    u0: Cell<f64>,
}

impl Rhs for SlidingStep<'_> {
    type State = [f64; 2];

    #[inline(always)]
    fn deriv(&self, s: &Stage, x: &[f64; 2]) -> [f64; 2] {
        let (b, v) = (x[0], x[1]);
        let dh = &self.drive_hat[s.index];
        let (f, u) = self
            .law
            .accel_and_torque(self.model, s.drive, dh, s.tau, b, v);
        let u = if s.tau >= self.start { u } else { 0.0 };
        if s.index == 0 {
            self.u0.set(u);
        }
        [v, f + u]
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
        let layer = if self.phi > 0.0 && s.abs() < self.phi {
            (self.f_bound + self.eta) / self.phi
        } else {
            0.0
        };
        [
            -self.fhat.df_dbeta(tau, beta) - self.lambda * layer,
            self.fhat.params.c - self.lambda - layer,
        ]
    }
}
