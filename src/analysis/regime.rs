//! Parametric (regime) diagrams (docs/model.md §4): a 2-D plane of two parameters, each cell
//! classified by the attractor its fresh run settles on — period p (section repeats after p
//! points), chaotic (not periodic, λ1 > 0 beyond its error bar), quasi-periodic (not periodic,
//! λ1 ≈ 0 or below) or divergent — or coloured by λ1.
//!
//! The section points of all cells come from the SIMD [`Ensemble`] ([`LANES`] cells at a time,
//! rayon over the batches); λ1 by Benettin's method (scalar tangent RK4, [`lyapunov_spectrum`])
//! for every cell when colouring by λ1, otherwise only for the cells that are not periodic. Each
//! cell is independent of the others, so the map is identical whatever the thread count.

use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::analysis::bifurcation::{lane_lambda1, sweep_values, SweptParameter};
use crate::analysis::classify::{detect_period, is_chaotic, MAX_PERIOD, PERIOD_TOL};
use crate::analysis::controlled::controlled_lyapunov;
use crate::analysis::controlled::controlled_section_points;
use crate::error::{Error, Result};
use crate::integrate::ensemble::{batch_section_points, LANES};
use crate::integrate::tangent_ensemble::ensemble_lyapunov_spectra;
use crate::model::Model;
use crate::preset::Preset;

/// One axis of the plane: `NAME:A:B:N`.
#[derive(Debug, Clone, PartialEq)]
pub struct RegimeAxis {
    pub param: SweptParameter,
    pub values: Vec<f64>,
}

impl RegimeAxis {
    /// Parse `NAME:A:B:N` (e.g. `gamma:1.8:2.4:60`); every error names the part at fault.
    pub fn parse(text: &str) -> Result<Self> {
        let parts: Vec<&str> = text.split(':').collect();
        let [name, a, b, n] = parts[..] else {
            return Err(Error::Input(format!(
                "'{text}': an axis is NAME:FROM:TO:COUNT, e.g. gamma:1.8:2.4:60"
            )));
        };
        let param = SweptParameter::parse(name)?;
        let num = |s: &str, what: &str| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| Error::Input(format!("'{text}': {what} '{s}' is not a number")))
        };
        let (a, b) = (num(a, "FROM")?, num(b, "TO")?);
        let n = n.trim().parse::<usize>().map_err(|_| {
            Error::Input(format!(
                "'{text}': COUNT '{n}' is not a non-negative whole number"
            ))
        })?;
        Ok(RegimeAxis {
            param,
            values: sweep_values(param.name(), a, b, n)?,
        })
    }
}

/// What a cell's run settles on.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum CellClass {
    Periodic { period: usize },
    Chaotic,
    QuasiPeriodic,
    Divergent,
}

impl CellClass {
    /// `period-4`, `chaotic`, `quasi-periodic`, `divergent` (the labels of `lyapunov`).
    pub fn label(&self) -> String {
        match self {
            CellClass::Periodic { period } => format!("period-{period}"),
            CellClass::Chaotic => "chaotic".into(),
            CellClass::QuasiPeriodic => "quasi-periodic".into(),
            CellClass::Divergent => "divergent".into(),
        }
    }
}

/// One cell of the plane.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Cell {
    pub x: f64,
    pub y: f64,
    pub class: CellClass,
    /// λ1 per unit τ, where it was computed.
    pub lambda1: Option<f64>,
}

/// What to colour the cells by; λ1 colouring computes λ1 for every cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Colouring {
    #[default]
    Period,
    Lyapunov,
}

/// The map: cells row by row (y outer, x inner).
#[derive(Debug, Clone, PartialEq)]
pub struct RegimeMap {
    pub x: RegimeAxis,
    pub y: RegimeAxis,
    pub cells: Vec<Cell>,
    pub colouring: Colouring,
}

impl RegimeMap {
    /// The cell at column `i` (x) and row `j` (y).
    pub fn cell(&self, i: usize, j: usize) -> &Cell {
        &self.cells[j * self.x.values.len() + i]
    }
}

/// The preset of one cell, validated.
fn cell_preset(base: &Preset, x: &RegimeAxis, y: &RegimeAxis, vx: f64, vy: f64) -> Result<Preset> {
    let p = x.param.apply(base, vx)?;
    y.param.apply(&p, vy)
}

/// Check the two axes before any work: different parameters, every cell a valid model.
pub fn check_axes(base: &Preset, x: &RegimeAxis, y: &RegimeAxis) -> Result<()> {
    check_distinct(x, y)?;
    for &vy in &y.values {
        for &vx in &x.values {
            cell_preset(base, x, y, vx, vy)?;
        }
    }
    Ok(())
}

/// The two axes must sweep different parameters.
fn check_distinct(x: &RegimeAxis, y: &RegimeAxis) -> Result<()> {
    if x.param == y.param {
        return Err(Error::Input(format!(
            "--x and --y both sweep {}: choose two different parameters",
            x.param.name()
        )));
    }
    Ok(())
}

/// Compute the map on the current rayon pool; `on_cells(done, total)` reports progress and
/// `cancel` stops it (the map is then an error).
pub fn regime_map(
    base: &Preset,
    x: RegimeAxis,
    y: RegimeAxis,
    colouring: Colouring,
    on_cells: impl Fn(usize) + Sync,
    cancel: Option<&AtomicBool>,
) -> Result<RegimeMap> {
    let total = x.values.len() * y.values.len();
    let cells = regime_cells(base, &x, &y, colouring, 0..total, on_cells, cancel)?;
    Ok(RegimeMap {
        x,
        y,
        cells,
        colouring,
    })
}

/// The cells `range` of the map (row-major index: y outer, x inner), each computed exactly as
/// [`regime_map`] computes it (a cell's run does not depend on the others), so the cells of
/// several ranges joined in order are the map's. Every cell of the range is checked (a valid
/// model) before any work.
pub fn regime_cells(
    base: &Preset,
    x: &RegimeAxis,
    y: &RegimeAxis,
    colouring: Colouring,
    range: Range<usize>,
    on_cells: impl Fn(usize) + Sync,
    cancel: Option<&AtomicBool>,
) -> Result<Vec<Cell>> {
    check_distinct(x, y)?;
    let coords: Vec<(f64, f64)> = y
        .values
        .iter()
        .flat_map(|&vy| x.values.iter().map(move |&vx| (vx, vy)))
        .skip(range.start)
        .take(range.len())
        .collect();
    let presets: Vec<Preset> = coords
        .iter()
        .map(|&(vx, vy)| cell_preset(base, x, y, vx, vy))
        .collect::<Result<_>>()?;
    // 1. section points of every cell by the ensemble; where every cell that ran needs λ1
    //    (an uncontrolled map coloured by λ1) the same lanes go on to it at once, so a map (or a
    //    shard of one) has one parallel stage instead of two
    let fused = !base.control.is_active() && colouring == Colouring::Lyapunov;
    let staged: Vec<(Option<Option<usize>>, Lambda1)> = presets
        .par_chunks(LANES)
        .map(|chunk| {
            if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                return Err(Error::Input("the regime map was cancelled".into()));
            }
            let periods = chunk_periods(base, chunk)?;
            let lambdas = if fused {
                let needs: Vec<bool> = periods.iter().map(|p| needs_lambda(p, colouring)).collect();
                ensemble_lambdas(chunk, &needs, cancel)?
            } else {
                vec![None; chunk.len()]
            };
            on_cells(chunk.len());
            Ok(periods.into_iter().zip(lambdas).collect::<Vec<_>>())
        })
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .flatten()
        .collect();
    let (periods, fused_lambdas): (Vec<_>, Vec<_>) = staged.into_iter().unzip();
    // 2. λ1 where needed, gathered across the map so the lanes are full: the SIMD tangent
    //    ensemble, or the scalar controlled estimate
    let needs: Vec<bool> = periods.iter().map(|p| needs_lambda(p, colouring)).collect();
    let lambdas: Vec<Lambda1> = if fused {
        fused_lambdas
    } else if base.control.is_active() {
        presets
            .par_iter()
            .zip(needs.par_iter())
            .map(|(p, &need)| {
                if !need {
                    return Ok(None);
                }
                match controlled_lyapunov(p) {
                    Ok(r) => Ok(Some((r.lambda1.exponents[0], r.lambda1.error[0]))),
                    Err(Error::Divergence { .. }) => Ok(None),
                    Err(e) => Err(e),
                }
            })
            .collect::<Result<_>>()?
    } else {
        ensemble_lambdas(&presets, &needs, cancel)?
    };
    Ok(coords
        .par_iter()
        .zip(periods.par_iter())
        .zip(lambdas.par_iter())
        .map(|((&(vx, vy), period), &lambda)| {
            let class = match (period, lambda) {
                (None, _) => CellClass::Divergent,
                (Some(Some(period)), _) => CellClass::Periodic { period: *period },
                (Some(None), Some((l1, err))) if is_chaotic(l1, err) => CellClass::Chaotic,
                (Some(None), Some(_)) => CellClass::QuasiPeriodic,
                (Some(None), None) => CellClass::Divergent,
            };
            Cell {
                x: vx,
                y: vy,
                class,
                lambda1: lambda.map(|l| l.0),
            }
        })
        .collect())
}

/// The period on the section of each cell of `chunk` (at most [`LANES`] cells): `None` where
/// the run diverged, `Some(None)` where no period up to [`MAX_PERIOD`] was found.
fn chunk_periods(base: &Preset, chunk: &[Preset]) -> Result<Vec<Option<Option<usize>>>> {
    let (section, n, tau0) = (base.run.section, base.run.steps_per_period, base.run.tau0);
    let runs: Vec<Result<Vec<[f64; 2]>>> = if base.control.is_active() {
        // the SIMD ensemble has no control laws: scalar controlled RK4 per cell
        chunk.iter().map(controlled_section_points).collect()
    } else {
        let models: Vec<Model> = chunk.iter().map(Preset::model).collect::<Result<_>>()?;
        batch_section_points(
            &models,
            &vec![base.x0; chunk.len()],
            section,
            n,
            tau0,
            base.run.transient,
            base.run.periods,
        )?
    };
    Ok(runs
        .into_iter()
        .map(|r| {
            r.ok()
                .map(|pts| detect_period(&pts, MAX_PERIOD, PERIOD_TOL).map(|(p, _)| p))
        })
        .collect())
}

/// Whether a cell whose section run gave `period` needs λ1: a run that diverged does not, a
/// periodic one only when the map is coloured by λ1, an aperiodic one always (λ1 tells chaos
/// from quasi-periodic motion).
fn needs_lambda(period: &Option<Option<usize>>, colouring: Colouring) -> bool {
    match period {
        None => false,
        Some(Some(_)) => colouring == Colouring::Lyapunov,
        Some(None) => true,
    }
}

/// λ1 and its error bar, where computed.
type Lambda1 = Option<(f64, f64)>;

/// λ1 (value, error bar) of the cells marked in `needs` (None elsewhere and where the run
/// diverged), by the SIMD tangent ensemble, [`LANES`] cells at a time.
fn ensemble_lambdas(
    presets: &[Preset],
    needs: &[bool],
    cancel: Option<&AtomicBool>,
) -> Result<Vec<Lambda1>> {
    let wanted: Vec<usize> = (0..presets.len()).filter(|&i| needs[i]).collect();
    let found: Vec<Vec<(usize, Lambda1)>> = wanted
        .par_chunks(LANES)
        .map(|chunk| {
            if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                return Err(Error::Input("the regime map was cancelled".into()));
            }
            let p = &presets[chunk[0]];
            let models: Vec<Model> = chunk
                .iter()
                .map(|&i| presets[i].model())
                .collect::<Result<_>>()?;
            let x0: Vec<[f64; 2]> = chunk.iter().map(|&i| presets[i].x0).collect();
            let (section, n, tau0) = (p.run.section, p.run.steps_per_period, p.run.tau0);
            let (transient, periods) = (p.run.transient, p.run.periods);
            let spectra =
                ensemble_lyapunov_spectra(&models, &x0, section, n, tau0, transient, periods)?;
            chunk
                .iter()
                .zip(spectra)
                .map(|(&i, s)| match s {
                    Ok(s) => Ok((i, Some(lane_lambda1(&s)))),
                    Err(Error::Divergence { .. }) => Ok((i, None)),
                    Err(e) => Err(e),
                })
                .collect()
        })
        .collect::<Result<_>>()?;
    let mut out = vec![None; presets.len()];
    for (i, l) in found.into_iter().flatten() {
        out[i] = l;
    }
    Ok(out)
}
