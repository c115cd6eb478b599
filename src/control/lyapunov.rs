//! The largest Lyapunov exponent under control, from two nearby trajectories renormalised once
//! per section period (Wolf, Swift, Swinney & Vastano 1985), in natural-log units per unit τ.
//!
//! The separation is taken in the controlled system's whole state: with delayed feedback that
//! state is the history segment of one delay, so the distance includes the mean squared
//! difference of (β, v) over [τ − τd, τ] and the renormalisation rescales the whole segment (as
//! jitcdde does for delay equations); the result is the largest exponent of the delay system.
//! With adaptive control μ is part of the state.

use crate::analysis::classify::{classify, PERIOD_TOL};
use crate::analysis::{Attractor, LyapunovEstimate};
use crate::control::{
    ConstantTorque, ControlledTrajectory, Effort, Gated, Law, LawContext, PeriodicTorque,
    SchemeKind, SlidingMode,
};
use crate::error::Result;
use crate::integrate::{check_finite, Rk4, Torque};
use crate::preset::Preset;

/// Two controlled trajectories a distance d0 apart.
#[derive(Debug, Clone)]
pub struct ControlledTwoTrajectory {
    pub fiducial: ControlledTrajectory,
    pub other: ControlledTrajectory,
    pub d0: f64,
    log_sum: f64,
    /// Running estimate after each period.
    pub running: Vec<f64>,
}

impl ControlledTwoTrajectory {
    /// Start with the second trajectory displaced by `d0` along (1, 1)/√2 in (β, v).
    pub fn new(traj: ControlledTrajectory, d0: f64) -> Self {
        let mut other = traj.clone();
        let s = d0 / std::f64::consts::SQRT_2;
        other.displace([s, s]);
        let d0 = other.separation_sq(&traj).sqrt();
        ControlledTwoTrajectory {
            fiducial: traj,
            other,
            d0,
            log_sum: 0.0,
            running: Vec::new(),
        }
    }

    /// Advance both one section period, accumulate ln(d/d0) and renormalise the separation of
    /// the whole state. Returns the fiducial section point.
    pub fn advance_period(&mut self) -> Result<[f64; 2]> {
        let a = self.fiducial.advance_period()?;
        self.other.advance_period()?;
        let d = self.other.separation_sq(&self.fiducial).sqrt().max(1e-300);
        self.log_sum += (d / self.d0).ln();
        self.other.rescale_towards(&self.fiducial, self.d0 / d);
        let t = (self.running.len() + 1) as f64 * self.fiducial.rk.period;
        self.running.push(self.log_sum / t);
        Ok(a)
    }

    /// The current estimate (λ2 NaN); the error bar is the largest deviation of the running
    /// value from the final one over the last quarter of the run (the engine's rule).
    pub fn estimate(&self) -> LyapunovEstimate {
        let n = self.running.len();
        let last = self.running.last().copied().unwrap_or(f64::NAN);
        let from = n.saturating_sub((n / 4).max(1));
        let err = self.running[from..]
            .iter()
            .fold(0.0f64, |e, r| e.max((r - last).abs()));
        LyapunovEstimate {
            exponents: [last, f64::NAN],
            error: [if n == 0 { f64::NAN } else { err }, f64::NAN],
            periods: n,
        }
    }
}

/// Initial (and renormalised) separation of the two trajectories. Larger than the engine's 1e-8:
/// strongly contracting controls (sliding mode, λ1 ≈ −λ = −2) shrink the separation by
/// e^{λ1 Ts} ≈ 2e-3 per period, and with β unwrapped to |β| ~ 1e3 on a rotation the
/// separation must stay well above the round-off of β (~1e-13); 1e-6 keeps it at ~1e-9.
pub const TWO_TRAJECTORY_D0: f64 = 1e-6;

/// What a controlled run reports.
#[derive(Debug, Clone)]
pub struct ControlledLyapunov {
    pub scheme: SchemeKind,
    /// λ1 of the controlled system (of the delay system for delayed feedback).
    pub lambda1: LyapunovEstimate,
    pub attractor: Attractor,
    /// Effort over the last periods.
    pub effort: Effort,
    /// Max |u| in the first period with the control on.
    pub initial_max_u: Option<f64>,
    /// Final μ (adaptive).
    pub mu: Option<f64>,
    /// The section points of the averaged periods.
    pub points: Vec<[f64; 2]>,
}

impl ControlledLyapunov {
    /// Whether λ1 is that of a delay system.
    pub fn is_delay_system(&self) -> bool {
        self.scheme == SchemeKind::Delayed
    }

    /// The `"control"` object of `lyapunov --json`.
    pub fn control_json(&self) -> serde_json::Value {
        let num = crate::cli::output::num;
        serde_json::json!({
            "scheme": self.scheme.name(),
            "rms_u": num(self.effort.rms),
            "max_u": num(self.effort.max),
            "effort_periods": self.effort.periods,
            "initial_max_u": self.initial_max_u.map(num),
            "mu": self.mu.map(num),
            "lambda1_of": if self.is_delay_system() {
                "the delay system (separation over the whole history segment)"
            } else {
                "the controlled flow"
            },
        })
    }
}

/// λ1 by two trajectories, the classification and the effort of the preset's controlled run:
/// `transient` periods discarded (the control switches on at its `start`), then `periods`
/// averaged.
pub fn controlled_lyapunov(p: &Preset) -> Result<ControlledLyapunov> {
    let mut traj = ControlledTrajectory::from_preset(p)?;
    traj.skip_periods(p.run.transient)?;
    let mut two = ControlledTwoTrajectory::new(traj, TWO_TRAJECTORY_D0);
    let points = (0..p.run.periods)
        .map(|_| two.advance_period())
        .collect::<Result<Vec<_>>>()?;
    let est = two.estimate();
    let f = &two.fiducial;
    Ok(ControlledLyapunov {
        scheme: p.control.scheme,
        attractor: classify(&points, est.exponents[0], est.error[0], PERIOD_TOL),
        lambda1: est,
        effort: f.effort(),
        initial_max_u: f.initial_max_u(),
        mu: f.mu(),
        points,
    })
}

/// The gradient (∂u/∂β, ∂u/∂v) of a stateless control law, for the variational equation of
/// the controlled flow.
pub trait TorqueGradient: Torque {
    fn gradient(&self, tau: f64, beta: f64, v: f64) -> [f64; 2];
}

impl TorqueGradient for ConstantTorque {
    fn gradient(&self, _tau: f64, _beta: f64, _v: f64) -> [f64; 2] {
        [0.0, 0.0]
    }
}

impl TorqueGradient for PeriodicTorque {
    fn gradient(&self, _tau: f64, _beta: f64, _v: f64) -> [f64; 2] {
        [0.0, 0.0]
    }
}

impl TorqueGradient for SlidingMode {
    /// With e = βd − β (∂e/∂β = −1) and s = e' + λe: ∂u/∂β = −∂f̂/∂β − λ K/Φ and
    /// ∂u/∂v = ĉ − λ − K/Φ inside the boundary layer (K = F + η); outside it (and for sgn)
    /// the switching term is locally constant.
    fn gradient(&self, tau: f64, beta: f64, v: f64) -> [f64; 2] {
        let (_e, _ed, s, _ad) = self.surface(tau, beta, v);
        let layer = if self.phi > 0.0 && s.abs() < self.phi {
            (self.f_bound + self.eta) / self.phi
        } else {
            0.0
        };
        [
            -self.fhat.df_dbeta(tau, beta) - self.lambda * layer,
            self.fhat.params.c - self.lambda - layer,
        ]
    }
}

impl<T: TorqueGradient> TorqueGradient for Gated<T> {
    fn gradient(&self, tau: f64, beta: f64, v: f64) -> [f64; 2] {
        if tau >= self.start {
            self.law.gradient(tau, beta, v)
        } else {
            [0.0, 0.0]
        }
    }
}

/// One RK4 step of the state and its tangent frame `w` (columns) under the law `u`:
/// x' = (v, f + u), W' = [[0, 1], [∂f/∂β + ∂u/∂β, −c + ∂u/∂v]] W.
pub fn step_tangent_with<T: TorqueGradient>(
    rk: &Rk4,
    k: u64,
    x: [f64; 2],
    w: [[f64; 2]; 2],
    u: &T,
) -> ([f64; 2], [[f64; 2]; 2]) {
    let d = rk.drives(k);
    let (h, t) = (rk.h, rk.tau(k));
    let m = &rk.model;
    let c = m.params.c;
    type State = ([f64; 2], [[f64; 2]; 2]);
    let deriv = |i: usize, tt: f64, s: &State| -> State {
        let ([b, v], w) = *s;
        let (sb, cb) = b.sin_cos();
        let [ub, uv] = u.gradient(tt, b, v);
        let jb = m.df_dbeta_sc(&d[i], sb, cb) + ub;
        let jv = -c + uv;
        (
            [v, m.accel_sc(&d[i], sb, cb, v) + u.torque(tt, b, v)],
            [
                [w[1][0], w[1][1]],
                [jb * w[0][0] + jv * w[1][0], jb * w[0][1] + jv * w[1][1]],
            ],
        )
    };
    let add = |s: &State, a: f64, k: &State| -> State {
        let mut r = *s;
        for i in 0..2 {
            r.0[i] += a * k.0[i];
            for j in 0..2 {
                r.1[i][j] += a * k.1[i][j];
            }
        }
        r
    };
    let y: State = (x, w);
    let k1 = deriv(0, t, &y);
    let k2 = deriv(1, t + 0.5 * h, &add(&y, 0.5 * h, &k1));
    let k3 = deriv(1, t + 0.5 * h, &add(&y, 0.5 * h, &k2));
    let k4 = deriv(2, t + h, &add(&y, h, &k3));
    let mut r = y;
    for k in [(&k1, 1.0), (&k2, 2.0), (&k3, 2.0), (&k4, 1.0)] {
        r = add(&r, h / 6.0 * k.1, k.0);
    }
    r
}

/// Gram–Schmidt QR of the 2×2 frame (columns): the orthonormal frame and diag(R).
pub fn gram_schmidt(w: [[f64; 2]; 2]) -> ([[f64; 2]; 2], [f64; 2]) {
    let (a, b) = ([w[0][0], w[1][0]], [w[0][1], w[1][1]]);
    let r11 = a[0].hypot(a[1]);
    let q1 = [a[0] / r11, a[1] / r11];
    let p = q1[0] * b[0] + q1[1] * b[1];
    let b2 = [b[0] - p * q1[0], b[1] - p * q1[1]];
    let r22 = b2[0].hypot(b2[1]);
    let q2 = [b2[0] / r22, b2[1] / r22];
    ([[q1[0], q2[0]], [q1[1], q2[1]]], [r11, r22])
}

/// The full spectrum (λ1, λ2) of the controlled flow by Benettin's method with the law's
/// Jacobian (QR after every step), for the stateless schemes (torque, periodic, sliding), and the mean divergence
/// −c + ⟨∂u/∂v⟩ that λ1 + λ2 must equal.
#[derive(Debug, Clone)]
pub struct ControlledSpectrum {
    pub estimate: LyapunovEstimate,
    pub mean_divergence: f64,
}

fn benettin_with<T: TorqueGradient>(
    rk: &Rk4,
    law: &T,
    x0: [f64; 2],
    transient: usize,
    periods: usize,
) -> Result<ControlledSpectrum> {
    let n = rk.steps_per_period;
    let mut x = x0;
    let mut k = 0u64;
    for _ in 0..transient * n {
        x = rk.step(k, x, law);
        k += 1;
    }
    check_finite(rk.tau(k), x)?;
    let mut w = [[1.0, 0.0], [0.0, 1.0]];
    let (mut sums, mut div) = ([0.0f64; 2], 0.0);
    let mut running = Vec::with_capacity(periods);
    for p in 0..periods {
        for _ in 0..n {
            div += -rk.model.params.c + law.gradient(rk.tau(k), x[0], x[1])[1];
            (x, w) = step_tangent_with(rk, k, x, w, law);
            k += 1;
            // re-orthonormalise every step: inside a sliding boundary layer λ2 ≈ −(F + η)/Φ,
            // and over a whole period the two columns would become parallel to round-off
            let (q, r) = gram_schmidt(w);
            w = q;
            sums[0] += r[0].ln();
            sums[1] += r[1].ln();
        }
        check_finite(rk.tau(k), x)?;
        let t = (p + 1) as f64 * rk.period;
        running.push([sums[0] / t, sums[1] / t]);
    }
    let last = running.last().copied().unwrap_or([f64::NAN; 2]);
    let from = running.len() - (running.len() / 4).max(1).min(running.len());
    let mut err = [0.0f64; 2];
    for r in &running[from..] {
        for i in 0..2 {
            err[i] = err[i].max((r[i] - last[i]).abs());
        }
    }
    Ok(ControlledSpectrum {
        estimate: LyapunovEstimate {
            exponents: last,
            error: err,
            periods,
        },
        mean_divergence: div / (periods * n) as f64,
    })
}

/// Benettin's spectrum of the preset's controlled flow, when the scheme is stateless
/// (torque, periodic, sliding); `None` for delayed and adaptive control, whose state is larger.
pub fn controlled_lyapunov_spectrum(p: &Preset) -> Result<Option<ControlledSpectrum>> {
    let rk = p.rk4()?;
    let ctx = LawContext {
        section: p.run.section,
        x_init: p.x0,
    };
    let law = Law::build(&p.control, &rk, ctx, 0, p.x0)?;
    let (t, n) = (p.run.transient, p.run.periods);
    Ok(match &law {
        Law::Torque(l) => Some(benettin_with(&rk, l, p.x0, t, n)?),
        Law::Periodic(l) => Some(benettin_with(&rk, l, p.x0, t, n)?),
        Law::Sliding(l) => Some(benettin_with(&rk, l, p.x0, t, n)?),
        _ => None,
    })
}
