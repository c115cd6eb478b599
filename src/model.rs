//! The equation of motion of the pendulum on a spinning, vibrating support (docs/model.md §1).
//!
//! Dimensionless time τ = ωn t, state x = (β, v), v = β'. The paper's equations (2.7)
//! (η_s = η) and (2.8) (η_s ≠ η) are one right-hand side here:
//!
//! ```text
//! β'' = ρ η_s d cos(η_s τ) b(β) + ½ Z(β) α1(τ)² − c v + (1 + γ sin ητ) sin β + u
//! b(β) = j12 sin β + j13 cos β,  Z(β) = a sin 2β − 2 j23 cos 2β,  α1 = ρ (1 + d sin η_s τ)
//! ```

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::registry::{self, ModelParam, ParamId};

/// Physical parameters, named as in docs/model.md §1 (inertia in any unit: only ratios to `j11` matter).
/// Their names, symbols and rules are the entries of [`registry::MODEL`]. `Default` is all zeros:
/// a blank to fill, not a valid model.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Params {
    pub j11: f64,
    pub j22: f64,
    pub j33: f64,
    pub j12: f64,
    pub j13: f64,
    pub j23: f64,
    /// Damping C/(J11 ωn).
    pub c: f64,
    /// Spin rate ω0/ωn.
    pub rho: f64,
    /// Relative modulation of the spin rate, 0 ≤ d < 1.
    pub d: f64,
    /// Vibration frequency ω/ωn.
    pub eta: f64,
    /// Spin-modulation frequency ωs/ωn (equation (2.7) is eta_s = eta).
    pub eta_s: f64,
    /// Vibration amplitude: support acceleration over g0 (γ ≥ 0).
    pub gamma: f64,
}

/// The names `--set` and presets accept for [`Params`], in the order of the docs (a view of
/// [`registry::MODEL`]).
pub const PARAM_NAMES: [&str; 12] = registry::model_names(ModelParam::ALL);

impl Params {
    /// Mutable access to a parameter: the one table of the fields.
    pub fn value_mut(&mut self, p: ModelParam) -> &mut f64 {
        match p {
            ModelParam::J11 => &mut self.j11,
            ModelParam::J22 => &mut self.j22,
            ModelParam::J33 => &mut self.j33,
            ModelParam::J12 => &mut self.j12,
            ModelParam::J13 => &mut self.j13,
            ModelParam::J23 => &mut self.j23,
            ModelParam::C => &mut self.c,
            ModelParam::Rho => &mut self.rho,
            ModelParam::D => &mut self.d,
            ModelParam::Eta => &mut self.eta,
            ModelParam::EtaS => &mut self.eta_s,
            ModelParam::Gamma => &mut self.gamma,
        }
    }

    /// The value of a parameter.
    pub fn value(&self, p: ModelParam) -> f64 {
        // `Params` is `Copy`: read through the field table of a copy
        let mut copy = *self;
        *copy.value_mut(p)
    }

    /// Value of a parameter by its docs/model.md name.
    pub fn get(&self, name: &str) -> Option<f64> {
        ModelParam::parse(name).map(|p| self.value(p))
    }

    /// Mutable access to a parameter by its docs/model.md name.
    pub fn get_mut(&mut self, name: &str) -> Option<&mut f64> {
        ModelParam::parse(name).map(|p| self.value_mut(p))
    }

    /// Set a parameter as `--set` does, keeping equation (2.7): while η_s = η, setting `eta`
    /// moves `eta_s` with it (set `eta_s` afterwards to break the tie).
    pub fn set(&mut self, p: ModelParam, value: f64) {
        if p == ModelParam::Eta && self.eta_s == self.eta {
            self.eta_s = value;
        }
        *self.value_mut(p) = value;
    }

    /// Check every rule of [`registry::MODEL`]: first that every value is finite, then each
    /// entry's rule, with the inertia tensor positive definite after its six entries. The error
    /// names the first field that breaks one.
    pub fn validate(&self) -> Result<()> {
        let value = |id: ParamId| match id {
            ParamId::Model(p) => Some(self.value(p)),
            _ => None,
        };
        registry::check_finite(&registry::MODEL, value)?;
        let (inertia, rest) = registry::MODEL.split_at(6);
        registry::check_rules(inertia, value)?;
        self.check_inertia()?;
        registry::check_rules(rest, value)
    }

    /// The inertia tensor with the products entering as −J_ij (the paper's T = ½ ωᵀ J ω with
    /// b(β) = J12 sin β + J13 cos β appearing as −b α̇ β̇) is positive definite (Sylvester).
    fn check_inertia(&self) -> Result<()> {
        let (j11, j22, j33, j12, j13, j23) =
            (self.j11, self.j22, self.j33, self.j12, self.j13, self.j23);
        let m2 = j11 * j22 - j12 * j12;
        let m3 = j11 * (j22 * j33 - j23 * j23) - j12 * (j12 * j33 + j23 * j13)
            + (-j13) * (j12 * j23 + j22 * j13);
        if j22 <= 0.0 || j33 <= 0.0 || m2 <= 0.0 || m3 <= 0.0 {
            return Err(Error::InvalidParameter {
                field: "inertia tensor (j11 j22 j33 j12 j13 j23)".into(),
                rule: "positive definite (leading minors j11, j11 j22 - j12², det > 0)".into(),
                value: if j22 <= 0.0 {
                    j22
                } else if j33 <= 0.0 {
                    j33
                } else if m2 <= 0.0 {
                    m2
                } else {
                    m3
                },
            });
        }
        Ok(())
    }

    /// a = (j22 − j33)/j11.
    pub fn a(&self) -> f64 {
        (self.j22 - self.j33) / self.j11
    }
}

/// The time-dependent coefficients of f at one instant τ: f = m·b(β) + z·Z(β) − c v + g sin β.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Drive {
    /// g = 1 + γ sin(ητ): gravity with support vibration.
    pub g: f64,
    /// m = ρ η_s d cos(η_s τ): rotation-rate modulation (the α̈ term).
    pub m: f64,
    /// z = ½ α1(τ)², α1 = ρ (1 + d sin η_s τ): centrifugal factor of the spin.
    pub z: f64,
}

/// Validated parameters in the form the right-hand side uses (ratios to J11 precomputed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    pub params: Params,
    /// a = (j22 − j33)/j11.
    pub a: f64,
    /// j12/j11, j13/j11, j23/j11.
    pub j12: f64,
    pub j13: f64,
    pub j23: f64,
}

impl Model {
    /// Validate `params` and precompute the ratios.
    pub fn new(params: Params) -> Result<Self> {
        params.validate()?;
        Ok(Self::new_unchecked(params))
    }

    /// Build without validation (for callers that validated already, e.g. inside sweeps).
    pub fn new_unchecked(params: Params) -> Self {
        Model {
            params,
            a: params.a(),
            j12: params.j12 / params.j11,
            j13: params.j13 / params.j11,
            j23: params.j23 / params.j11,
        }
    }

    /// Drive coefficients at time τ (equations (2.7)/(2.8) with the ρ typo corrected).
    pub fn drive(&self, tau: f64) -> Drive {
        let p = &self.params;
        let (ss, cs) = (p.eta_s * tau).sin_cos();
        let alpha1 = p.rho * (1.0 + p.d * ss);
        Drive {
            g: 1.0 + p.gamma * (p.eta * tau).sin(),
            m: p.rho * p.eta_s * p.d * cs,
            z: 0.5 * alpha1 * alpha1,
        }
    }

    /// f(τ, β, v) given the drive coefficients and sin β, cos β (docs/model.md §1, paper (2.7)/(2.8)).
    #[inline(always)]
    pub fn accel_sc(&self, dr: &Drive, sb: f64, cb: f64, v: f64) -> f64 {
        let b = self.j12 * sb + self.j13 * cb;
        let z = 2.0 * self.a * sb * cb - 2.0 * self.j23 * (cb * cb - sb * sb);
        dr.m * b + dr.z * z - self.params.c * v + dr.g * sb
    }

    /// f(τ, β, v), the uncontrolled angular acceleration (docs/model.md §1).
    #[inline(always)]
    pub fn accel(&self, dr: &Drive, beta: f64, v: f64) -> f64 {
        let (sb, cb) = beta.sin_cos();
        self.accel_sc(dr, sb, cb, v)
    }

    /// f(τ, β, v) at time τ (computes the drive; convenient, slower than the tabulated path).
    pub fn f(&self, tau: f64, beta: f64, v: f64) -> f64 {
        self.accel(&self.drive(tau), beta, v)
    }

    /// ∂f/∂β from sin β, cos β (docs/model.md §1, "Jacobian"); ∂f/∂v = −c.
    #[inline(always)]
    pub fn df_dbeta_sc(&self, dr: &Drive, sb: f64, cb: f64) -> f64 {
        let db = self.j12 * cb - self.j13 * sb;
        // d/dβ of ½ Z(β) α1² = α1² (a cos 2β + 2 j23 sin 2β) = 2z (a cos 2β + 2 j23 sin 2β)
        let dz = 2.0 * (self.a * (cb * cb - sb * sb) + 2.0 * self.j23 * 2.0 * sb * cb);
        dr.m * db + dr.z * dz + dr.g * cb
    }

    /// ∂f/∂β at (τ, β) (docs/model.md §1).
    pub fn df_dbeta(&self, tau: f64, beta: f64) -> f64 {
        let (sb, cb) = beta.sin_cos();
        self.df_dbeta_sc(&self.drive(tau), sb, cb)
    }

    /// The Jacobian of the first-order system x' = (v, f): [[0, 1], [∂f/∂β, −c]].
    pub fn jacobian(&self, tau: f64, beta: f64) -> [[f64; 2]; 2] {
        [[0.0, 1.0], [self.df_dbeta(tau, beta), -self.params.c]]
    }

    /// The Jacobi integral V = ½v² + cos β + ¼ρ²(a cos 2β + 2 j23 sin 2β) (docs/model.md §4, paper §3):
    /// conserved when c = γ = d = 0.
    pub fn jacobi_integral(&self, beta: f64, v: f64) -> f64 {
        0.5 * v * v + self.potential(beta)
    }

    /// The potential part of the Jacobi integral, cos β + ¼ρ²(a cos 2β + 2 j23 sin 2β).
    pub fn potential(&self, beta: f64) -> f64 {
        let r2 = self.params.rho * self.params.rho;
        beta.cos() + 0.25 * r2 * (self.a * (2.0 * beta).cos() + 2.0 * self.j23 * (2.0 * beta).sin())
    }

    /// Drive period Ts = 2π/η.
    pub fn drive_period(&self) -> f64 {
        std::f64::consts::TAU / self.params.eta
    }
}

/// Wrap an angle to (−π, π].
pub fn wrap_angle(beta: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = beta - TAU * ((beta + PI) / TAU).floor();
    // w is in [−π, π); move −π to π
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_range() {
        use std::f64::consts::PI;
        for k in -20..20 {
            let b = 0.3 + k as f64 * 0.77;
            let w = wrap_angle(b);
            assert!(w > -PI && w <= PI, "{b} -> {w}");
            let turns = (b - w) / std::f64::consts::TAU;
            assert!((turns - turns.round()).abs() < 1e-12);
        }
        assert_eq!(wrap_angle(-PI), PI);
        assert_eq!(wrap_angle(PI), PI);
    }
}
