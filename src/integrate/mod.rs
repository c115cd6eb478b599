//! Integrators: fixed-step RK4 on the section grid ([`rk4`]) and the adaptive Dormand–Prince
//! 5(4) reference with dense output ([`dopri`]).

pub mod controlled_ensemble;
pub mod dopri;
pub mod ensemble;
pub mod rhs;
pub mod rk4;
pub mod section;
pub mod simd_math;
pub mod simd_vec;
pub mod tangent_ensemble;

pub use dopri::{dopri5, dopri5_sampled, DenseStep, DopriOptions};
pub use rhs::{NoTorque, Pendulum, Rhs, Stage, StateVector, Tangent, Torque, TorqueGradient};
pub use rk4::{
    check_finite, check_step, check_step_rate, drive_is_tabulated, fastest_rate, Rk4, Section,
    Trajectory, BETA_LIMIT, MAX_SPEED_STEP, MAX_STEP_RATE, MIN_STEP, V_LIMIT,
};

use crate::model::Model;

/// Which integrator a command uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Fixed-step RK4, `steps_per_period` steps per section period (the paper's method).
    #[default]
    Rk4,
    /// Adaptive Dormand–Prince 5(4), rtol 1e-10 (the accuracy reference).
    Dopri,
}

/// The first-order system x' = (v, f(τ, β, v)) for the adaptive integrator ([`Pendulum`]).
pub fn state_rhs(model: &Model) -> impl Fn(f64, &[f64; 2]) -> [f64; 2] + '_ {
    move |t, x| {
        let rhs = Pendulum {
            model,
            torque: NoTorque,
        };
        rhs.deriv(&Stage::at(t, &model.drive(t)), x)
    }
}

/// State and tangent matrix (row-major δβ, δv rows of two tangent columns) for the adaptive
/// integrator: x' = (v, f), W' = J W ([`Tangent`]).
pub fn tangent_rhs(model: &Model) -> impl Fn(f64, &[f64; 6]) -> [f64; 6] + '_ {
    move |t, y| {
        let rhs = Tangent {
            model,
            law: NoTorque,
        };
        rhs.deriv(&Stage::at(t, &model.drive(t)), y)
    }
}
