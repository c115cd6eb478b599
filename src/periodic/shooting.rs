//! Shooting: periodic orbits as fixed points of the period map, an independent cross-check of
//! harmonic balance (Seydel, *Practical Bifurcation and Stability Analysis*, §7.3; Nayfeh &
//! Balachandran §7.1). Newton on G(x) = P^T(x) − x − (2π r, 0) = 0, where P^T integrates the
//! flow x' = (v, f) over one orbit period T = q·T_c (r whole turns for a running orbit). The
//! derivative DG = Φ(T) − I comes from the variational equation integrated with the state by
//! the adaptive Dormand–Prince 5(4) reference, so Φ(T) at the solution is also the monodromy
//! matrix whose eigenvalues are the Floquet multipliers.

use std::f64::consts::TAU;

use crate::error::{Error, Result};
use crate::integrate::{dopri5, tangent_rhs, DopriOptions};
use crate::model::Model;
use crate::periodic::floquet::{Floquet, Monodromy};

/// Settings of the shooting Newton iteration.
#[derive(Debug, Clone, Copy)]
pub struct ShootingConfig {
    /// Newton stops when |G(x)| < tol.
    pub tol: f64,
    pub max_iter: usize,
    /// Tolerances of the adaptive integrator.
    pub dopri: DopriOptions,
}

impl Default for ShootingConfig {
    fn default() -> Self {
        ShootingConfig {
            tol: 1e-10,
            max_iter: 30,
            dopri: DopriOptions {
                rtol: 1e-12,
                atol: 1e-13,
                ..DopriOptions::default()
            },
        }
    }
}

/// A periodic orbit found by shooting: its state at τ0 and its Floquet multipliers.
#[derive(Debug, Clone, Copy)]
pub struct ShootingOrbit {
    /// (β, v) at τ0 on the orbit.
    pub x0: [f64; 2],
    pub tau0: f64,
    pub period: f64,
    pub rotation: i64,
    pub floquet: Floquet,
    /// |G(x0)| at the solution.
    pub residual: f64,
    pub iterations: usize,
}

/// P^T(x) and Φ(T) from (τ0, x) by the adaptive integrator.
pub fn flow_with_monodromy(
    model: &Model,
    x: [f64; 2],
    tau0: f64,
    period: f64,
    opts: &DopriOptions,
) -> Result<([f64; 2], Monodromy)> {
    let y0 = [x[0], x[1], 1.0, 0.0, 0.0, 1.0];
    let y = dopri5(tangent_rhs(model), tau0, y0, tau0 + period, opts, |_| {})?;
    Ok(([y[0], y[1]], [[y[2], y[3]], [y[4], y[5]]]))
}

/// Newton on P^T(x) − x − (2πr, 0) from `guess`; T is the orbit period (q·T_c).
pub fn shoot(
    model: &Model,
    guess: [f64; 2],
    tau0: f64,
    period: f64,
    rotation: i64,
    cfg: &ShootingConfig,
) -> Result<ShootingOrbit> {
    let mut x = guess;
    let shift = TAU * rotation as f64;
    let mut last = f64::INFINITY;
    for it in 0..=cfg.max_iter {
        let (px, m) = flow_with_monodromy(model, x, tau0, period, &cfg.dopri)?;
        let g = [px[0] - x[0] - shift, px[1] - x[1]];
        let norm = g[0].hypot(g[1]);
        if norm < cfg.tol {
            return Ok(ShootingOrbit {
                x0: x,
                tau0,
                period,
                rotation,
                floquet: Floquet::from_monodromy(m, model.params.c, period),
                residual: norm,
                iterations: it,
            });
        }
        last = norm;
        if it == cfg.max_iter {
            break;
        }
        // (Φ − I) δ = −g
        let (a, b, c, d) = (m[0][0] - 1.0, m[0][1], m[1][0], m[1][1] - 1.0);
        let det = a * d - b * c;
        if det == 0.0 || !det.is_finite() {
            return Err(Error::NoConvergence(format!(
                "shooting: Phi - I is singular at iteration {it} (|G| = {norm:.3e}): a multiplier \
                 equals +1 (a fold)"
            )));
        }
        let dx = [(-d * g[0] + b * g[1]) / det, (c * g[0] - a * g[1]) / det];
        x = [x[0] + dx[0], x[1] + dx[1]];
    }
    Err(Error::NoConvergence(format!(
        "shooting did not converge: |P(x) - x| = {last:.3e} (tolerance {:.1e}) after {} Newton \
         iterations",
        cfg.tol, cfg.max_iter
    )))
}
