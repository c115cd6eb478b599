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
use crate::control::stage::stage_times;
use crate::control::target::Target;
use crate::error::{Error, Result};
use crate::integrate::{Rhs, Rk4, Stage};
use crate::model::{Drive, Model};

/// sin ητ of the vibration term (docs/model.md §1), from the drive's g = 1 + γ0 sin ητ when
/// γ0 ≠ 0.
#[inline(always)]
fn sin_eta_tau(model: &Model, dr: &Drive, tau: f64) -> f64 {
    let gamma0 = model.params.gamma;
    if gamma0 != 0.0 {
        (dr.g - 1.0) / gamma0
    } else {
        (model.params.eta * tau).sin()
    }
}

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
            AdaptedParam::Gamma => dmu * sin_eta_tau(model, dr, tau) * sb,
        }
    }

    /// The gradient (∂/∂β, ∂/∂v, ∂/∂μ) of [`Self::torque_equivalent`]: (0, −(μ − μ0), −v) for
    /// the damping, ((μ − μ0) sin ητ cos β, 0, sin ητ sin β) for the vibration amplitude.
    #[inline(always)]
    fn torque_equivalent_gradient(
        &self,
        model: &Model,
        dr: &Drive,
        tau: f64,
        (sb, cb): (f64, f64),
        v: f64,
        mu: f64,
    ) -> [f64; 3] {
        let dmu = mu - self.nominal;
        match self.parameter {
            AdaptedParam::C => [0.0, -dmu, -v],
            AdaptedParam::Gamma => {
                let s_eta = sin_eta_tau(model, dr, tau);
                [dmu * s_eta * cb, 0.0, s_eta * sb]
            }
        }
    }

    /// μ' = −ζ (β − βs(τ)) when on (equation (11.2)), 0 before `start`.
    #[inline(always)]
    pub fn mu_rate(&self, tau: f64, beta: f64) -> f64 {
        if tau < self.start {
            0.0
        } else {
            self.mu_rate_to(tau, beta, self.target.eval(tau)[0])
        }
    }

    /// [`Self::mu_rate`] with the target βs(τ) given.
    #[inline(always)]
    fn mu_rate_to(&self, tau: f64, beta: f64, beta_s: f64) -> f64 {
        if tau < self.start {
            0.0
        } else {
            -self.zeta * self.difference.apply(beta - beta_s)
        }
    }

    /// βs at the three stage times of step `k` (one evaluation of the target each; the two
    /// middle stages share theirs).
    #[inline(always)]
    fn stage_targets(&self, rk: &Rk4, k: u64) -> [f64; 3] {
        stage_times(rk, k).map(|t| self.target.eval(t)[0])
    }

    /// The system of one step from grid step `k` on `model`.
    #[inline(always)]
    fn system<'a>(&'a self, rk: &'a Rk4, k: u64) -> AdaptiveSystem<'a> {
        AdaptiveSystem {
            law: self,
            model: &rk.model,
            targets: self.stage_targets(rk, k),
        }
    }

    /// One RK4 step of two runs under this law, this one at `x` and `other` (a copy of this
    /// law with its own μ, the same target) at `y`, in one pass of the stepper that evaluates
    /// the target once per stage time for both; each run's step is the one [`Self::step`]
    /// takes. Returns both new states with their equivalent torques at the step start.
    pub fn step_pair(
        &mut self,
        other: &mut AdaptiveControl,
        rk: &Rk4,
        k: u64,
        x: [f64; 2],
        y: [f64; 2],
    ) -> (([f64; 2], f64), ([f64; 2], f64)) {
        let a = self.system(rk, k);
        let b = AdaptiveSystem {
            law: other,
            model: &rk.model,
            targets: a.targets,
        };
        let z = rk.step_with(
            k,
            [x[0], x[1], self.mu, y[0], y[1], other.mu],
            &AdaptivePair(a, b),
        );
        let (d0, t) = (rk.drives(k)[0], rk.tau(k));
        let model = &rk.model;
        let ux = self.torque_equivalent(model, &d0, t, x[0].sin(), x[1], self.mu);
        let uy = other.torque_equivalent(model, &d0, t, y[0].sin(), y[1], other.mu);
        self.mu = z[2].clamp(self.mu_min, self.mu_max);
        other.mu = z[5].clamp(other.mu_min, other.mu_max);
        (([z[0], z[1]], ux), ([z[3], z[4]], uy))
    }

    /// One RK4 step of (β, v, μ) from grid step `k`; μ is then kept within its bounds.
    /// Returns the new state and the equivalent torque at the step start.
    pub fn step(&mut self, rk: &Rk4, k: u64, x: [f64; 2]) -> ([f64; 2], f64) {
        let model = &rk.model;
        let system = self.system(rk, k);
        let yn = rk.step_with(k, [x[0], x[1], self.mu], &system);
        let (d0, t) = (rk.drives(k)[0], rk.tau(k));
        let u0 = self.torque_equivalent(model, &d0, t, x[0].sin(), x[1], self.mu);
        self.mu = yn[2].clamp(self.mu_min, self.mu_max);
        ([yn[0], yn[1]], u0)
    }

    /// [`Self::step`] with a tangent frame `w` of (β, v, μ) (columns; rows δβ, δv, δμ)
    /// advanced by the variational equation of the same RK4 step, W' = J W with
    ///
    /// ```text
    /// J = [[0, 1, 0], [∂f/∂β + ∂u/∂β, −c + ∂u/∂v, ∂u/∂μ], [−ζ, 0, 0]]
    /// ```
    ///
    /// (u the torque equivalent, ζ → 0 before `start`). While μ sits on a bound the clamp holds
    /// it there and the δμ row is zeroed. Returns the new state, the frame, the equivalent
    /// torque at the step start and the divergence tr J = −c + ∂u/∂v there.
    pub fn step_tangent(
        &mut self,
        rk: &Rk4,
        k: u64,
        x: [f64; 2],
        w: [[f64; 3]; 3],
    ) -> ([f64; 2], [[f64; 3]; 3], f64, f64) {
        let model = &rk.model;
        let system = AdaptiveTangent(self.system(rk, k));
        let mut y = [0.0; 12];
        y[..3].copy_from_slice(&[x[0], x[1], self.mu]);
        for (r, row) in w.iter().enumerate() {
            y[3 + 3 * r..6 + 3 * r].copy_from_slice(row);
        }
        let yn = rk.step_with(k, y, &system);
        let (d0, t) = (rk.drives(k)[0], rk.tau(k));
        let sc = x[0].sin_cos();
        let u0 = self.torque_equivalent(model, &d0, t, sc.0, x[1], self.mu);
        let div =
            -model.params.c + self.torque_equivalent_gradient(model, &d0, t, sc, x[1], self.mu)[1];
        let mu = yn[2].clamp(self.mu_min, self.mu_max);
        let mut wn: [[f64; 3]; 3] =
            std::array::from_fn(|r| std::array::from_fn(|c| yn[3 + 3 * r + c]));
        if mu != yn[2] {
            wn[2] = [0.0; 3];
        }
        self.mu = mu;
        ([yn[0], yn[1]], wn, u0, div)
    }
}

/// The adaptive run as a flow in (β, v, μ) with its tangent frame.
impl super::ControlledTrajectory {
    /// One grid step with the tangent frame `w` of (β, v, μ) ([`AdaptiveControl::step_tangent`]);
    /// the state, μ and the effort advance as [`Self::advance`] advances them. Returns the new
    /// frame and the divergence at the step start.
    pub fn step_adaptive_tangent(&mut self, w: [[f64; 3]; 3]) -> Result<([[f64; 3]; 3], f64)> {
        let (rk, run) = (&self.rk, &mut self.run);
        let super::Law::Adaptive(a) = &mut self.law else {
            return Err(Error::Input(format!(
                "control.scheme: the tangent frame of (β, v, μ) needs adaptive control, not {}",
                self.spec.scheme.name()
            )));
        };
        let t = rk.tau(run.k);
        let (xn, wn, u0, div) = a.step_tangent(rk, run.k, run.x, w);
        run.accept(rk, xn, u0, t >= a.start)?;
        Ok((wn, div))
    }
}

/// The pendulum with the adapted parameter as a third state variable, y = (β, v, μ):
/// β' = v, v' = f(τ, β, v; μ), μ' = −ζ (β − βs) (equation (11.2), docs/model.md §5).
struct AdaptiveSystem<'a> {
    law: &'a AdaptiveControl,
    model: &'a Model,
    /// βs at the step's three stage times.
    targets: [f64; 3],
}

impl AdaptiveSystem<'_> {
    /// (β', v', μ') at a stage with sin β, cos β given.
    #[inline(always)]
    fn rate(&self, s: &Stage, [b, v, mu]: [f64; 3], sb: f64, cb: f64) -> [f64; 3] {
        let f = self.model.accel_sc(s.drive, sb, cb, v)
            + self
                .law
                .torque_equivalent(self.model, s.drive, s.tau, sb, v, mu);
        [v, f, self.law.mu_rate_to(s.tau, b, self.targets[s.index])]
    }
}

impl Rhs for AdaptiveSystem<'_> {
    type State = [f64; 3];

    #[inline(always)]
    fn deriv(&self, s: &Stage, y: &[f64; 3]) -> [f64; 3] {
        let (sb, cb) = y[0].sin_cos();
        self.rate(s, *y, sb, cb)
    }
}

/// (β, v, μ) with its tangent frame, y = (β, v, μ, W row by row): the right-hand side of
/// [`AdaptiveSystem`] and W' = J W ([`AdaptiveControl::step_tangent`]).
struct AdaptiveTangent<'a>(AdaptiveSystem<'a>);

impl Rhs for AdaptiveTangent<'_> {
    type State = [f64; 12];

    #[inline(always)]
    fn deriv(&self, s: &Stage, y: &[f64; 12]) -> [f64; 12] {
        let (b, v, mu) = (y[0], y[1], y[2]);
        let AdaptiveSystem { law, model: m, .. } = self.0;
        let (sb, cb) = b.sin_cos();
        let g = law.torque_equivalent_gradient(m, s.drive, s.tau, (sb, cb), v, mu);
        let jb = m.df_dbeta_sc(s.drive, sb, cb) + g[0];
        let jv = -m.params.c + g[1];
        let zeta = if s.tau < law.start { 0.0 } else { law.zeta };
        let mut out = [0.0; 12];
        out[..3].copy_from_slice(&self.0.rate(s, [b, v, mu], sb, cb));
        for c in 0..3 {
            let (wb, wv, wm) = (y[3 + c], y[6 + c], y[9 + c]);
            out[3 + c] = wv;
            out[6 + c] = jb * wb + jv * wv + g[2] * wm;
            out[9 + c] = -zeta * wb;
        }
        out
    }
}

/// Two runs of (β, v, μ) under copies of one law, y = (β, v, μ, β', v', μ'): each part the
/// right-hand side of [`AdaptiveSystem`].
struct AdaptivePair<'a>(AdaptiveSystem<'a>, AdaptiveSystem<'a>);

impl Rhs for AdaptivePair<'_> {
    type State = [f64; 6];

    #[inline(always)]
    fn deriv(&self, s: &Stage, y: &[f64; 6]) -> [f64; 6] {
        let a = self.0.deriv(s, &[y[0], y[1], y[2]]);
        let b = self.1.deriv(s, &[y[3], y[4], y[5]]);
        [a[0], a[1], a[2], b[0], b[1], b[2]]
    }
}
