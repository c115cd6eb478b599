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

/// Physical parameters, named as in docs/model.md §1 (inertia in any unit: only ratios to `j11` matter).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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

/// The names `--set` and presets accept for [`Params`], in display order.
pub const PARAM_NAMES: [&str; 12] = [
    "j11", "j22", "j33", "j12", "j13", "j23", "c", "rho", "d", "eta", "eta_s", "gamma",
];

impl Params {
    /// Value of a parameter by its docs/model.md name.
    pub fn get(&self, name: &str) -> Option<f64> {
        Some(match name {
            "j11" => self.j11,
            "j22" => self.j22,
            "j33" => self.j33,
            "j12" => self.j12,
            "j13" => self.j13,
            "j23" => self.j23,
            "c" => self.c,
            "rho" => self.rho,
            "d" => self.d,
            "eta" => self.eta,
            "eta_s" => self.eta_s,
            "gamma" => self.gamma,
            _ => return None,
        })
    }

    /// Mutable access to a parameter by its docs/model.md name.
    pub fn get_mut(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "j11" => &mut self.j11,
            "j22" => &mut self.j22,
            "j33" => &mut self.j33,
            "j12" => &mut self.j12,
            "j13" => &mut self.j13,
            "j23" => &mut self.j23,
            "c" => &mut self.c,
            "rho" => &mut self.rho,
            "d" => &mut self.d,
            "eta" => &mut self.eta,
            "eta_s" => &mut self.eta_s,
            "gamma" => &mut self.gamma,
            _ => return None,
        })
    }

    /// Set a parameter by name, keeping equation (2.7): while η_s = η, setting `eta` moves
    /// `eta_s` with it (set `eta_s` afterwards to break the tie). Returns false for an unknown
    /// name.
    pub fn set(&mut self, name: &str, value: f64) -> bool {
        if name == "eta" && self.eta_s == self.eta {
            self.eta_s = value;
        }
        match self.get_mut(name) {
            Some(slot) => {
                *slot = value;
                true
            }
            None => false,
        }
    }

    /// Check every rule; the error names the first field that breaks one.
    pub fn validate(&self) -> Result<()> {
        for name in PARAM_NAMES {
            let value = self.get(name).unwrap_or(f64::NAN);
            if !value.is_finite() {
                return Err(invalid(name, "a finite number", value));
            }
        }
        if self.j11 <= 0.0 {
            return Err(invalid("j11", "> 0", self.j11));
        }
        // Inertia tensor with the products entering as −J_ij (the paper's T = ½ ωᵀ J ω with
        // b(β) = J12 sin β + J13 cos β appearing as −b α̇ β̇): positive definite by Sylvester.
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
        if self.c < 0.0 {
            return Err(invalid("c", ">= 0", self.c));
        }
        if !(0.0..1.0).contains(&self.d) {
            return Err(invalid("d", "in [0, 1)", self.d));
        }
        if self.eta <= 0.0 {
            return Err(invalid("eta", "> 0", self.eta));
        }
        if self.eta_s <= 0.0 {
            return Err(invalid("eta_s", "> 0", self.eta_s));
        }
        if self.gamma < 0.0 {
            return Err(invalid("gamma", ">= 0", self.gamma));
        }
        Ok(())
    }

    /// a = (j22 − j33)/j11.
    pub fn a(&self) -> f64 {
        (self.j22 - self.j33) / self.j11
    }
}

fn invalid(field: &str, rule: &str, value: f64) -> Error {
    Error::InvalidParameter {
        field: field.into(),
        rule: rule.into(),
        value,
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
