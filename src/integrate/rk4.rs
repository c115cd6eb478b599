//! Classical fixed-step Runge–Kutta 4 with an integer number of steps per section period, as the
//! paper integrates. Section samples fall exactly on steps, so the drive coefficients are
//! tabulated once per period at the step and half-step times instead of calling sin/cos of τ at
//! every stage.

use crate::error::{Error, Result};
use crate::model::{Drive, Model};

/// Bound on |v| beyond which a run is declared divergent.
pub const V_LIMIT: f64 = 1e6;

/// A control torque u(τ, β, v) that depends only on the instantaneous state (docs/model.md §5).
/// Schemes with memory (delay, adaptation) are integrated by `control` itself.
pub trait Torque {
    fn torque(&self, tau: f64, beta: f64, v: f64) -> f64;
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
    /// A stepper with `steps_per_period` steps per section period, the grid starting at `tau0`.
    pub fn new(model: Model, section: Section, steps_per_period: usize, tau0: f64) -> Self {
        let p = model.params;
        let n = steps_per_period.max(1);
        // The drive is periodic on the section grid when the other frequency is a whole
        // multiple of the section's (or its term is switched off).
        let multiple = |other: f64, omega: f64| {
            let r = other / omega;
            r >= 0.5 && (r - r.round()).abs() <= 1e-12 * r
        };
        let (omega, periodic) = match section {
            Section::Eta => (p.eta, p.d == 0.0 || multiple(p.eta_s, p.eta)),
            Section::EtaS => (p.eta_s, p.gamma == 0.0 || multiple(p.eta, p.eta_s)),
        };
        let period = std::f64::consts::TAU / omega;
        let h = period / n as f64;
        let table = periodic.then(|| {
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

    /// One RK4 step of x' = (v, f + u) from grid step `k`.
    #[inline(always)]
    pub fn step<T: Torque>(&self, k: u64, x: [f64; 2], u: &T) -> [f64; 2] {
        let [d0, d1, d2] = self.drives(k);
        let h = self.h;
        let m = &self.model;
        let t0 = self.tau(k);
        let (t1, t2) = (t0 + 0.5 * h, t0 + h);
        let (b, v) = (x[0], x[1]);
        let k1b = v;
        let k1v = m.accel(&d0, b, v) + u.torque(t0, b, v);
        let (b2, v2) = (b + 0.5 * h * k1b, v + 0.5 * h * k1v);
        let k2b = v2;
        let k2v = m.accel(&d1, b2, v2) + u.torque(t1, b2, v2);
        let (b3, v3) = (b + 0.5 * h * k2b, v + 0.5 * h * k2v);
        let k3b = v3;
        let k3v = m.accel(&d1, b3, v3) + u.torque(t1, b3, v3);
        let (b4, v4) = (b + h * k3b, v + h * k3v);
        let k4b = v4;
        let k4v = m.accel(&d2, b4, v4) + u.torque(t2, b4, v4);
        [
            b + h / 6.0 * (k1b + 2.0 * k2b + 2.0 * k3b + k4b),
            v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
        ]
    }

    /// One RK4 step of the state with its tangent matrix `w` (columns are tangent vectors):
    /// x' = (v, f), W' = J(τ, β) W with J = [[0, 1], [∂f/∂β, −c]] (variational equation).
    #[inline(always)]
    pub fn step_tangent(&self, k: u64, x: [f64; 2], w: [[f64; 2]; 2]) -> ([f64; 2], [[f64; 2]; 2]) {
        let [d0, d1, d2] = self.drives(k);
        let h = self.h;
        let m = &self.model;
        let c = m.params.c;
        // derivative of (β, v, W) given the drive
        let deriv = |dr: &Drive, b: f64, v: f64, w: &[[f64; 2]; 2]| {
            let (sb, cb) = b.sin_cos();
            let fb = m.df_dbeta_sc(dr, sb, cb);
            let a = m.accel_sc(dr, sb, cb, v);
            // W = [[w00, w01], [w10, w11]]: row 0 is δβ, row 1 is δv for the two columns
            let dw = [
                [w[1][0], w[1][1]],
                [fb * w[0][0] - c * w[1][0], fb * w[0][1] - c * w[1][1]],
            ];
            (v, a, dw)
        };
        let add = |x: [f64; 2], w: &[[f64; 2]; 2], s: f64, kb: f64, kv: f64, kw: &[[f64; 2]; 2]| {
            (
                [x[0] + s * kb, x[1] + s * kv],
                [
                    [w[0][0] + s * kw[0][0], w[0][1] + s * kw[0][1]],
                    [w[1][0] + s * kw[1][0], w[1][1] + s * kw[1][1]],
                ],
            )
        };
        let (k1b, k1v, k1w) = deriv(&d0, x[0], x[1], &w);
        let (x2, w2) = add(x, &w, 0.5 * h, k1b, k1v, &k1w);
        let (k2b, k2v, k2w) = deriv(&d1, x2[0], x2[1], &w2);
        let (x3, w3) = add(x, &w, 0.5 * h, k2b, k2v, &k2w);
        let (k3b, k3v, k3w) = deriv(&d1, x3[0], x3[1], &w3);
        let (x4, w4) = add(x, &w, h, k3b, k3v, &k3w);
        let (k4b, k4v, k4w) = deriv(&d2, x4[0], x4[1], &w4);
        let s = h / 6.0;
        let mut wn = w;
        for i in 0..2 {
            for j in 0..2 {
                wn[i][j] += s * (k1w[i][j] + 2.0 * k2w[i][j] + 2.0 * k3w[i][j] + k4w[i][j]);
            }
        }
        (
            [
                x[0] + s * (k1b + 2.0 * k2b + 2.0 * k3b + k4b),
                x[1] + s * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
            ],
            wn,
        )
    }
}

/// Err(Divergence) when the state is non-finite or |v| exceeds [`V_LIMIT`].
#[inline(always)]
pub fn check_finite(tau: f64, x: [f64; 2]) -> Result<()> {
    if x[0].is_finite() && x[1].abs() <= V_LIMIT {
        Ok(())
    } else {
        Err(Error::Divergence {
            tau,
            beta: x[0],
            v: x[1],
        })
    }
}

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
            check_finite(self.rk.tau(self.k), x)?;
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
