//! Stroboscopic (Poincaré) section: the state sampled once per section period (docs/model.md §3).

use crate::error::Result;
use crate::integrate::{check_finite, dopri5, state_rhs, DopriOptions, Trajectory};
use crate::model::Model;

/// Section points (β unwrapped, v) after `transient` periods: `count` consecutive samples at
/// τ_k = τ0 + k·Ts. Wrap β with [`crate::model::wrap_angle`] for display.
pub fn poincare_points(
    traj: &mut Trajectory,
    transient: usize,
    count: usize,
) -> Result<Vec<[f64; 2]>> {
    traj.skip_periods(transient)?;
    (0..count).map(|_| traj.advance_period()).collect()
}

/// The same section sampled with the adaptive reference integrator, each period integrated to
/// its exact end time.
pub fn poincare_points_dopri(
    model: &Model,
    x0: [f64; 2],
    tau0: f64,
    period: f64,
    transient: usize,
    count: usize,
    opts: &DopriOptions,
) -> Result<Vec<[f64; 2]>> {
    let mut x = dopri_advance(model, x0, tau0, period, transient, opts)?;
    let mut out = Vec::with_capacity(count);
    for k in 0..count {
        x = dopri_advance(
            model,
            x,
            tau0 + (transient + k) as f64 * period,
            period,
            1,
            opts,
        )?;
        out.push(x);
    }
    Ok(out)
}

/// The state `periods` section periods after (tau0, x0), by the adaptive integrator, each
/// period ended exactly on its section time.
pub fn dopri_advance(
    model: &Model,
    x0: [f64; 2],
    tau0: f64,
    period: f64,
    periods: usize,
    opts: &DopriOptions,
) -> Result<[f64; 2]> {
    let rhs = state_rhs(model);
    let mut x = x0;
    for k in 0..periods {
        let t0 = tau0 + k as f64 * period;
        x = dopri5(&rhs, t0, x, t0 + period, opts, |_| {})?;
        check_finite(t0 + period, x)?;
    }
    Ok(x)
}
