//! Second periodic torque (paper §9 (2), equation (9.1), docs/model.md §5): u = γ2 sin(Ωτ) with
//! Ω ≠ η, a non-feedback control; the paper scans γ2 over [1, 5] (its Figure 8(b)).

use crate::integrate::{Torque, TorqueGradient};

/// u = γ2 sin(Ωτ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicTorque {
    /// Amplitude γ2.
    pub gamma2: f64,
    /// Frequency Ω.
    pub omega: f64,
}

impl Torque for PeriodicTorque {
    #[inline(always)]
    fn torque(&self, tau: f64, _beta: f64, _v: f64) -> f64 {
        self.gamma2 * (self.omega * tau).sin()
    }
}

impl TorqueGradient for PeriodicTorque {
    fn gradient(&self, _tau: f64, _beta: f64, _v: f64) -> [f64; 2] {
        [0.0, 0.0]
    }
}
