//! Parameter scans under control (`pendulab control-scan`): for each value of one parameter the
//! classification, λ1 (two trajectories) and the control effort — e.g. the paper's Figure 8(b),
//! λ1 against γ2. Values run in parallel (rayon); each value's run is independent and
//! deterministic, and the rows come back in the order of the values.
//!
//! Under the stateless laws (none, constant and periodic torque, sliding mode) the values run
//! [`SCAN_BATCH`] at a time on the SIMD ensemble ([`ControlledEnsemble`]): each value takes two
//! lanes, its fiducial trajectory and the second one of the two-trajectory method, which is
//! displaced, measured and renormalised once per period exactly as [`controlled_lyapunov`]
//! does on the scalar [`ControlledTrajectory`](crate::control::ControlledTrajectory); the effort
//! is tallied per period in the lanes and kept by the same [`EffortMeter`]. Sliding mode reads
//! the scalar law of each value (its controller model f̂ and its target, evaluated by
//! [`Target::eval`] at the stage times). The other laws (and scans of the run settings
//! themselves) take the scalar path.

use std::sync::Arc;

use rayon::prelude::*;

use crate::analysis::classify::{classify, PERIOD_TOL};
use crate::analysis::controlled::{controlled_lyapunov, TWO_TRAJECTORY_D0};
use crate::analysis::lyapunov::{require_periods, RunningMean};
use crate::control::sliding::perturbed_params;
use crate::control::spec::Difference;
use crate::control::spec::{is_control_key, SchemeKind};
use crate::control::target::Target;
use crate::control::{EffortMeter, Law, EFFORT_WINDOW};
use crate::error::{Error, Result};
use crate::integrate::controlled_ensemble::{
    ControlledEnsemble, LaneLaw, SlidingLanes, TargetMotion,
};
use crate::integrate::ensemble::LANES;
use crate::model::Model;
use crate::preset::Preset;
use crate::registry::{linspace, Spacing};

/// Values one SIMD ensemble scans: two lanes each.
pub const SCAN_BATCH: usize = LANES / 2;

/// One value of a scan.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ScanRow {
    pub value: f64,
    /// `period-p`, `chaotic`, `quasi-periodic`, or `diverged`.
    pub classification: String,
    pub period: Option<usize>,
    pub lambda1: f64,
    pub lambda1_error: f64,
    pub rms_u: f64,
    pub max_u: f64,
    /// Final μ (adaptive).
    pub mu: Option<f64>,
}

/// The `--set` key a scan parameter names: a control key (bare, e.g. `T0`, or `control.T0`)
/// or any preset key (`gamma`, `beta0`, …).
pub fn scan_key(param: &str) -> String {
    let bare = param.strip_prefix("control.").unwrap_or(param);
    if is_control_key(bare) && bare != "scheme" {
        format!("control.{bare}")
    } else {
        param.to_string()
    }
}

/// `count` evenly spaced values from `from` to `to` (both included).
pub fn scan_values(from: f64, to: f64, count: usize) -> Result<Vec<f64>> {
    if !from.is_finite() || !to.is_finite() {
        return Err(Error::Input(format!(
            "--from/--to must be finite, got {from} and {to}"
        )));
    }
    if count == 0 {
        return Err(Error::Input("--count must be at least 1".into()));
    }
    Ok(linspace(from, to, count, Spacing::Fraction))
}

/// Scan `param` over `values` with `scheme` on, starting each run from the preset's state.
pub fn control_scan(
    base: &Preset,
    scheme: SchemeKind,
    param: &str,
    values: &[f64],
) -> Result<Vec<ScanRow>> {
    let key = scan_key(param);
    let mut template = base.clone();
    template.control.scheme = scheme;
    // check the key and the template once, before the parallel part
    let first = values.first().copied().unwrap_or(0.0);
    let mut probe = template.clone();
    probe.apply_overrides(&[format!("{key}={first}")])?;
    if key.starts_with("control.") && !probe.control.key_applies(&key["control.".len()..]) {
        return Err(Error::Input(format!(
            "--param {param} is not a parameter of scheme {} (its keys: start, {})",
            scheme.name(),
            scheme.keys().join(", ")
        )));
    }
    // the values integrate on the RK4 grid: one too fast for the step refuses the scan
    for &value in values {
        let mut p = template.clone();
        p.apply_overrides(&[format!("{key}={value}")])?;
        p.check_step().map_err(|e| {
            Error::Input(format!(
                "--param {param} = {}: {e}",
                crate::error::fmt_num(value)
            ))
        })?;
    }
    let presets = values
        .iter()
        .map(|&value| {
            let mut p = template.clone();
            p.apply_overrides(&[format!("{key}={value}")])?;
            Ok(p)
        })
        .collect::<Result<Vec<_>>>()?;
    if runs_in_lanes(&presets) {
        let batches = presets
            .par_chunks(SCAN_BATCH)
            .zip(values.par_chunks(SCAN_BATCH))
            .map(|(ps, vs)| scan_batch(ps, vs))
            .collect::<Result<Vec<_>>>()?;
        return Ok(batches.into_iter().flatten().collect());
    }
    presets
        .par_iter()
        .zip(values.par_iter())
        .map(|(p, &value)| {
            Ok(match controlled_lyapunov(p) {
                Ok(r) => ScanRow {
                    value,
                    classification: r.attractor.label(),
                    period: r.attractor.period(),
                    lambda1: r.lambda1.exponents[0],
                    lambda1_error: r.lambda1.error[0],
                    rms_u: r.effort.rms,
                    max_u: r.effort.max,
                    mu: r.mu,
                },
                Err(Error::Divergence { .. }) => diverged_row(value),
                Err(e) => return Err(e),
            })
        })
        .collect()
}

/// The row of a value whose run diverged.
fn diverged_row(value: f64) -> ScanRow {
    ScanRow {
        value,
        classification: "diverged".into(),
        period: None,
        lambda1: f64::NAN,
        lambda1_error: f64::NAN,
        rms_u: f64::NAN,
        max_u: f64::NAN,
        mu: None,
    }
}

/// How many values to hand [`control_scan`] at a time so that every core has whole work: a
/// SIMD batch per core for the laws that run in lanes, two values per core otherwise.
pub fn scan_chunk(scheme: SchemeKind) -> usize {
    let per_core = match scheme {
        SchemeKind::None | SchemeKind::Torque | SchemeKind::Periodic | SchemeKind::Sliding => {
            SCAN_BATCH
        }
        _ => 2,
    };
    per_core * rayon::current_num_threads().max(1)
}

/// Whether `presets` run in SIMD lanes: one stateless law (none, torque, periodic, sliding)
/// on the same run settings (grid, section, transient, periods).
pub fn runs_in_lanes(presets: &[Preset]) -> bool {
    let Some(first) = presets.first() else {
        return false;
    };
    matches!(
        first.control.scheme,
        SchemeKind::None | SchemeKind::Torque | SchemeKind::Periodic | SchemeKind::Sliding
    ) && presets
        .iter()
        .all(|p| p.run == first.run && p.control.scheme == first.control.scheme)
}

/// The target of a tracking law as the lanes read it: the scalar law's own evaluation.
impl TargetMotion for Target {
    fn eval(&self, tau: f64) -> [f64; 3] {
        Target::eval(self, tau)
    }
}

/// The sliding-mode law of every preset in lanes: λ, η, F, Φ, start and f̂ (c, γ, ρ off by the
/// model error, [`perturbed_params`]) as `SlidingMode::new` takes them from the preset, and the
/// target of its scalar law as its controlled trajectory builds it. Presets that differ only in
/// those law settings share one target (a recorded orbit is recorded once). Err when a law
/// cannot be built, or when the presets differ in the difference.
fn sliding_lanes(presets: &[Preset]) -> Result<SlidingLanes> {
    let n = presets.len();
    let mut sl = SlidingLanes {
        lambda: Vec::with_capacity(n),
        eta: Vec::with_capacity(n),
        f_bound: Vec::with_capacity(n),
        phi: Vec::with_capacity(n),
        start: Vec::with_capacity(n),
        fhat: Vec::with_capacity(n),
        target: Vec::with_capacity(n),
        wrapped: true,
    };
    let mut built: Vec<(&Preset, Arc<dyn TargetMotion>)> = Vec::new();
    for p in presets {
        let shared = built.iter().find(|(q, _)| same_target(q, p));
        let target = match shared {
            Some((_, t)) => t.clone(),
            None => {
                let traj = p.controlled_trajectory()?;
                let Law::Sliding(g) = traj.law() else {
                    return Err(Error::Input(format!(
                        "control-scan: scheme {} is not sliding mode",
                        p.control.scheme.name()
                    )));
                };
                let t: Arc<dyn TargetMotion> = Arc::new(g.law.target.clone());
                built.push((p, t.clone()));
                t
            }
        };
        let c = &p.control;
        if c.difference != presets[0].control.difference {
            return Err(Error::Input(
                "control-scan: the values differ in control.difference".into(),
            ));
        }
        let rk = p.rk4()?;
        sl.lambda.push(c.lambda);
        sl.eta.push(c.eta);
        sl.f_bound.push(c.f_bound);
        sl.phi.push(c.phi);
        sl.start.push(c.start);
        sl.fhat.push(Model::new(perturbed_params(
            &rk.model.params,
            c.model_error,
        ))?);
        sl.target.push(target);
    }
    sl.wrapped = presets[0].control.difference == Difference::Wrapped;
    Ok(sl)
}

/// Whether the sliding-mode target of `b` is that of `a`: the presets differ at most in the
/// law's own settings (λ, η, F, Φ, the model error, start), none of which the target reads.
fn same_target(a: &Preset, b: &Preset) -> bool {
    let mut c = b.clone();
    let (x, y) = (&mut c.control, &a.control);
    (x.lambda, x.eta, x.f_bound, x.phi, x.model_error, x.start) =
        (y.lambda, y.eta, y.f_bound, y.phi, y.model_error, y.start);
    c == *a
}

/// The law of `presets` in SIMD lanes, when [`runs_in_lanes`] says they do (and, for sliding
/// mode, every law could be built); `None` otherwise.
pub fn lane_law(presets: &[Preset]) -> Option<LaneLaw> {
    if !runs_in_lanes(presets) {
        return None;
    }
    let first = &presets[0];
    let each = |f: fn(&Preset) -> f64| presets.iter().map(f).collect::<Vec<_>>();
    Some(match first.control.scheme {
        SchemeKind::None => LaneLaw::None,
        SchemeKind::Torque => LaneLaw::Constant {
            t0: each(|p| p.control.t0),
            start: each(|p| p.control.start),
        },
        SchemeKind::Periodic => LaneLaw::Periodic {
            gamma2: each(|p| p.control.gamma2),
            omega: each(|p| p.control.omega),
            start: each(|p| p.control.start),
        },
        SchemeKind::Sliding => LaneLaw::Sliding(sliding_lanes(presets).ok()?),
        _ => return None,
    })
}

/// Lane `i` of `law` repeated: the fiducial lanes then the second trajectories'.
fn doubled(law: LaneLaw) -> LaneLaw {
    let twice = |x: Vec<f64>| x.iter().chain(&x).copied().collect::<Vec<_>>();
    match law {
        LaneLaw::None => LaneLaw::None,
        LaneLaw::Constant { t0, start } => LaneLaw::Constant {
            t0: twice(t0),
            start: twice(start),
        },
        LaneLaw::Periodic {
            gamma2,
            omega,
            start,
        } => LaneLaw::Periodic {
            gamma2: twice(gamma2),
            omega: twice(omega),
            start: twice(start),
        },
        LaneLaw::Sliding(sl) => LaneLaw::Sliding(SlidingLanes {
            lambda: twice(sl.lambda),
            eta: twice(sl.eta),
            f_bound: twice(sl.f_bound),
            phi: twice(sl.phi),
            start: twice(sl.start),
            fhat: sl.fhat.iter().chain(&sl.fhat).copied().collect(),
            // the two trajectories of a value share its target: evaluated once per stage time
            target: sl.target.iter().chain(&sl.target).cloned().collect(),
            wrapped: sl.wrapped,
        }),
    }
}

/// |a − b|² in (β, v), as the scalar separation of two stateless runs.
fn separation_sq(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
}

/// The rows of at most [`SCAN_BATCH`] values on one SIMD ensemble (lanes i and n + i: the
/// fiducial and the second trajectory of value i), the steps of [`controlled_lyapunov`].
pub fn scan_batch(presets: &[Preset], values: &[f64]) -> Result<Vec<ScanRow>> {
    let (n, run) = (presets.len(), presets[0].run);
    require_periods(run.periods)?;
    let mut models = Vec::with_capacity(2 * n);
    for p in presets {
        let rk = p.rk4()?;
        p.control.validate_on(&rk)?;
        models.push(rk.model);
    }
    let no_law = || Error::Input("control-scan: these runs have no SIMD law".into());
    let law = match presets[0].control.scheme {
        // the law's own error when one cannot be built
        SchemeKind::Sliding if runs_in_lanes(presets) => LaneLaw::Sliding(sliding_lanes(presets)?),
        _ => lane_law(presets).ok_or_else(no_law)?,
    };
    models.extend_from_within(..);
    let x0: Vec<[f64; 2]> = presets.iter().chain(presets).map(|p| p.x0).collect();
    let mut e = ControlledEnsemble::new(
        &models,
        &x0,
        &doubled(law),
        run.section,
        run.steps_per_period,
        run.tau0,
    )?;
    let mut meters = vec![EffortMeter::new(EFFORT_WINDOW); n];
    for _ in 0..run.transient {
        e.advance_period();
        for (i, m) in meters.iter_mut().enumerate() {
            m.record_period(e.period_effort(i));
        }
    }
    // the second trajectory displaced by d0 along (1, 1)/√2
    let s = TWO_TRAJECTORY_D0 / std::f64::consts::SQRT_2;
    let d0: Vec<f64> = (0..n)
        .map(|i| {
            let x = e.state(i);
            let other = [x[0] + s, x[1] + s];
            e.set_state(n + i, other);
            separation_sq(other, x).sqrt()
        })
        .collect();
    let mut log_sum = vec![0.0; n];
    let mut history = vec![RunningMean::default(); n];
    let mut points = vec![Vec::with_capacity(run.periods); n];
    for _ in 0..run.periods {
        if e.all_diverged() {
            break;
        }
        e.advance_period();
        for i in 0..n {
            meters[i].record_period(e.period_effort(i));
            let (a, b) = (e.state(i), e.state(n + i));
            let d = separation_sq(b, a).sqrt().max(1e-300);
            log_sum[i] += (d / d0[i]).ln();
            let scale = d0[i] / d;
            e.set_state(
                n + i,
                [a[0] + scale * (b[0] - a[0]), a[1] + scale * (b[1] - a[1])],
            );
            let t = (history[i].running.len() + 1) as f64 * e.rk4(i).period;
            history[i].running.push([log_sum[i] / t, f64::NAN]);
            points[i].push(a);
        }
    }
    Ok((0..n)
        .map(|i| {
            if e.status(i).is_err() || e.status(n + i).is_err() {
                return diverged_row(values[i]);
            }
            let running = &history[i].running;
            let lambda1 = running.last().map_or(f64::NAN, |r| r[0]);
            let error = history[i].error()[0];
            let attractor = classify(&points[i], lambda1, error, PERIOD_TOL);
            let effort = meters[i].effort();
            ScanRow {
                value: values[i],
                classification: attractor.label(),
                period: attractor.period(),
                lambda1,
                lambda1_error: error,
                rms_u: effort.rms,
                max_u: effort.max,
                mu: None,
            }
        })
        .collect())
}
