//! Adaptive control (Huberman & Lumer 1990; Sinha, Ramaswamy & Rao 1990; paper §11,
//! equation (11.2), docs/model.md §5): a parameter μ of the model (the damping c or the vibration
//! amplitude γ) becomes a state variable driven by the error of β from a target βs,
//!
//! ```text
//! μ' = −ζ · (β − βs(τ)),
//! ```
//!
//! the sign chosen so that a positive ζ is restoring for the preset's parameter (choose the sign
//! of ζ per parameter). The error is wrapped to (−π, π] by default (docs/model.md §5). μ is kept in
//! [mu_min, mu_max] (default: the parameter's physical range, c ≥ 0 and γ ≥ 0).
//! The control effort reported is the torque equivalent of the parameter change,
//! u = f(τ, β, v; μ) − f(τ, β, v; μ0).

use crate::control::spec::{AdaptedParam, Difference};
use crate::control::target::Target;
use crate::integrate::{Rhs, Rk4, Stage};
use crate::model::{Drive, Model};

/// The adaptive law and its state μ.
#[derive(Debug, Clone)]
pub struct AdaptiveControl {
    pub parameter: AdaptedParam,
    /// Stiffness ζ.
    pub zeta: f64,
    /// The parameter's value in the model, μ0.
    pub nominal: f64,
    /// The current μ.
    pub mu: f64,
    pub mu_min: f64,
    pub mu_max: f64,
    pub target: Target,
    pub difference: Difference,
    /// Adaptation on for τ ≥ start.
    pub start: f64,
}

impl AdaptiveControl {
    /// f(μ) − f(μ0) given sin β: the c term is −(μ − μ0) v, the vibration term
    /// (μ − μ0) sin ητ sin β (docs/model.md §1); sin ητ comes from the drive's g = 1 + γ0 sin ητ
    /// when γ0 ≠ 0.
    #[inline(always)]
    fn torque_equivalent(
        &self,
        model: &Model,
        dr: &Drive,
        tau: f64,
        sb: f64,
        v: f64,
        mu: f64,
    ) -> f64 {
        let dmu = mu - self.nominal;
        match self.parameter {
            AdaptedParam::C => -dmu * v,
            AdaptedParam::Gamma => {
                let gamma0 = model.params.gamma;
                let s_eta = if gamma0 != 0.0 {
                    (dr.g - 1.0) / gamma0
                } else {
                    (model.params.eta * tau).sin()
                };
                dmu * s_eta * sb
            }
        }
    }

    /// μ' = −ζ (β − βs(τ)) when on (equation (11.2)), 0 before `start`.
    #[inline(always)]
    pub fn mu_rate(&self, tau: f64, beta: f64) -> f64 {
        if tau < self.start {
            0.0
        } else {
            -self.zeta * self.difference.apply(beta - self.target.eval(tau)[0])
        }
    }

    /// One RK4 step of (β, v, μ) from grid step `k`; μ is then kept within its bounds.
    /// Returns the new state and the equivalent torque at the step start.
    pub fn step(&mut self, rk: &Rk4, k: u64, x: [f64; 2]) -> ([f64; 2], f64) {
        let model = &rk.model;
        let system = AdaptiveSystem { law: self, model };
        let yn = rk.step_with(k, [x[0], x[1], self.mu], &system);
        let (d0, t) = (rk.drives(k)[0], rk.tau(k));
        let u0 = self.torque_equivalent(model, &d0, t, x[0].sin(), x[1], self.mu);
        self.mu = yn[2].clamp(self.mu_min, self.mu_max);
        ([yn[0], yn[1]], u0)
    }
}

/// The pendulum with the adapted parameter as a third state variable, y = (β, v, μ):
/// β' = v, v' = f(τ, β, v; μ), μ' = −ζ (β − βs) (equation (11.2), docs/model.md §5).
struct AdaptiveSystem<'a> {
    law: &'a AdaptiveControl,
    model: &'a Model,
}

impl Rhs for AdaptiveSystem<'_> {
    type State = [f64; 3];

    #[inline(always)]
    fn deriv(&self, s: &Stage, y: &[f64; 3]) -> [f64; 3] {
        let (b, v, mu) = (y[0], y[1], y[2]);
        let (sb, cb) = b.sin_cos();
        let f = self.model.accel_sc(s.drive, sb, cb, v)
            + self
                .law
                .torque_equivalent(self.model, s.drive, s.tau, sb, v, mu);
        [v, f, self.law.mu_rate(s.tau, b)]
    }
}
