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
use crate::integrate::Rk4;
use crate::model::Drive;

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
    /// f(τ, β, v) with the adapted parameter at μ instead of μ0: the c term is −μ v and the
    /// vibration term (1 + μ sin ητ) sin β (docs/model.md §1).
    #[inline(always)]
    pub fn accel(&self, rk: &Rk4, dr: &Drive, tau: f64, beta: f64, v: f64, mu: f64) -> f64 {
        let (sb, cb) = beta.sin_cos();
        let base = rk.model.accel_sc(dr, sb, cb, v);
        base + self.torque_equivalent(rk, dr, tau, sb, v, mu)
    }

    /// f(μ) − f(μ0) given sin β; sin ητ comes from the drive's g = 1 + γ0 sin ητ when γ0 ≠ 0.
    #[inline(always)]
    fn torque_equivalent(&self, rk: &Rk4, dr: &Drive, tau: f64, sb: f64, v: f64, mu: f64) -> f64 {
        let dmu = mu - self.nominal;
        match self.parameter {
            AdaptedParam::C => -dmu * v,
            AdaptedParam::Gamma => {
                let gamma0 = rk.model.params.gamma;
                let s_eta = if gamma0 != 0.0 {
                    (dr.g - 1.0) / gamma0
                } else {
                    (rk.model.params.eta * tau).sin()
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
        let [d0, d1, d2] = rk.drives(k);
        let (h, t) = (rk.h, rk.tau(k));
        let deriv = |dr: &Drive, tt: f64, s: [f64; 3]| -> [f64; 3] {
            [
                s[1],
                self.accel(rk, dr, tt, s[0], s[1], s[2]),
                self.mu_rate(tt, s[0]),
            ]
        };
        let y = [x[0], x[1], self.mu];
        let add = |s: f64, k: [f64; 3]| [y[0] + s * k[0], y[1] + s * k[1], y[2] + s * k[2]];
        let k1 = deriv(&d0, t, y);
        let k2 = deriv(&d1, t + 0.5 * h, add(0.5 * h, k1));
        let k3 = deriv(&d1, t + 0.5 * h, add(0.5 * h, k2));
        let k4 = deriv(&d2, t + h, add(h, k3));
        let mut yn = [0.0; 3];
        for i in 0..3 {
            yn[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        let u0 = self.torque_equivalent(rk, &d0, t, x[0].sin(), x[1], self.mu);
        self.mu = yn[2].clamp(self.mu_min, self.mu_max);
        ([yn[0], yn[1]], u0)
    }
}
