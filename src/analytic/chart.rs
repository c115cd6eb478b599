//! The stability chart: over a grid of two parameters, which relative equilibria exist and which
//! are stable by the direct method ([`super::equilibria`], paper §3, docs/model.md §4).
//!
//! Axes are `rho`, `a` (varied through j33 = j22 − a·j11, keeping j22 and j11), `j23`, or any
//! [`Params`] name. Cells whose inertia tensor is not positive definite are marked invalid.

use rayon::prelude::*;
use serde::Serialize;

use super::equilibria::{relative_equilibria, upright_criterion};
use super::Unperturbed;
use crate::error::{Error, Result};
use crate::model::Params;
use crate::registry::{self, linspace, ModelParam, Spacing};

/// One chart axis `NAME:FROM:TO:N`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Axis {
    pub name: String,
    pub from: f64,
    pub to: f64,
    pub n: usize,
}

/// Parse `FROM:TO:N` into N ≥ 1 evenly spaced values (N = 1 needs FROM = TO); `what` names the
/// option in the error.
pub fn parse_range(spec: &str, what: &str) -> Result<(f64, f64, usize)> {
    let bad = |why: &str| Error::Input(format!("{what} '{spec}': {why} (expected FROM:TO:N)"));
    let parts: Vec<&str> = spec.split(':').collect();
    if parts.len() != 3 {
        return Err(bad("three fields separated by ':'"));
    }
    let from: f64 = parts[0]
        .trim()
        .parse()
        .map_err(|_| bad("FROM is not a number"))?;
    let to: f64 = parts[1]
        .trim()
        .parse()
        .map_err(|_| bad("TO is not a number"))?;
    let n: usize = parts[2]
        .trim()
        .parse()
        .map_err(|_| bad("N is not a count"))?;
    if !from.is_finite() || !to.is_finite() {
        return Err(bad("FROM and TO must be finite"));
    }
    if n == 0 || n > 100_000 {
        return Err(bad("N must be in 1..=100000"));
    }
    if n == 1 && from != to {
        return Err(bad("N = 1 needs FROM = TO"));
    }
    if n > 1 && from == to {
        return Err(bad("FROM = TO needs N = 1"));
    }
    Ok((from, to, n))
}

impl Axis {
    /// Parse `NAME:FROM:TO:N`.
    pub fn parse(spec: &str) -> Result<Axis> {
        let (name, range) = spec.split_once(':').ok_or_else(|| {
            Error::Input(format!(
                "chart axis '{spec}': expected NAME:FROM:TO:N, e.g. rho:0:3:121"
            ))
        })?;
        let name = name.trim();
        if !(name == "a" || ModelParam::parse(name).is_some()) {
            return Err(Error::Input(format!(
                "chart axis '{spec}': unknown parameter '{name}'; use a, rho, j23 or one of {}",
                registry::names(&registry::MODEL)
            )));
        }
        let (from, to, n) = parse_range(range, &format!("chart axis {name}"))?;
        if n < 2 {
            return Err(Error::Input(format!(
                "chart axis '{spec}': needs N >= 2 values"
            )));
        }
        Ok(Axis {
            name: name.to_string(),
            from,
            to,
            n,
        })
    }

    pub fn values(&self) -> Vec<f64> {
        linspace(self.from, self.to, self.n, Spacing::Fraction)
    }

    /// Grid spacing.
    pub fn step(&self) -> f64 {
        (self.to - self.from) / (self.n - 1) as f64
    }
}

/// Set one chart coordinate: `a` through j33 = j22 − a j11, anything else by name.
pub fn set_axis(params: &mut Params, name: &str, value: f64) -> Result<()> {
    if name == "a" {
        params.j33 = params.j22 - value * params.j11;
        return Ok(());
    }
    let p = ModelParam::parse(name)
        .ok_or_else(|| Error::Input(format!("unknown parameter '{name}'")))?;
    *params.value_mut(p) = value;
    Ok(())
}

/// The equilibria of one chart cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChartCell {
    pub x: f64,
    pub y: f64,
    /// None for a valid cell, else why the parameters are invalid there.
    pub invalid: Option<String>,
    pub n_equilibria: usize,
    pub n_stable: usize,
    pub n_unstable: usize,
    pub n_degenerate: usize,
    pub stable_betas: Vec<f64>,
    pub unstable_betas: Vec<f64>,
    /// A stable equilibrium with |β| < π/2 exists (with j23 = 0: the upright is stable).
    pub stable_above_horizontal: bool,
    /// −aρ² (the upright criterion (3.9) reads −aρ² > 1 when j23 = 0).
    pub minus_a_rho2: f64,
}

impl ChartCell {
    /// The region this cell belongs to, e.g. "4 equilibria, 2 stable, one above the horizontal".
    pub fn category(&self) -> String {
        if self.invalid.is_some() {
            return "invalid parameters".into();
        }
        let mut s = format!("{} equilibria, {} stable", self.n_equilibria, self.n_stable);
        if self.stable_above_horizontal {
            s.push_str(", one above the horizontal");
        }
        if self.n_degenerate > 0 {
            s.push_str(", degenerate");
        }
        s
    }
}

/// The chart over `x` × `y` starting from `base` (cells row-major: y outer, x inner).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityChart {
    pub x: Axis,
    pub y: Axis,
    pub base: Params,
    pub cells: Vec<ChartCell>,
}

impl StabilityChart {
    /// The distinct categories in order of first appearance.
    pub fn categories(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for c in &self.cells {
            let k = c.category();
            if !out.contains(&k) {
                out.push(k);
            }
        }
        out
    }
}

fn cell(base: &Params, x: &Axis, y: &Axis, xv: f64, yv: f64) -> ChartCell {
    let mut p = *base;
    let mut empty = ChartCell {
        x: xv,
        y: yv,
        invalid: None,
        n_equilibria: 0,
        n_stable: 0,
        n_unstable: 0,
        n_degenerate: 0,
        stable_betas: vec![],
        unstable_betas: vec![],
        stable_above_horizontal: false,
        minus_a_rho2: f64::NAN,
    };
    let set = set_axis(&mut p, &x.name, xv).and_then(|_| set_axis(&mut p, &y.name, yv));
    let u = match set.and_then(|_| Unperturbed::from_params(&p)) {
        Ok(u) => u,
        Err(e) => {
            empty.invalid = Some(e.to_string());
            return empty;
        }
    };
    let eqs = relative_equilibria(&u);
    let stable: Vec<f64> = eqs
        .iter()
        .filter(|e| e.stability.is_stable())
        .map(|e| e.beta)
        .collect();
    let unstable: Vec<f64> = eqs
        .iter()
        .filter(|e| e.stability.is_unstable())
        .map(|e| e.beta)
        .collect();
    ChartCell {
        n_equilibria: eqs.len(),
        n_stable: stable.len(),
        n_unstable: unstable.len(),
        n_degenerate: eqs.iter().filter(|e| e.stability.is_degenerate()).count(),
        stable_above_horizontal: stable.iter().any(|b| b.abs() < std::f64::consts::FRAC_PI_2),
        stable_betas: stable,
        unstable_betas: unstable,
        minus_a_rho2: -upright_criterion(&p).k,
        ..empty
    }
}

/// Classify every cell of the grid (rayon over the cells).
pub fn stability_chart(base: &Params, x: &Axis, y: &Axis) -> Result<StabilityChart> {
    if x.name == y.name {
        return Err(Error::Input(format!(
            "chart axes must differ, both are '{}'",
            x.name
        )));
    }
    let (xs, ys) = (x.values(), y.values());
    let pts: Vec<(f64, f64)> = ys
        .iter()
        .flat_map(|&yv| xs.iter().map(move |&xv| (xv, yv)))
        .collect();
    let cells = pts
        .par_iter()
        .map(|&(xv, yv)| cell(base, x, y, xv, yv))
        .collect();
    Ok(StabilityChart {
        x: x.clone(),
        y: y.clone(),
        base: *base,
        cells,
    })
}

/// The chart as CSV rows (header first).
pub fn chart_csv_rows(chart: &StabilityChart) -> (String, Vec<String>) {
    let join = |v: &[f64]| {
        v.iter()
            .map(|b| format!("{b:.6}"))
            .collect::<Vec<_>>()
            .join(";")
    };
    let header = format!(
        "{},{},valid,n_equilibria,n_stable,n_unstable,n_degenerate,stable_above_horizontal,minus_a_rho2,stable_betas,unstable_betas,category",
        chart.x.name, chart.y.name
    );
    let rows = chart
        .cells
        .iter()
        .map(|c| {
            format!(
                "{},{},{},{},{},{},{},{},{},{},{},\"{}\"",
                c.x,
                c.y,
                c.invalid.is_none(),
                c.n_equilibria,
                c.n_stable,
                c.n_unstable,
                c.n_degenerate,
                c.stable_above_horizontal,
                // empty for a cell whose parameters are invalid (its category says so)
                if c.minus_a_rho2.is_finite() {
                    c.minus_a_rho2.to_string()
                } else {
                    String::new()
                },
                join(&c.stable_betas),
                join(&c.unstable_betas),
                c.category()
            )
        })
        .collect();
    (header, rows)
}
