//! Bifurcation diagrams (docs/model.md §4, the paper's Figures 6 and 8(b)): the stroboscopic section
//! (β, v) after the transient — and optionally λ1 — for each value of one swept parameter.
//!
//! Two ways to choose the initial state of each value:
//! - **fresh**: the preset's initial state for every value; values are independent, integrated
//!   [`LANES`] at a time by the SIMD [`Ensemble`] and spread over the rayon pool;
//! - **follow** (attractor continuation): each value starts from the last state of the previous
//!   one, so the sweep follows one attractor until it disappears; inherently sequential along a
//!   direction. `both_ways` runs the up and the down sweep side by side (two ensemble lanes),
//!   which shows hysteresis where attractors coexist.
//!
//! With `lyapunov`, each value is integrated with its tangent frame by the scalar RK4 of
//! Benettin's method ([`lyapunov_spectrum`]) instead, and λ1 comes with the section points.
//!
//! Columns are delivered to a callback as they finish (from worker threads, in any order; each
//! carries its index), so a front end can draw the diagram while it grows; an `AtomicBool` stops
//! the sweep early. The result — sorted by direction and index — is identical whatever the
//! number of threads: every value's arithmetic is independent of the grouping.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::analysis::classify::{classify, detect_period, Attractor, MAX_PERIOD, PERIOD_TOL};
use crate::analysis::controlled::controlled_lyapunov;
use crate::analysis::controlled::controlled_section_points;
use crate::analysis::lyapunov::{error_bar, lyapunov_spectrum};
use crate::error::{Error, Result};
use crate::integrate::ensemble::{batch_section_points, Ensemble, LANES};
use crate::integrate::tangent_ensemble::{ensemble_lyapunov_spectra, LaneSpectrum};
use crate::model::Model;
use crate::preset::Preset;
use crate::registry::{self, linspace, ControlParam, ModelParam, ParamId, Spacing};

/// Section periods recorded per value when a sweep does not say.
pub const DEFAULT_SWEEP_PERIODS: usize = 100;

/// A parameter that a sweep can vary, looked up by name in the registry. Model parameters use
/// their docs/model.md names; control parameters their `[control]` key, as `control.K` or bare
/// (`K`, `T0`, …).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweptParameter {
    /// A field of [`crate::model::Params`].
    Model(ModelParam),
    /// A numeric key of the preset's `[control]` table (the scheme must be on).
    Control(ControlParam),
}

/// The numeric `[control]` keys a sweep can vary.
fn numeric_control_keys() -> impl Iterator<Item = ControlParam> {
    ControlParam::ALL
        .into_iter()
        .filter(|p| p.entry().kind.is_numeric())
}

impl SweptParameter {
    /// Look a parameter up by name; the error lists what can be swept.
    pub fn parse(name: &str) -> Result<Self> {
        let name = name.trim();
        if let Some(p) = ModelParam::parse(name) {
            return Ok(SweptParameter::Model(p));
        }
        // `control.k` in any case; a bare key only as spelled (so `omega` is not Ω)
        let found = match name.strip_prefix("control.") {
            Some(k) => numeric_control_keys().find(|c| c.name().eq_ignore_ascii_case(k)),
            None => numeric_control_keys().find(|c| c.name() == name),
        };
        if let Some(k) = found {
            return Ok(SweptParameter::Control(k));
        }
        Err(Error::Input(format!(
            "--param {name}: unknown parameter '{name}'; sweepable parameters are {} and the \
             control keys control.{}",
            registry::names(&registry::MODEL),
            numeric_control_keys()
                .map(ControlParam::name)
                .collect::<Vec<_>>()
                .join(", control.")
        )))
    }

    /// The docs/model.md name, or the control key.
    pub fn name(&self) -> &'static str {
        match self {
            SweptParameter::Model(p) => p.name(),
            SweptParameter::Control(p) => p.name(),
        }
    }

    /// The paper's symbol, for axis labels (γ, η, η_s, ρ, …; control keys as they are).
    pub fn symbol(&self) -> &'static str {
        match self {
            SweptParameter::Model(p) => p.entry().symbol,
            SweptParameter::Control(p) => p.name(),
        }
    }

    /// The preset with this parameter set to `value` (typed, through the registry), validated
    /// (the error names the field) and its RK4 step checked ([`Preset::check_step`]).
    pub fn apply(&self, preset: &Preset, value: f64) -> Result<Preset> {
        let swept = |e: Error| match e {
            Error::InvalidParameter { field, rule, value } => Error::InvalidParameter {
                field: format!("{field} (swept value)"),
                rule,
                value,
            },
            e => e,
        };
        let mut p = preset.clone();
        let id = match *self {
            SweptParameter::Model(m) => ParamId::Model(m),
            SweptParameter::Control(k) => {
                if !p.control.is_active() {
                    return Err(Error::Input(format!(
                        "--param control.{}: no control scheme is on; choose one with \
                         --control SCHEME or a control preset",
                        k.name()
                    )));
                }
                ParamId::Control(k)
            }
        };
        p.set_value(id, value).map_err(swept)?;
        p.validate().map_err(swept)?;
        // sweeps integrate on the RK4 grid: a value too fast for the step is refused
        p.check_step()?;
        Ok(p)
    }
}

/// The paper's notation for a docs/model.md name (any other name comes back unchanged).
pub use crate::registry::paper_symbol;

/// How each value's initial state is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Seeding {
    /// The preset's initial state for every value.
    #[default]
    Fresh,
    /// The last state of the previous value (attractor continuation).
    Follow,
}

/// Direction of a follow sweep (fresh sweeps are `Up`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    Up,
    Down,
}

/// The options of a sweep besides its range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SweepOptions {
    pub seeding: Seeding,
    /// Follow up and down (only with `Seeding::Follow`).
    pub both_ways: bool,
    /// λ1 per value.
    pub lyapunov: bool,
}

/// A validated sweep: the base preset, the parameter, its values and the options.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    pub base: Preset,
    pub param: SweptParameter,
    /// The swept values, increasing from `from` to `to` (as given).
    pub values: Vec<f64>,
    pub seeding: Seeding,
    /// Follow up and down (only with `Seeding::Follow`).
    pub both_ways: bool,
    /// λ1 per value (Benettin, scalar tangent RK4).
    pub lyapunov: bool,
}

impl SweepSpec {
    /// Check everything before any work: a known parameter, `count` ≥ 1, `from` ≠ `to`, both
    /// finite, and every swept value giving a valid model (e.g. d < 1).
    pub fn new(
        base: Preset,
        param: &str,
        (from, to, count): (f64, f64, usize),
        options: SweepOptions,
    ) -> Result<Self> {
        let SweepOptions {
            seeding,
            both_ways,
            lyapunov,
        } = options;
        let param = SweptParameter::parse(param)?;
        let values = sweep_values(param.name(), from, to, count)?;
        for &v in &values {
            param.apply(&base, v)?;
        }
        if both_ways && seeding != Seeding::Follow {
            return Err(Error::Input(
                "--both-ways needs --follow (a fresh sweep has no direction)".into(),
            ));
        }
        Ok(SweepSpec {
            base,
            param,
            values,
            seeding,
            both_ways,
            lyapunov,
        })
    }

    /// Number of columns the sweep produces.
    pub fn column_count(&self) -> usize {
        self.values.len() * if self.both_ways { 2 } else { 1 }
    }
}

/// `count` evenly spaced values from `from` to `to` for parameter `name`, or a clear error.
pub fn sweep_values(name: &str, from: f64, to: f64, count: usize) -> Result<Vec<f64>> {
    if !from.is_finite() || !to.is_finite() {
        return Err(Error::Input(format!(
            "{name}: the range {from} .. {to} must be finite"
        )));
    }
    if count == 0 {
        return Err(Error::Input(format!(
            "{name}: the count must be at least 1, got 0"
        )));
    }
    if from == to {
        return Err(Error::Input(format!(
            "{name}: the range is empty (from = to = {from}); give two different ends"
        )));
    }
    Ok(linspace(from, to, count, Spacing::Numpy))
}

/// A finished run of one value: section points and λ1 with its error bar (if computed).
type ValueRun = Result<(Vec<[f64; 2]>, Option<(f64, f64)>)>;

/// One value of the sweep: its section points and what they show.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Column {
    /// Position of the value in [`SweepSpec::values`].
    pub index: usize,
    pub value: f64,
    pub direction: Direction,
    /// Section points (β unwrapped, v) after the transient; empty when the run diverged.
    pub points: Vec<[f64; 2]>,
    /// λ1 per unit τ (with `lyapunov`).
    pub lambda1: Option<f64>,
    /// Period-p, or chaotic / quasi-periodic when λ1 was computed; None when the section is not
    /// periodic and λ1 was not asked for, or the run diverged.
    pub attractor: Option<Attractor>,
    /// The divergence message, if the run diverged.
    pub diverged: Option<String>,
}

impl Column {
    fn new(index: usize, value: f64, direction: Direction, run: ValueRun) -> Self {
        match run {
            Ok((points, lyap)) => {
                // without λ1 a non-periodic section is only "not periodic" (None)
                let attractor = match lyap {
                    Some((l1, err)) => Some(classify(&points, l1, err, PERIOD_TOL)),
                    None => detect_period(&points, MAX_PERIOD, PERIOD_TOL)
                        .map(|(period, rotation)| Attractor::Periodic { period, rotation }),
                };
                Column {
                    index,
                    value,
                    direction,
                    points,
                    lambda1: lyap.map(|l| l.0),
                    attractor,
                    diverged: None,
                }
            }
            Err(e) => Column {
                index,
                value,
                direction,
                points: Vec::new(),
                lambda1: None,
                attractor: None,
                diverged: Some(e.to_string()),
            },
        }
    }

    /// The period of the section, if periodic.
    pub fn period(&self) -> Option<usize> {
        self.attractor.as_ref().and_then(Attractor::period)
    }
}

/// The whole diagram.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Diagram {
    pub param: &'static str,
    pub seeding: Seeding,
    /// Sorted by direction (up first), then index.
    pub columns: Vec<Column>,
    /// False when the sweep was stopped through the cancel flag.
    pub complete: bool,
}

/// Run a sweep on the current rayon pool, handing each column to `on_column` as it finishes.
/// `cancel` (checked between columns) stops it early.
pub fn run_sweep(
    spec: &SweepSpec,
    on_column: impl Fn(&Column) + Sync,
    cancel: Option<&AtomicBool>,
) -> Result<Diagram> {
    let stopped = || cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let presets: Vec<Preset> = spec
        .values
        .iter()
        .map(|&v| spec.param.apply(&spec.base, v))
        .collect::<Result<_>>()?;
    let mut columns = if spec.base.control.is_active() {
        controlled_columns(spec, &presets, &on_column, &stopped)
    } else {
        match spec.seeding {
            Seeding::Fresh => fresh_columns(spec, &presets, &on_column, &stopped)?,
            Seeding::Follow => follow_columns(spec, &presets, &on_column, &stopped)?,
        }
    };
    columns.sort_by_key(|c| (c.direction, c.index));
    Ok(Diagram {
        param: spec.param.name(),
        seeding: spec.seeding,
        complete: columns.len() == spec.column_count(),
        columns,
    })
}

/// The run settings all values share (the ensemble needs one grid).
fn grid(p: &Preset) -> (crate::integrate::Section, usize, f64) {
    (p.run.section, p.run.steps_per_period, p.run.tau0)
}

/// Section points, λ1 (value, error bar) and the final state of one value from `x0`, by Benettin
/// on scalar RK4.
struct LyapunovRun {
    points: Vec<[f64; 2]>,
    lambda1: (f64, f64),
    last: [f64; 2],
}

fn lyapunov_run(p: &Preset, x0: [f64; 2]) -> Result<LyapunovRun> {
    let (est, points) = lyapunov_spectrum(p.rk4()?, x0, p.run.transient, p.run.periods)?;
    Ok(LyapunovRun {
        last: points.last().copied().unwrap_or(x0),
        lambda1: (est.exponents[0], est.error[0]),
        points,
    })
}

/// λ1 (value, error bar) of one lane of the tangent ensemble: the last running value and the
/// error bar of [`Benettin`](crate::analysis::lyapunov::Benettin)'s estimate.
pub(crate) fn lane_lambda1(s: &LaneSpectrum) -> (f64, f64) {
    let l1 = s.running.last().map_or(f64::NAN, |r| r[0]);
    (l1, error_bar(&s.running)[0])
}

/// Section points (and λ1 by two trajectories) of one value with the preset's control scheme
/// on, from `x0`, by the scalar controlled RK4 (the SIMD ensemble has no control laws).
fn controlled_run(p: &Preset, x0: [f64; 2], lyapunov: bool) -> Result<LyapunovRunOrPoints> {
    let mut p = p.clone();
    p.x0 = x0;
    if lyapunov {
        let r = controlled_lyapunov(&p)?;
        let last = r.points.last().copied().unwrap_or(x0);
        return Ok((
            r.points,
            Some((r.lambda1.exponents[0], r.lambda1.error[0])),
            last,
        ));
    }
    let points = controlled_section_points(&p)?;
    let last = points.last().copied().unwrap_or(x0);
    Ok((points, None, last))
}

/// Section points, λ1 (value, error bar) if computed, and the final state.
type LyapunovRunOrPoints = (Vec<[f64; 2]>, Option<(f64, f64)>, [f64; 2]);

/// The scalar path of sweeps with a control scheme on: fresh values in parallel, followed
/// values in sequence along each direction.
fn controlled_columns(
    spec: &SweepSpec,
    presets: &[Preset],
    on_column: &(impl Fn(&Column) + Sync),
    stopped: &(impl Fn() -> bool + Sync),
) -> Vec<Column> {
    let n = presets.len();
    if spec.seeding == Seeding::Fresh {
        return (0..n)
            .into_par_iter()
            .filter_map(|i| {
                if stopped() {
                    return None;
                }
                let run = controlled_run(&presets[i], spec.base.x0, spec.lyapunov)
                    .map(|(pts, l, _)| (pts, l));
                let col = Column::new(i, spec.values[i], Direction::Up, run);
                on_column(&col);
                Some(col)
            })
            .collect();
    }
    let lanes = directions(spec, n);
    lanes
        .par_iter()
        .map(|(dir, order)| {
            let mut x = spec.base.x0;
            let mut out = Vec::with_capacity(n);
            for &i in order {
                if stopped() {
                    break;
                }
                let run = controlled_run(&presets[i], x, spec.lyapunov);
                x = run.as_ref().map_or(spec.base.x0, |r| r.2);
                let col = Column::new(i, spec.values[i], *dir, run.map(|(pts, l, _)| (pts, l)));
                on_column(&col);
                out.push(col);
            }
            out
        })
        .collect::<Vec<_>>()
        .into_iter()
        .flatten()
        .collect()
}

fn fresh_columns(
    spec: &SweepSpec,
    presets: &[Preset],
    on_column: &(impl Fn(&Column) + Sync),
    stopped: &(impl Fn() -> bool + Sync),
) -> Result<Vec<Column>> {
    let base = &spec.base;
    let indices: Vec<usize> = (0..presets.len()).collect();
    let (section, n, tau0) = grid(base);
    let batches: Vec<Vec<Column>> = indices
        .par_chunks(LANES)
        .map(|chunk| {
            if stopped() {
                return Ok(Vec::new());
            }
            let models: Vec<Model> = chunk
                .iter()
                .map(|&i| presets[i].model())
                .collect::<Result<_>>()?;
            let x0 = vec![base.x0; chunk.len()];
            let (transient, periods) = (base.run.transient, base.run.periods);
            // the section points (and λ1) of every value: the SIMD tangent ensemble when λ1 is
            // asked for, the plain ensemble otherwise
            let runs: Vec<ValueRun> = if spec.lyapunov {
                ensemble_lyapunov_spectra(&models, &x0, section, n, tau0, transient, periods)?
                    .into_iter()
                    .map(|run| {
                        run.map(|s| {
                            let lambda1 = lane_lambda1(&s);
                            (s.points, Some(lambda1))
                        })
                    })
                    .collect()
            } else {
                batch_section_points(&models, &x0, section, n, tau0, transient, periods)?
                    .into_iter()
                    .map(|run| run.map(|p| (p, None)))
                    .collect()
            };
            Ok(chunk
                .iter()
                .zip(runs)
                .map(|(&i, run)| {
                    let col = Column::new(i, spec.values[i], Direction::Up, run);
                    on_column(&col);
                    col
                })
                .collect())
        })
        .collect::<Result<_>>()?;
    Ok(batches.into_iter().flatten().collect())
}

/// The directions of a follow sweep with the value order of each (up, and down with
/// `both_ways`).
fn directions(spec: &SweepSpec, n: usize) -> Vec<(Direction, Vec<usize>)> {
    let mut lanes = vec![(Direction::Up, (0..n).collect())];
    if spec.both_ways {
        lanes.push((Direction::Down, (0..n).rev().collect()));
    }
    lanes
}

fn follow_columns(
    spec: &SweepSpec,
    presets: &[Preset],
    on_column: &(impl Fn(&Column) + Sync),
    stopped: &(impl Fn() -> bool + Sync),
) -> Result<Vec<Column>> {
    let n = presets.len();
    let lanes = directions(spec, n);
    let mut columns = Vec::with_capacity(spec.column_count());
    if spec.lyapunov {
        let per_direction: Vec<Vec<Column>> = lanes
            .par_iter()
            .map(|(dir, order)| {
                let mut x = spec.base.x0;
                let mut out = Vec::with_capacity(n);
                for &i in order {
                    if stopped() {
                        break;
                    }
                    let run = lyapunov_run(&presets[i], x);
                    // a diverged value restarts the continuation from the preset's state
                    x = run.as_ref().map_or(spec.base.x0, |r| r.last);
                    let col = Column::new(
                        i,
                        spec.values[i],
                        *dir,
                        run.map(|r| (r.points, Some(r.lambda1))),
                    );
                    on_column(&col);
                    out.push(col);
                }
                out
            })
            .collect();
        columns.extend(per_direction.into_iter().flatten());
        return Ok(columns);
    }
    // both directions advance together, one ensemble lane each
    let (section, steps, tau0) = grid(&spec.base);
    let mut x: Vec<[f64; 2]> = vec![spec.base.x0; lanes.len()];
    for step in 0..n {
        if stopped() {
            break;
        }
        let idx: Vec<usize> = lanes.iter().map(|(_, order)| order[step]).collect();
        let models: Vec<Model> = idx
            .iter()
            .map(|&i| presets[i].model())
            .collect::<Result<_>>()?;
        let mut e = Ensemble::new(&models, &x, section, steps, tau0)?;
        e.skip_periods(spec.base.run.transient);
        let mut pts = vec![Vec::with_capacity(spec.base.run.periods); idx.len()];
        for _ in 0..spec.base.run.periods {
            if e.all_diverged() {
                break;
            }
            e.advance_period();
            for (lane, p) in pts.iter_mut().enumerate() {
                p.push(e.state(lane));
            }
        }
        for (lane, (&i, p)) in idx.iter().zip(pts).enumerate() {
            let run = e.status(lane).map(|()| (p, None));
            x[lane] = if run.is_ok() {
                e.state(lane)
            } else {
                spec.base.x0
            };
            let col = Column::new(i, spec.values[i], lanes[lane].0, run);
            on_column(&col);
            columns.push(col);
        }
    }
    Ok(columns)
}

/// The parameter value where the section period changes, located by bisection between `lo`
/// (where the period is p) and `hi` (where it is not p) to within `tol`. Each probe integrates
/// the preset's run settings from `seed` (the preset's initial state for a fresh search, or a
/// state on the followed attractor at `lo`).
pub fn locate_period_change(
    base: &Preset,
    param: SweptParameter,
    mut lo: f64,
    mut hi: f64,
    seed: [f64; 2],
    tol: f64,
) -> Result<f64> {
    let period_at = |value: f64| -> Result<Option<usize>> {
        let p = param.apply(base, value)?;
        let mut e = Ensemble::new(
            &[p.model()?],
            &[seed],
            p.run.section,
            p.run.steps_per_period,
            p.run.tau0,
        )?;
        e.skip_periods(p.run.transient);
        let mut pts = Vec::with_capacity(p.run.periods);
        for _ in 0..p.run.periods {
            e.advance_period();
            pts.push(e.state(0));
        }
        e.status(0)?;
        Ok(detect_period(&pts, MAX_PERIOD, PERIOD_TOL).map(|(period, _)| period))
    };
    let p_lo = period_at(lo)?;
    if p_lo.is_none() {
        return Err(Error::Input(format!(
            "{}: no periodic attractor at {lo} to start the bisection from",
            param.name()
        )));
    }
    if period_at(hi)? == p_lo {
        return Err(Error::Input(format!(
            "{}: the period is the same at {lo} and {hi}: no change to locate",
            param.name()
        )));
    }
    while (hi - lo).abs() > tol {
        let mid = 0.5 * (lo + hi);
        if period_at(mid)? == p_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}
