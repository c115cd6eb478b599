//! The period-doubling cascade by repeated branch switching q → 2q (Feigenbaum, "Quantitative
//! universality for a class of nonlinear transformations", J. Stat. Phys. 19 (1978);
//! docs/model.md §4 and docs/periodic.md).
//!
//! From an orbit of period q the branch is continued in one parameter until its first period
//! doubling (a multiplier through −1 of the RK4 monodromy, located by regula falsi). That
//! point is refined by Newton on the harmonic-balance residual and Hill's bordered test
//! function ([`refine_point`]), which gives the doubling value to the accuracy of the series,
//! and the critical anti-periodic eigenfunction. The period-2q branch is a pitchfork in the
//! doubled basis: one pseudo-arclength step from the period-q orbit written with period 2q
//! along that eigenfunction (the odd harmonics) lands on it. When harmonic balance cannot
//! make that step, the guess is refined by shooting (Dormand–Prince on the period map) and
//! fitted back into a series. The harmonics grow with q (N = `harmonics_per_q`·q). The
//! cascade ends when the series can no longer resolve the orbit (the truncation indicator,
//! non-convergence), at `max_subharmonic`, or when no doubling is found within the range.
//!
//! The ratios δn = (γn − γn−1)/(γn+1 − γn) of successive doubling values tend to Feigenbaum's
//! δ = 4.6692016… for a cascade of a smooth map with a quadratic maximum.

use std::f64::consts::TAU;

use crate::error::{Error, Result};
use crate::integrate::section::detect_period;
use crate::integrate::{Rk4, Section, Trajectory};
use crate::model::Model;
use crate::periodic::bifurcation_curve::{
    doubled_config, flip_direction, refine_point, CriticalPoint, CurveKind,
};
use crate::periodic::continuation::{
    arclength_step, continue_branch, with_param, ContinuationConfig, EventKind,
};
use crate::periodic::floquet::FLOQUET_STEPS_PER_PERIOD;
use crate::periodic::ihb::{fit_series, HarmonicBalance, HbOrbit};
use crate::periodic::shooting::{shoot, ShootingConfig};

/// Feigenbaum's constant δ.
pub const FEIGENBAUM_DELTA: f64 = 4.669_201_609_102_99;

/// Settings of a cascade.
#[derive(Debug, Clone, PartialEq)]
pub struct CascadeConfig {
    /// The parameter, and the range it is followed over (from the start orbit at `from`).
    pub param: String,
    pub from: f64,
    pub to: f64,
    /// The largest period (in common drive periods) a branch may have.
    pub max_subharmonic: usize,
    /// Harmonics per unit of q.
    pub harmonics_per_q: usize,
    /// Branch points allowed per level.
    pub max_points: usize,
}

impl CascadeConfig {
    pub fn new(param: &str, from: f64, to: f64) -> Self {
        CascadeConfig {
            param: param.into(),
            from,
            to,
            max_subharmonic: 32,
            harmonics_per_q: 12,
            max_points: 400,
        }
    }
}

/// One located doubling q → 2q.
#[derive(Debug, Clone, PartialEq)]
pub struct Doubling {
    /// The period (in common drive periods) of the orbit that doubles.
    pub q: usize,
    /// The doubling value from Hill's test function (harmonic-balance accuracy).
    pub param: f64,
    /// The value where the RK4 monodromy's multiplier crossed −1 on the branch.
    pub floquet_param: f64,
    /// The period-q orbit at the doubling.
    pub orbit: HbOrbit,
    /// Whether the step onto the period-2q branch needed shooting.
    pub via_shooting: bool,
}

/// A computed cascade.
#[derive(Debug, Clone)]
pub struct Cascade {
    pub param: String,
    pub doublings: Vec<Doubling>,
    /// Why it ended.
    pub stop_reason: String,
}

impl Cascade {
    /// δn = (γn − γn−1)/(γn+1 − γn) for n = 2 … (one fewer than the inner doublings).
    pub fn ratios(&self) -> Vec<f64> {
        feigenbaum_ratios(&self.doublings.iter().map(|d| d.param).collect::<Vec<_>>())
    }
}

/// δn = (γn − γn−1)/(γn+1 − γn) of successive doubling values.
pub fn feigenbaum_ratios(values: &[f64]) -> Vec<f64> {
    values
        .windows(3)
        .map(|w| (w[1] - w[0]) / (w[2] - w[1]))
        .collect()
}

/// Follow the cascade from the orbit `start` (of any period q, at `cfg.param` = `cfg.from`)
/// towards `cfg.to`. `report` is called with each doubling as it is located.
pub fn cascade(
    start: &HbOrbit,
    cfg: &CascadeConfig,
    mut report: impl FnMut(&Doubling),
) -> Result<Cascade> {
    let name = cfg.param.as_str();
    let mut orbit = start.clone();
    let mut from = cfg.from;
    let mut doublings: Vec<Doubling> = Vec::new();
    let dir = (cfg.to - cfg.from).signum();
    let stop_reason = loop {
        let q = orbit.config.subharmonic;
        // the next doubling is expected within about the last interval over δ: search up to
        // one and a half intervals past the last one
        let to = match doublings.as_slice() {
            [.., a, b] => {
                let reach = 1.5 * (b.param - a.param).abs();
                if dir > 0.0 {
                    (b.param + reach).min(cfg.to)
                } else {
                    (b.param - reach).max(cfg.to)
                }
            }
            _ => cfg.to,
        };
        let mut cc = ContinuationConfig::new(name, from, to);
        cc.stop_at = Some(EventKind::PeriodDoubling);
        cc.max_points = cfg.max_points;
        let branch = match continue_branch(&orbit, &cc) {
            Ok(b) => b,
            Err(e) => break format!("the period-{q} branch could not be continued: {e}"),
        };
        let Some(ev) = branch
            .events
            .iter()
            .find(|e| e.kind == EventKind::PeriodDoubling)
        else {
            break format!(
                "no period doubling on the period-{q} branch from {name} = {from} to {to} ({})",
                branch.stop_reason
            );
        };
        if ev.orbit.truncation > ev.orbit.config.truncation_tol {
            break format!(
                "the period-{q} orbit at the doubling is under-resolved with N = {} harmonics",
                ev.orbit.config.harmonics
            );
        }
        let point = match refine_point(&ev.orbit, CurveKind::PeriodDoubling, name) {
            Ok(p) => p,
            Err(e) => break format!("the doubling of the period-{q} orbit did not refine: {e}"),
        };
        let next = 2 * q;
        // the step onto the new branch may move the parameter by a small part of the last
        // interval only, so that it lands before the next doubling
        let max_offset = match doublings.last() {
            Some(last) => 0.1 * (point.param - last.param).abs(),
            None => 0.05 * (cfg.to - cfg.from).abs(),
        };
        let switched = if next > cfg.max_subharmonic {
            None
        } else {
            Some(switch_branch(&point, name, dir, max_offset, cfg))
        };
        let via_shooting = matches!(switched, Some(Ok((_, true))));
        let d = Doubling {
            q,
            param: point.param,
            floquet_param: ev.param,
            orbit: point.orbit.clone(),
            via_shooting,
        };
        report(&d);
        doublings.push(d);
        match switched {
            None => break format!("reached the largest period {}", cfg.max_subharmonic),
            Some(Err(e)) => {
                break format!("harmonic balance cannot follow the period-{next} orbit: {e}")
            }
            Some(Ok((o, _))) => {
                from = o.params.get(name).unwrap_or(point.param);
                orbit = o;
            }
        }
    };
    Ok(Cascade {
        param: cfg.param.clone(),
        doublings,
        stop_reason,
    })
}

/// Step from the refined doubling `point` onto the period-2q branch on the side `dir`; true
/// when shooting was needed.
fn switch_branch(
    point: &CriticalPoint,
    name: &str,
    dir: f64,
    max_offset: f64,
    cfg: &CascadeConfig,
) -> Result<(HbOrbit, bool)> {
    let base = &point.orbit;
    let mut cfg2 = doubled_config(&base.config);
    cfg2.harmonics = cfg.harmonics_per_q * cfg2.subharmonic;
    let doubled = base.doubled_coeffs(cfg2.harmonics);
    let eig = flip_direction(point, cfg2.harmonics);
    let scale = eig.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    if scale == 0.0 {
        return Err(Error::NoConvergence(
            "the flip eigenfunction vanishes".into(),
        ));
    }
    let mut last = None;
    for amp in [0.002, 0.005, 0.01, 0.02, 0.05, 0.1] {
        for sign in [1.0, -1.0] {
            let mut t: Vec<f64> = eig.iter().map(|e| sign * e / scale).collect();
            t.push(0.0);
            match arclength_step(cfg2, &base.params, name, (&doubled, point.param), &t, amp) {
                Ok(o) if o.least_subharmonic() == cfg2.subharmonic => {
                    let v = o.params.get(name).unwrap_or(f64::NAN);
                    // a supercritical doubling opens towards the unstable side: the next
                    // continuation runs on from there
                    let offset = (v - point.param) * dir;
                    if offset >= 0.0 && offset <= max_offset {
                        return Ok((o, false));
                    }
                    last = Some(Error::NoConvergence(format!(
                        "the step onto the period-{} branch reached {name} = {v}, not within \
                         {max_offset:.3e} past the doubling on the side of the continuation",
                        cfg2.subharmonic
                    )));
                }
                Ok(_) => {}
                Err(e) => last = Some(e),
            }
        }
    }
    // harmonic balance struggled: shoot from the guess a little past the doubling
    let span = (cfg.to - cfg.from).abs();
    for off in [1e-3, 1e-2] {
        let value = point.param + dir * (off * span).min(0.5 * max_offset);
        let guess: Vec<f64> = doubled
            .iter()
            .zip(&eig)
            .map(|(d, e)| d + 0.05 * e / scale)
            .collect();
        match shoot_and_fit(&with_param(&base.params, name, value)?, &guess, cfg2) {
            Ok(o) if o.least_subharmonic() == cfg2.subharmonic => return Ok((o, true)),
            Ok(_) => {}
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or_else(|| {
        Error::NoConvergence(format!(
            "every step from the doubling at {name} = {} fell back onto the period-{} orbit",
            point.param, base.config.subharmonic
        ))
    }))
}

/// Shooting from the state of the series `guess` at τ = 0, then the orbit sampled by RK4 and
/// fitted, and harmonic balance from that fit.
fn shoot_and_fit(
    params: &crate::model::Params,
    guess: &[f64],
    config: crate::periodic::HbConfig,
) -> Result<HbOrbit> {
    let model = Model::new(*params)?;
    let mut hb = HarmonicBalance::new(config)?;
    let (omega, period) = hb.omega_period(&model)?;
    let x0 = crate::periodic::ihb::series_state(guess, omega, config.rotation, 0.0);
    let shot = shoot(
        &model,
        x0,
        0.0,
        period,
        config.rotation,
        &ShootingConfig::default(),
    )?;
    let m = config.sample_count();
    let periods = (period / model.drive_period()).round().max(1.0) as usize;
    // steps per drive period a multiple of M / gcd(M, periods): the samples fall on steps
    let per = m / gcd(m, periods);
    let spp = (FLOQUET_STEPS_PER_PERIOD / 2).div_ceil(per) * per;
    let rk = Rk4::new(model, Section::Eta, spp, 0.0);
    let mut traj = Trajectory::new(rk, shot.x0);
    let stride = spp * periods / m;
    let mut beta = Vec::with_capacity(m);
    for _ in 0..m {
        beta.push(traj.x[0]);
        traj.advance(stride)?;
    }
    let c = fit_series(&beta, config.harmonics, config.rotation, omega, period);
    hb.solve(&model, &c)
}

/// The orbit `orbit` followed in `param` to `value` by continuation and solved there (the start
/// of a cascade or curve at a chosen parameter value, from an orbit found elsewhere).
pub fn follow_to(orbit: &HbOrbit, param: &str, value: f64) -> Result<HbOrbit> {
    let here = orbit
        .params
        .get(param)
        .ok_or_else(|| Error::Input(format!("unknown parameter '{param}'")))?;
    if here == value {
        return Ok(orbit.clone());
    }
    let branch = continue_branch(orbit, &ContinuationConfig::new(param, here, value))?;
    let (lo, hi) = (here.min(value), here.max(value));
    let last = branch.points.last().map(|p| p.param).unwrap_or(here);
    if last > lo && last < hi {
        return Err(Error::NoConvergence(format!(
            "the orbit could not be followed from {param} = {here} to {value}: {}",
            branch.stop_reason
        )));
    }
    // the branch point nearest the target, solved at the target itself
    let near = branch
        .points
        .iter()
        .min_by(|a, b| (a.param - value).abs().total_cmp(&(b.param - value).abs()))
        .map_or(orbit, |p| &p.orbit);
    let model = Model::new(with_param(&orbit.params, param, value)?)?;
    HarmonicBalance::new(near.config)?.solve(&model, &near.coeffs)
}

/// The period (in drive periods, up to `max_period`) of the attractor reached by RK4 from `x0`
/// at τ = 0 after `transient` drive periods, from `record` section points (None: no period
/// found, e.g. chaos or a slow approach).
pub fn simulated_period(
    model: &Model,
    x0: [f64; 2],
    transient: usize,
    record: usize,
    steps_per_period: usize,
    max_period: usize,
) -> Result<Option<usize>> {
    let rk = Rk4::new(*model, Section::Eta, steps_per_period, 0.0);
    let mut traj = Trajectory::new(rk, x0);
    traj.skip_periods(transient)?;
    let mut pts = Vec::with_capacity(record);
    for _ in 0..record {
        traj.advance(steps_per_period)?;
        pts.push([traj.x[0].rem_euclid(TAU), traj.x[1]]);
    }
    Ok(detect_period(&pts, max_period, 1e-6).map(|(p, _)| p))
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}
