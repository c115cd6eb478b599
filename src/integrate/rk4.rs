//! Classical fixed-step Runge–Kutta 4 with an integer number of steps per section period, as the
//! paper integrates. Section samples fall exactly on steps, so the drive coefficients are
//! tabulated once per period at the step and half-step times instead of calling sin/cos of τ at
//! every stage.

use std::ops::Not;

use crate::error::{Error, Result};
use crate::integrate::rhs::{
    pack_tangent, unpack_tangent, NoTorque, Pendulum, Rhs, Stage, StateVector, Tangent, Torque,
};
use crate::model::{Drive, Model};

/// The state's accurate range (|β| ≤ [`BETA_LIMIT`], |v| ≤ [`V_LIMIT`]), kept with the rules of
/// β0 and v0 in the registry.
pub use crate::registry::{BETA_LIMIT, V_LIMIT};

/// The largest h × (fastest rate) the step rule lets RK4 take (docs/model.md §3, "Step size"):
/// RK4's stability region reaches |hλ| ≈ 2.83 on the imaginary axis and 2.79 on the negative
/// real one; 0.5 keeps a margin of more than 5 below both, at least 12 steps per turn of the
/// fastest oscillation, and a relative amplitude error per step of (hλ)⁶/144 ≈ 1e-4.
pub const MAX_STEP_RATE: f64 = 0.5;

/// The shortest step the rule accepts, in units of 1/ωn: below it an O(1) state changes by
/// less per step than ten million times its round-off, and the run spans no time to speak of.
pub const MIN_STEP: f64 = 1e-9;

/// The fastest rate of the model (per unit τ) at its parameters, and what sets it
/// (docs/model.md §3, "Step size"): the largest eigenvalue modulus of the frozen Jacobian
/// [[0, 1], [k, −c]], (c + √(c² + 4k))/2, with k the bound on |∂f/∂β| of docs/model.md §1,
///
/// k = ρ η_s d √(j12² + j13²) + ρ² (1 + d)² √(a² + 4 j23²) + (1 + γ),
///
/// or a drive frequency η, η_s when it is faster.
pub fn fastest_rate(model: &Model) -> (f64, String) {
    let p = &model.params;
    let spin = (p.rho * p.eta_s * p.d).abs() * model.j12.hypot(model.j13);
    let centrifugal = (p.rho * (1.0 + p.d)).powi(2) * model.a.hypot(2.0 * model.j23);
    let gravity = 1.0 + p.gamma.abs();
    let k = spin + centrifugal + gravity;
    let linear = 0.5 * (p.c + (p.c * p.c + 4.0 * k).sqrt());
    let n = crate::error::fmt_num;
    let stiffness = if gravity >= spin.max(centrifugal) {
        format!("gamma = {}", n(p.gamma))
    } else if centrifugal >= spin {
        format!(
            "rho = {} with a = (j22 − j33)/j11 = {}, j23/j11 = {}",
            n(p.rho),
            n(model.a),
            n(model.j23)
        )
    } else {
        format!(
            "rho = {}, eta_s = {}, d = {} with j12/j11 = {}, j13/j11 = {}",
            n(p.rho),
            n(p.eta_s),
            n(p.d),
            n(model.j12),
            n(model.j13)
        )
    };
    let what = if p.c * p.c >= 4.0 * k {
        format!("c = {}", n(p.c))
    } else {
        stiffness
    };
    [
        (linear, what),
        (p.eta, format!("eta = {}", n(p.eta))),
        (p.eta_s, format!("eta_s = {}", n(p.eta_s))),
    ]
    .into_iter()
    .fold((0.0, String::new()), |best, r| {
        if r.0 > best.0 || r.0.is_nan() {
            r
        } else {
            best
        }
    })
}

/// The step rule (docs/model.md §3, "Step size"): refuse an RK4 grid whose step h = Ts/n is
/// too coarse for the fastest rate r of the model (h r > [`MAX_STEP_RATE`], naming the
/// `steps_per_period` that would do) or too fine to change the state ([`MIN_STEP`]).
pub fn check_step(model: &Model, section: Section, steps_per_period: usize) -> Result<()> {
    check_step_rate(
        model,
        section,
        steps_per_period,
        fastest_rate(model),
        "raise --steps-per-period or use --integrator dopri",
    )
}

/// [`check_step`] against a given fastest rate and what sets it (the model's
/// [`fastest_rate`], or a control law's when that is faster), `remedy` ending the refusal.
pub fn check_step_rate(
    model: &Model,
    section: Section,
    steps_per_period: usize,
    (rate, what): (f64, String),
    remedy: &str,
) -> Result<()> {
    let period = std::f64::consts::TAU / section.omega(&model.params);
    let n = steps_per_period.max(1);
    let h = period / n as f64;
    let num = crate::error::fmt_num;
    // NaN (an overflowing rate) fails the comparison and is refused too
    if (h * rate <= MAX_STEP_RATE).not() {
        let needed = if (period * rate).is_finite() {
            format!(
                "steps_per_period ≥ {}",
                num(round_up_2(period * rate / MAX_STEP_RATE))
            )
        } else {
            "a finite number of steps per period, which no count gives".into()
        };
        return Err(Error::Input(format!(
            "{what} makes the fastest time scale {:.1e}; RK4 needs {needed} (got {n}); {remedy}",
            1.0 / rate
        )));
    }
    if (h >= MIN_STEP).not() {
        return Err(Error::Input(format!(
            "the RK4 step {:.1e} (section period {:.1e} over {n} steps) is below {:.0e} of the \
             pendulum's time scale 1/ωn: the state would not change within the round-off; lower \
             eta (or eta_s) or steps_per_period",
            h, period, MIN_STEP
        )));
    }
    Ok(())
}

/// `x` rounded up to two significant digits (6283.2 → 6300).
fn round_up_2(x: f64) -> f64 {
    if x.is_nan() || x <= 0.0 {
        return 1.0;
    }
    let scale = 10f64.powi(x.log10().floor() as i32 - 1);
    ((x / scale).ceil() * scale).max(1.0)
}

/// Which period the stroboscopic section (and the step grid) uses (docs/model.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Section {
    /// Ts = 2π/η (default).
    #[default]
    Eta,
    /// Ts = 2π/η_s.
    EtaS,
}

/// RK4 on a fixed grid τ_k = τ0 + k h, h = Ts / steps_per_period.
#[derive(Debug, Clone)]
pub struct Rk4 {
    pub model: Model,
    pub steps_per_period: usize,
    /// Step size h.
    pub h: f64,
    /// Section period Ts.
    pub period: f64,
    /// Time of step 0.
    pub tau0: f64,
    /// Drive at (k + i/2) h for k in 0..n, i in 0..=2, when the drive is Ts-periodic.
    table: Option<Vec<Drive>>,
}

impl Rk4 {
    /// The largest |v| this step resolves: [`MAX_SPEED_STEP`]/h, at most [`V_LIMIT`].
    pub fn speed_limit(&self) -> f64 {
        (MAX_SPEED_STEP / self.h).min(V_LIMIT)
    }

    /// Err(Divergence) when the state at `tau` has left the range where this stepper is
    /// accurate: [`check_finite`]'s bounds, and |v| beyond [`Rk4::speed_limit`] (then the error
    /// names the steps per period that would resolve the speed).
    #[inline(always)]
    pub fn check_state(&self, tau: f64, x: [f64; 2]) -> Result<()> {
        check_finite(tau, x)?;
        if x[1].abs() <= self.speed_limit() {
            return Ok(());
        }
        Err(self.too_fast(tau, x))
    }

    /// The divergence error of a speed beyond [`Rk4::speed_limit`] at (`tau`, `x`).
    pub fn too_fast(&self, tau: f64, x: [f64; 2]) -> Error {
        Error::Divergence {
            tau,
            beta: x[0],
            v: x[1],
            steps_needed: Some(self.steps_per_period as f64 * x[1].abs() * self.h / MAX_SPEED_STEP),
        }
    }

    /// A stepper with `steps_per_period` steps per section period, the grid starting at `tau0`.
    pub fn new(model: Model, section: Section, steps_per_period: usize, tau0: f64) -> Self {
        let n = steps_per_period.max(1);
        let omega = section.omega(&model.params);
        let period = std::f64::consts::TAU / omega;
        let h = period / n as f64;
        let table = drive_is_tabulated(&model.params, section).then(|| {
            (0..=2 * n)
                .map(|i| model.drive(tau0 + 0.5 * h * i as f64))
                .collect()
        });
        Rk4 {
            model,
            steps_per_period: n,
            h,
            period,
            tau0,
            table,
        }
    }

    /// A grid of `steps` equal steps over [τ0, τ0 + span] with the drive computed at every
    /// stage (for integrations along an orbit whose period is not a section period).
    pub fn over(model: Model, tau0: f64, span: f64, steps: usize) -> Self {
        let n = steps.max(1);
        Rk4 {
            model,
            steps_per_period: n,
            h: span / n as f64,
            period: span,
            tau0,
            table: None,
        }
    }

    /// Time of grid step `k`.
    #[inline]
    pub fn tau(&self, k: u64) -> f64 {
        self.tau0 + k as f64 * self.h
    }

    /// The drive at the start, middle and end of step `k`.
    #[inline(always)]
    pub fn drives(&self, k: u64) -> [Drive; 3] {
        match &self.table {
            Some(t) => {
                let i = 2 * (k % self.steps_per_period as u64) as usize;
                [t[i], t[i + 1], t[i + 2]]
            }
            None => {
                let t0 = self.tau(k);
                [
                    self.model.drive(t0),
                    self.model.drive(t0 + 0.5 * self.h),
                    self.model.drive(t0 + self.h),
                ]
            }
        }
    }

    /// Whether the drive is tabulated (periodic on the section grid, [`drive_is_tabulated`]).
    pub fn is_tabulated(&self) -> bool {
        self.table.is_some()
    }

    /// One classical RK4 step of any system from grid step `k`: the one stepper of pendulab.
    /// The drive of each stage comes from the table (or is computed) and is handed to `rhs`.
    #[inline(always)]
    pub fn step_with<R: Rhs>(&self, k: u64, y: R::State, rhs: &R) -> R::State {
        let d = self.drives(k);
        let h = self.h;
        let t0 = self.tau(k);
        let (t1, t2) = (t0 + 0.5 * h, t0 + h);
        let stage = |index: usize, tau: f64| Stage {
            k,
            index,
            tau,
            drive: &d[index],
        };
        let k1 = rhs.deriv(&stage(0, t0), &y);
        let k2 = rhs.deriv(&stage(1, t1), &y.axpy(0.5 * h, &k1));
        let k3 = rhs.deriv(&stage(1, t1), &y.axpy(0.5 * h, &k2));
        let k4 = rhs.deriv(&stage(2, t2), &y.axpy(h, &k3));
        y.rk4_combine(h / 6.0, [&k1, &k2, &k3, &k4])
    }

    /// One RK4 step of x' = (v, f + u) from grid step `k` ([`Pendulum`]).
    #[inline(always)]
    pub fn step<T: Torque>(&self, k: u64, x: [f64; 2], u: &T) -> [f64; 2] {
        self.step_with(
            k,
            x,
            &Pendulum {
                model: &self.model,
                torque: u,
            },
        )
    }

    /// One RK4 step of the state with its tangent matrix `w` (columns are tangent vectors):
    /// x' = (v, f), W' = J(τ, β) W with J = [[0, 1], [∂f/∂β, −c]] ([`Tangent`] without control).
    #[inline(always)]
    pub fn step_tangent(&self, k: u64, x: [f64; 2], w: [[f64; 2]; 2]) -> ([f64; 2], [[f64; 2]; 2]) {
        let rhs = Tangent {
            model: &self.model,
            law: NoTorque,
        };
        unpack_tangent(self.step_with(k, pack_tangent(x, w), &rhs))
    }
}

impl Section {
    /// The angular frequency whose period is the section period: η or η_s.
    pub fn omega(self, p: &crate::model::Params) -> f64 {
        match self {
            Section::Eta => p.eta,
            Section::EtaS => p.eta_s,
        }
    }
}

/// Whether the drive is periodic on the section grid, so that one period of drive values
/// (tabulated at the step and half-step times) serves for the whole run: the other frequency
/// is a whole multiple of the section's, or its term is switched off (d = 0 for η_s, γ = 0 for
/// η). The one rule every stepper and the SIMD ensemble follow.
pub fn drive_is_tabulated(p: &crate::model::Params, section: Section) -> bool {
    let multiple = |other: f64, omega: f64| {
        let r = other / omega;
        r >= 0.5 && (r - r.round()).abs() <= 1e-12 * r
    };
    match section {
        Section::Eta => p.d == 0.0 || multiple(p.eta_s, p.eta),
        Section::EtaS => p.gamma == 0.0 || multiple(p.eta, p.eta_s),
    }
}

/// Err(Divergence) when the state has left the range where any integrator is accurate:
/// non-finite, |v| beyond [`V_LIMIT`] or |β| beyond [`BETA_LIMIT`]. The RK4 grid checks
/// [`Rk4::check_state`], which bounds the speed by the step as well.
#[inline(always)]
pub fn check_finite(tau: f64, x: [f64; 2]) -> Result<()> {
    if x[0].abs() <= BETA_LIMIT && x[1].abs() <= V_LIMIT {
        Ok(())
    } else {
        Err(Error::Divergence {
            tau,
            beta: x[0],
            v: x[1],
            steps_needed: None,
        })
    }
}

/// The largest |v| h a fixed step resolves (docs/model.md §3, "Step size"): β turns by at most
/// one radian a step, 2π steps a turn. Beyond it sin β and cos β change faster than RK4 samples
/// them (its stability bound on an oscillation is |h ω| ≈ 2.83) and the run is a numerical
/// failure, whatever it prints.
pub const MAX_SPEED_STEP: f64 = 1.0;

/// A trajectory on the RK4 grid: the stepper, the state and the step counter.
#[derive(Debug, Clone)]
pub struct Trajectory {
    pub rk: Rk4,
    pub x: [f64; 2],
    /// Grid steps taken since τ0.
    pub k: u64,
}

impl Trajectory {
    /// Start at state `x0` at τ0 of the stepper.
    pub fn new(rk: Rk4, x0: [f64; 2]) -> Self {
        Trajectory { rk, x: x0, k: 0 }
    }

    /// Current time τ.
    pub fn tau(&self) -> f64 {
        self.rk.tau(self.k)
    }

    /// Advance `n` steps with torque `u`, checking for divergence after every step.
    pub fn advance_with<T: Torque>(&mut self, n: usize, u: &T) -> Result<()> {
        for _ in 0..n {
            let x = self.rk.step(self.k, self.x, u);
            self.k += 1;
            self.rk.check_state(self.rk.tau(self.k), x)?;
            self.x = x;
        }
        Ok(())
    }

    /// Advance `n` steps without control.
    pub fn advance(&mut self, n: usize) -> Result<()> {
        self.advance_with(n, &NoTorque)
    }

    /// Advance one section period and return the state there.
    pub fn advance_period(&mut self) -> Result<[f64; 2]> {
        self.advance(self.rk.steps_per_period)?;
        Ok(self.x)
    }

    /// Advance `periods` section periods (a transient), discarding the states.
    pub fn skip_periods(&mut self, periods: usize) -> Result<()> {
        self.advance(periods * self.rk.steps_per_period)
    }
}
