//! Integrators: fixed-step RK4 on the section grid ([`rk4`]) and the adaptive Dormand–Prince
//! 5(4) reference with dense output ([`dopri`]).

pub mod dopri;
pub mod ensemble;
pub mod rk4;
pub mod simd_math;

pub use dopri::{dopri5, dopri5_sampled, DenseStep, DopriOptions};
pub use rk4::{check_finite, NoTorque, Rk4, Section, Torque, Trajectory, V_LIMIT};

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

/// The first-order system x' = (v, f(τ, β, v)) for the adaptive integrator (docs/model.md §1).
pub fn state_rhs(model: &Model) -> impl Fn(f64, &[f64; 2]) -> [f64; 2] + '_ {
    move |t, x| [x[1], model.f(t, x[0], x[1])]
}

/// State and tangent matrix (row-major δβ, δv rows of two tangent columns) for the adaptive
/// integrator: x' = (v, f), W' = J W.
pub fn tangent_rhs(model: &Model) -> impl Fn(f64, &[f64; 6]) -> [f64; 6] + '_ {
    move |t, y| {
        let dr = model.drive(t);
        let (sb, cb) = y[0].sin_cos();
        let fb = model.df_dbeta_sc(&dr, sb, cb);
        let c = model.params.c;
        [
            y[1],
            model.accel_sc(&dr, sb, cb, y[1]),
            y[4],
            y[5],
            fb * y[2] - c * y[4],
            fb * y[3] - c * y[5],
        ]
    }
}
