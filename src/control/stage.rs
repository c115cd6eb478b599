//! The stateless laws (constant and periodic torque, sliding mode) as the RK4 stepper meets
//! them: what a law needs once per step is prepared before the step (the time-only torque and
//! the target at the step's three stage times, the controller model's tabulated drive), and at
//! each stage u and its gradient (∂u/∂β, ∂u/∂v) come from the state with the one sin β, cos β
//! the pendulum's own f needs. The state alone ([`LawPendulum`]) and the state with its tangent
//! frame ([`LawTangent`], the variational equation of docs/model.md §1 "Jacobian" with the
//! law's gradient added) are two right-hand sides of the one stepper, [`Rk4::step_with`], and
//! take bit for bit the same state.

use std::cell::Cell;

use crate::control::periodic::PeriodicTorque;
use crate::control::sliding::SlidingMode;
use crate::control::torque::ConstantTorque;
use crate::control::Gated;
use crate::integrate::{NoTorque, Rhs, Rk4, Stage};
use crate::model::{Drive, Model};

/// The times of the three stages of step `k` (start, middle, end), as [`Rk4::step_with`]
/// takes them.
#[inline(always)]
pub fn stage_times(rk: &Rk4, k: u64) -> [f64; 3] {
    let t0 = rk.tau(k);
    [t0, t0 + 0.5 * rk.h, t0 + rk.h]
}

/// A stateless control law evaluated stage by stage.
pub trait StageLaw {
    /// What the law prepares once per step.
    type Step;
    /// The per-step data of grid step `k`.
    fn prepare(&self, rk: &Rk4, k: u64) -> Self::Step;
    /// u at stage `s` at state (β, v) = `x`, sin β and cos β given.
    fn torque_at(&self, step: &Self::Step, s: &Stage, x: [f64; 2], sc: (f64, f64)) -> f64;
    /// u and (∂u/∂β, ∂u/∂v) at stage `s`.
    fn torque_gradient_at(
        &self,
        step: &Self::Step,
        s: &Stage,
        x: [f64; 2],
        sc: (f64, f64),
    ) -> (f64, [f64; 2]);
    /// The largest rate (per unit τ) by which the law's Jacobian separates two tangent
    /// directions beyond what the uncontrolled flow does: 0 for a law without gradient. It
    /// sets how often Benettin's frame needs a QR ([`qr_interval`]).
    fn stiffness(&self) -> f64 {
        0.0
    }
}

/// ln of the largest growth ratio of the frame's two columns allowed between two QRs: the
/// second Gram–Schmidt norm then keeps a relative accuracy of ε·e⁸ ≈ 7e-13.
pub const MAX_QR_SPREAD: f64 = 8.0;

/// Steps between the QRs of Benettin's frame under a law of `stiffness` on the grid of `rk`:
/// a section period for a law without gradient (as without control), fewer when the law
/// contracts one direction fast (λ2 ≈ −(F + η)/Φ in a sliding boundary layer), so that the
/// columns never grow apart by more than e^[`MAX_QR_SPREAD`] between two QRs. The QR interval
/// leaves the exponents unchanged in exact arithmetic (the ln r_ii summed to a period's end
/// telescope), only the round-off changes.
pub fn qr_interval(stiffness: f64, rk: &Rk4) -> usize {
    let n = rk.steps_per_period.max(1);
    if stiffness.is_nan() || stiffness <= 0.0 {
        return n;
    }
    let m = (MAX_QR_SPREAD / (stiffness * rk.h)).floor();
    if m >= n as f64 {
        n
    } else {
        (m as usize).max(1)
    }
}

impl StageLaw for NoTorque {
    type Step = ();

    #[inline(always)]
    fn prepare(&self, _rk: &Rk4, _k: u64) {}

    #[inline(always)]
    fn torque_at(&self, _: &(), _s: &Stage, _x: [f64; 2], _sc: (f64, f64)) -> f64 {
        0.0
    }

    #[inline(always)]
    fn torque_gradient_at(
        &self,
        _: &(),
        _s: &Stage,
        _x: [f64; 2],
        _: (f64, f64),
    ) -> (f64, [f64; 2]) {
        (0.0, [0.0, 0.0])
    }
}

impl StageLaw for Gated<ConstantTorque> {
    type Step = ();

    #[inline(always)]
    fn prepare(&self, _rk: &Rk4, _k: u64) {}

    /// u = T0 for τ ≥ start (paper §9 (1)).
    #[inline(always)]
    fn torque_at(&self, _: &(), s: &Stage, _x: [f64; 2], _sc: (f64, f64)) -> f64 {
        if s.tau >= self.start {
            self.law.t0
        } else {
            0.0
        }
    }

    #[inline(always)]
    fn torque_gradient_at(
        &self,
        _: &(),
        s: &Stage,
        x: [f64; 2],
        sc: (f64, f64),
    ) -> (f64, [f64; 2]) {
        (self.torque_at(&(), s, x, sc), [0.0, 0.0])
    }
}

impl StageLaw for Gated<PeriodicTorque> {
    /// u at the three stage times.
    type Step = [f64; 3];

    /// u = γ2 sin(Ωτ) for τ ≥ start (paper (9.1)) at the step's stage times: three sines a
    /// step, the middle one serving both middle stages.
    #[inline(always)]
    fn prepare(&self, rk: &Rk4, k: u64) -> [f64; 3] {
        stage_times(rk, k).map(|t| {
            if t >= self.start {
                self.law.gamma2 * (self.law.omega * t).sin()
            } else {
                0.0
            }
        })
    }

    #[inline(always)]
    fn torque_at(&self, u: &[f64; 3], s: &Stage, _x: [f64; 2], _sc: (f64, f64)) -> f64 {
        u[s.index]
    }

    #[inline(always)]
    fn torque_gradient_at(
        &self,
        u: &[f64; 3],
        s: &Stage,
        _: [f64; 2],
        _: (f64, f64),
    ) -> (f64, [f64; 2]) {
        (u[s.index], [0.0, 0.0])
    }
}

/// What sliding-mode control prepares for a step: the controller model's drive and the
/// target (βd, βd', βd'') at the three stage times.
#[derive(Debug, Clone, Copy)]
pub struct SlidingStage {
    pub drive_hat: [Drive; 3],
    pub target: [[f64; 3]; 3],
}

/// Sliding-mode control switched on at τ = start, borrowed (what [`SlidingMode::step`] and
/// [`Gated`]`<SlidingMode>` step with).
#[derive(Debug, Clone, Copy)]
pub struct SlidingFrom<'a> {
    pub law: &'a SlidingMode,
    pub start: f64,
}

impl StageLaw for SlidingFrom<'_> {
    type Step = SlidingStage;

    #[inline(always)]
    fn prepare(&self, rk: &Rk4, k: u64) -> SlidingStage {
        SlidingStage {
            drive_hat: self.law.drive_hat(k),
            target: stage_times(rk, k).map(|t| self.law.target.eval(t)),
        }
    }

    /// u = βd'' − f̂ + λe' + (F + η) sat(s/Φ) for τ ≥ start (docs/model.md §2 item 6).
    #[inline(always)]
    fn torque_at(&self, st: &SlidingStage, s: &Stage, x: [f64; 2], sc: (f64, f64)) -> f64 {
        if s.tau < self.start {
            return 0.0;
        }
        let fhat = self
            .law
            .fhat
            .accel_sc(&st.drive_hat[s.index], sc.0, sc.1, x[1]);
        self.law.torque_from(st.target[s.index], fhat, x).0
    }

    /// u and its gradient ([`SlidingMode`]'s `TorqueGradient`): ∂u/∂β = −∂f̂/∂β − λK/Φ and
    /// ∂u/∂v = ĉ − λ − K/Φ inside the boundary layer, without the K/Φ terms outside it.
    #[inline(always)]
    fn torque_gradient_at(
        &self,
        st: &SlidingStage,
        s: &Stage,
        x: [f64; 2],
        sc: (f64, f64),
    ) -> (f64, [f64; 2]) {
        if s.tau < self.start {
            return (0.0, [0.0, 0.0]);
        }
        let l = self.law;
        let dh = &st.drive_hat[s.index];
        let fhat = l.fhat.accel_sc(dh, sc.0, sc.1, x[1]);
        let (u, surface) = l.torque_from(st.target[s.index], fhat, x);
        let layer = l.layer_gain(surface);
        let dfhat = l.fhat.df_dbeta_sc(dh, sc.0, sc.1);
        (
            u,
            [
                -dfhat - l.lambda * layer,
                l.fhat.params.c - l.lambda - layer,
            ],
        )
    }

    /// (F + η)/Φ + λ inside a boundary layer (the fast contraction of s and the slope of the
    /// surface), λ with sgn.
    fn stiffness(&self) -> f64 {
        let l = self.law;
        let layer = if l.phi > 0.0 {
            (l.f_bound + l.eta) / l.phi
        } else {
            0.0
        };
        layer + l.lambda.abs()
    }
}

impl SlidingMode {
    /// One RK4 step of the controlled pendulum from grid step `k` of `rk`, the control on for
    /// τ ≥ `start` (f̂'s drive tabulated, one sin/cos of β a stage). Returns the new state and
    /// u at the step start.
    #[inline(always)]
    pub fn step(&self, rk: &Rk4, k: u64, x: [f64; 2], start: f64) -> ([f64; 2], f64) {
        step_law(rk, k, x, &SlidingFrom { law: self, start })
    }
}

impl StageLaw for Gated<SlidingMode> {
    type Step = SlidingStage;

    #[inline(always)]
    fn prepare(&self, rk: &Rk4, k: u64) -> SlidingStage {
        self.borrowed().prepare(rk, k)
    }

    #[inline(always)]
    fn torque_at(&self, st: &SlidingStage, s: &Stage, x: [f64; 2], sc: (f64, f64)) -> f64 {
        self.borrowed().torque_at(st, s, x, sc)
    }

    #[inline(always)]
    fn torque_gradient_at(
        &self,
        st: &SlidingStage,
        s: &Stage,
        x: [f64; 2],
        sc: (f64, f64),
    ) -> (f64, [f64; 2]) {
        self.borrowed().torque_gradient_at(st, s, x, sc)
    }

    fn stiffness(&self) -> f64 {
        self.borrowed().stiffness()
    }
}

impl Gated<SlidingMode> {
    #[inline(always)]
    fn borrowed(&self) -> SlidingFrom<'_> {
        SlidingFrom {
            law: &self.law,
            start: self.start,
        }
    }
}

/// The pendulum under a stateless law, x' = (v, f + u) (docs/model.md §1); u at the step start
/// is kept for the effort meter.
pub struct LawPendulum<'a, L: StageLaw> {
    pub model: &'a Model,
    pub law: &'a L,
    pub step: L::Step,
    pub u0: Cell<f64>,
}

impl<L: StageLaw> Rhs for LawPendulum<'_, L> {
    type State = [f64; 2];

    #[inline(always)]
    fn deriv(&self, s: &Stage, x: &[f64; 2]) -> [f64; 2] {
        let (b, v) = (x[0], x[1]);
        let (sb, cb) = b.sin_cos();
        let u = self.law.torque_at(&self.step, s, *x, (sb, cb));
        if s.index == 0 {
            self.u0.set(u);
        }
        [v, self.model.accel_sc(s.drive, sb, cb, v) + u]
    }
}

/// The pendulum under a stateless law with its tangent frame, y = (β, v, w00, w01, w10, w11)
/// (the layout of [`crate::integrate::Tangent`]): x' = (v, f + u) and
/// W' = [[0, 1], [∂f/∂β + ∂u/∂β, −c + ∂u/∂v]] W; u and the divergence −c + ∂u/∂v at the step
/// start are kept.
pub struct LawTangent<'a, L: StageLaw> {
    pub model: &'a Model,
    pub law: &'a L,
    pub step: L::Step,
    pub u0: Cell<f64>,
    pub div0: Cell<f64>,
}

impl<L: StageLaw> Rhs for LawTangent<'_, L> {
    type State = [f64; 6];

    #[inline(always)]
    fn deriv(&self, s: &Stage, y: &[f64; 6]) -> [f64; 6] {
        let (b, v) = (y[0], y[1]);
        let m = self.model;
        let (sb, cb) = b.sin_cos();
        let (u, [ub, uv]) = self.law.torque_gradient_at(&self.step, s, [b, v], (sb, cb));
        let jb = m.df_dbeta_sc(s.drive, sb, cb) + ub;
        let jv = -m.params.c + uv;
        if s.index == 0 {
            self.u0.set(u);
            self.div0.set(jv);
        }
        [
            v,
            m.accel_sc(s.drive, sb, cb, v) + u,
            y[4],
            y[5],
            jb * y[2] + jv * y[4],
            jb * y[3] + jv * y[5],
        ]
    }
}

/// One RK4 step of the state under `law` from grid step `k`: the new state and u at the step
/// start.
#[inline(always)]
pub fn step_law<L: StageLaw>(rk: &Rk4, k: u64, x: [f64; 2], law: &L) -> ([f64; 2], f64) {
    let rhs = LawPendulum {
        model: &rk.model,
        law,
        step: law.prepare(rk, k),
        u0: Cell::new(0.0),
    };
    let xn = rk.step_with(k, x, &rhs);
    (xn, rhs.u0.get())
}

/// One RK4 step of the state and its tangent frame `w` (columns) under `law`: the new state,
/// the new frame, u and the divergence −c + ∂u/∂v at the step start.
#[inline(always)]
pub fn step_law_tangent<L: StageLaw>(
    rk: &Rk4,
    k: u64,
    x: [f64; 2],
    w: [[f64; 2]; 2],
    law: &L,
) -> ([f64; 2], [[f64; 2]; 2], f64, f64) {
    let rhs = LawTangent {
        model: &rk.model,
        law,
        step: law.prepare(rk, k),
        u0: Cell::new(0.0),
        div0: Cell::new(0.0),
    };
    let y = rk.step_with(k, [x[0], x[1], w[0][0], w[0][1], w[1][0], w[1][1]], &rhs);
    (
        [y[0], y[1]],
        [[y[2], y[3]], [y[4], y[5]]],
        rhs.u0.get(),
        rhs.div0.get(),
    )
}
