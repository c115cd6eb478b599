//! Parametric (regime) diagrams (docs/model.md §4): a 2-D plane of two parameters, each cell
//! classified by the attractor its fresh run settles on — period p (section repeats after p
//! points), chaotic (not periodic, λ1 > 0 beyond its error bar), quasi-periodic (not periodic,
//! λ1 ≈ 0 or below) or divergent — or coloured by λ1.
//!
//! The section points of all cells come from the SIMD [`Ensemble`] ([`LANES`] cells at a time,
//! rayon over the batches); λ1 by Benettin's method (scalar tangent RK4, [`lyapunov_spectrum`])
//! for every cell when colouring by λ1, otherwise only for the cells that are not periodic. Each
//! cell is independent of the others, so the map is identical whatever the thread count.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::analysis::bifurcation::{sweep_values, SweptParameter};
use crate::analysis::classify::{detect_period, is_chaotic, MAX_PERIOD, PERIOD_TOL};
use crate::analysis::controlled::controlled_lyapunov;
use crate::analysis::controlled::controlled_section_points;
use crate::analysis::lyapunov::lyapunov_spectrum;
use crate::error::{Error, Result};
use crate::integrate::ensemble::{batch_section_points, LANES};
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
    if x.param == y.param {
        return Err(Error::Input(format!(
            "--x and --y both sweep {}: choose two different parameters",
            x.param.name()
        )));
    }
    for &vy in &y.values {
        for &vx in &x.values {
            cell_preset(base, x, y, vx, vy)?;
        }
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
    check_axes(base, &x, &y)?;
    let coords: Vec<(f64, f64)> = y
        .values
        .iter()
        .flat_map(|&vy| x.values.iter().map(move |&vx| (vx, vy)))
        .collect();
    let presets: Vec<Preset> = coords
        .iter()
        .map(|&(vx, vy)| cell_preset(base, &x, &y, vx, vy))
        .collect::<Result<_>>()?;
    // 1. section points of every cell by the ensemble
    let (section, n, tau0) = (base.run.section, base.run.steps_per_period, base.run.tau0);
    let periods: Vec<Option<Option<usize>>> = presets
        .par_chunks(LANES)
        .map(|chunk| {
            if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                return Err(Error::Input("the regime map was cancelled".into()));
            }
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
            on_cells(chunk.len());
            Ok(runs
                .into_iter()
                .map(|r| {
                    r.ok()
                        .map(|pts| detect_period(&pts, MAX_PERIOD, PERIOD_TOL).map(|(p, _)| p))
                })
                .collect::<Vec<_>>())
        })
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .flatten()
        .collect();
    // 2. λ1 where needed
    let cells: Vec<Cell> = presets
        .par_iter()
        .zip(coords.par_iter())
        .zip(periods.par_iter())
        .map(|((p, &(vx, vy)), period)| {
            let need_lambda = match period {
                None => false,
                Some(Some(_)) => colouring == Colouring::Lyapunov,
                Some(None) => true,
            };
            let lambda = if need_lambda {
                let estimate = if p.control.is_active() {
                    controlled_lyapunov(p).map(|r| r.lambda1)
                } else {
                    lyapunov_spectrum(p.rk4()?, p.x0, p.run.transient, p.run.periods)
                        .map(|(est, _)| est)
                };
                match estimate {
                    Ok(est) => Some((est.exponents[0], est.error[0])),
                    Err(Error::Divergence { .. }) => None,
                    Err(e) => return Err(e),
                }
            } else {
                None
            };
            let class = match (period, lambda) {
                (None, _) => CellClass::Divergent,
                (Some(Some(period)), _) => CellClass::Periodic { period: *period },
                (Some(None), Some((l1, err))) if is_chaotic(l1, err) => CellClass::Chaotic,
                (Some(None), Some(_)) => CellClass::QuasiPeriodic,
                (Some(None), None) => CellClass::Divergent,
            };
            Ok(Cell {
                x: vx,
                y: vy,
                class,
                lambda1: lambda.map(|l| l.0),
            })
        })
        .collect::<Result<_>>()?;
    Ok(RegimeMap {
        x,
        y,
        cells,
        colouring,
    })
}
