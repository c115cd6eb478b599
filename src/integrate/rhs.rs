//! The one right-hand-side interface every integration goes through.
//!
//! A system implements [`Rhs`]: its derivative at one RK4 stage, the drive coefficients of that
//! stage handed in by the stepper ([`Stage`]), so that tabulated and computed drives serve every
//! system alike. The stepper ([`Rk4::step_with`](crate::integrate::Rk4::step_with)) and the
//! adaptive reference ([`dopri5`](crate::integrate::dopri5), with [`Stage::at`]) only see this
//! trait. The pendulum itself is [`Pendulum`] (x' = (v, f + u), docs/model.md §1) and its
//! variational equation [`Tangent`]; the control laws with a state of their own (adaptive μ,
//! the delay history) implement [`Rhs`] in `control`.

use crate::model::{Drive, Model};

/// A state the stepper can combine: a point of ℝᴺ.
pub trait StateVector: Copy {
    /// self + a k.
    fn axpy(&self, a: f64, k: &Self) -> Self;
    /// The RK4 combination self + s (k1 + 2 k2 + 2 k3 + k4), in this order of operations.
    fn rk4_combine(&self, s: f64, k: [&Self; 4]) -> Self;
}

impl<const N: usize> StateVector for [f64; N] {
    #[inline(always)]
    fn axpy(&self, a: f64, k: &Self) -> Self {
        let mut r = *self;
        for i in 0..N {
            r[i] += a * k[i];
        }
        r
    }

    #[inline(always)]
    fn rk4_combine(&self, s: f64, [k1, k2, k3, k4]: [&Self; 4]) -> Self {
        let mut r = *self;
        for i in 0..N {
            r[i] += s * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        r
    }
}

/// Where in a step a derivative is taken.
#[derive(Debug, Clone, Copy)]
pub struct Stage<'a> {
    /// Grid step the stage belongs to.
    pub k: u64,
    /// 0 at the start of the step, 1 at its middle, 2 at its end.
    pub index: usize,
    /// Time τ of the stage.
    pub tau: f64,
    /// Drive coefficients at τ.
    pub drive: &'a Drive,
}

impl<'a> Stage<'a> {
    /// A stage at an arbitrary time (for the adaptive integrator: no grid, index 0).
    pub fn at(tau: f64, drive: &'a Drive) -> Self {
        Stage {
            k: 0,
            index: 0,
            tau,
            drive,
        }
    }
}

/// A first-order system y' = F(τ, y) with the drive of the pendulum handed in per stage.
pub trait Rhs {
    type State: StateVector;
    fn deriv(&self, stage: &Stage, y: &Self::State) -> Self::State;
}

/// A control torque u(τ, β, v) that depends only on the instantaneous state (docs/model.md §5).
/// Laws with memory (delay, adaptation) implement [`Rhs`] themselves.
pub trait Torque {
    fn torque(&self, tau: f64, beta: f64, v: f64) -> f64;
}

/// The gradient (∂u/∂β, ∂u/∂v) of a stateless law, for the variational equation of the
/// controlled flow.
pub trait TorqueGradient: Torque {
    fn gradient(&self, tau: f64, beta: f64, v: f64) -> [f64; 2];
}

/// No control: u = 0.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoTorque;

impl Torque for NoTorque {
    #[inline(always)]
    fn torque(&self, _tau: f64, _beta: f64, _v: f64) -> f64 {
        0.0
    }
}

impl TorqueGradient for NoTorque {
    #[inline(always)]
    fn gradient(&self, _tau: f64, _beta: f64, _v: f64) -> [f64; 2] {
        [0.0, 0.0]
    }
}

impl<T: Torque> Torque for &T {
    #[inline(always)]
    fn torque(&self, tau: f64, beta: f64, v: f64) -> f64 {
        (**self).torque(tau, beta, v)
    }
}

impl<T: TorqueGradient> TorqueGradient for &T {
    #[inline(always)]
    fn gradient(&self, tau: f64, beta: f64, v: f64) -> [f64; 2] {
        (**self).gradient(tau, beta, v)
    }
}

/// The pendulum under a stateless torque: x = (β, v), x' = (v, f(τ, β, v) + u(τ, β, v))
/// (docs/model.md §1).
#[derive(Debug, Clone, Copy)]
pub struct Pendulum<'a, T> {
    pub model: &'a Model,
    pub torque: T,
}

impl<T: Torque> Rhs for Pendulum<'_, T> {
    type State = [f64; 2];

    #[inline(always)]
    fn deriv(&self, s: &Stage, x: &[f64; 2]) -> [f64; 2] {
        let (b, v) = (x[0], x[1]);
        [
            v,
            self.model.accel(s.drive, b, v) + self.torque.torque(s.tau, b, v),
        ]
    }
}

/// The state with two tangent vectors, y = (β, v, w00, w01, w10, w11) (row δβ: w00 w01, row δv:
/// w10 w11; the columns are the tangent vectors): x' = (v, f + u) and the variational equation
/// W' = [[0, 1], [∂f/∂β + ∂u/∂β, −c + ∂u/∂v]] W (docs/model.md §1, "Jacobian").
#[derive(Debug, Clone, Copy)]
pub struct Tangent<'a, T> {
    pub model: &'a Model,
    pub law: T,
}

impl<T: TorqueGradient> Rhs for Tangent<'_, T> {
    type State = [f64; 6];

    #[inline(always)]
    fn deriv(&self, s: &Stage, y: &[f64; 6]) -> [f64; 6] {
        let (b, v) = (y[0], y[1]);
        let m = self.model;
        let (sb, cb) = b.sin_cos();
        let [ub, uv] = self.law.gradient(s.tau, b, v);
        let jb = m.df_dbeta_sc(s.drive, sb, cb) + ub;
        let jv = -m.params.c + uv;
        [
            v,
            m.accel_sc(s.drive, sb, cb, v) + self.law.torque(s.tau, b, v),
            y[4],
            y[5],
            jb * y[2] + jv * y[4],
            jb * y[3] + jv * y[5],
        ]
    }
}

/// Pack a state and its tangent frame (rows δβ, δv) into the [`Tangent`] layout.
#[inline(always)]
pub fn pack_tangent(x: [f64; 2], w: [[f64; 2]; 2]) -> [f64; 6] {
    [x[0], x[1], w[0][0], w[0][1], w[1][0], w[1][1]]
}

/// The state and the tangent frame of a [`Tangent`] state.
#[inline(always)]
pub fn unpack_tangent(y: [f64; 6]) -> ([f64; 2], [[f64; 2]; 2]) {
    ([y[0], y[1]], [[y[2], y[3]], [y[4], y[5]]])
}
