//! Constant torque (paper §9 (1), docs/model.md §5): u = T0, a non-feedback control that shifts the
//! potential's symmetry; the paper finds T0 = 0.8 turns its chaotic motion into period 8.

use crate::integrate::{Torque, TorqueGradient};

/// u = T0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantTorque {
    pub t0: f64,
}

impl Torque for ConstantTorque {
    #[inline(always)]
    fn torque(&self, _tau: f64, _beta: f64, _v: f64) -> f64 {
        self.t0
    }
}

impl TorqueGradient for ConstantTorque {
    fn gradient(&self, _tau: f64, _beta: f64, _v: f64) -> [f64; 2] {
        [0.0, 0.0]
    }
}
