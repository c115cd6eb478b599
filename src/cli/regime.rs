//! `pendulab regime`: the 2-D parametric diagram, each cell classified by its attractor or
//! coloured by λ1 (see [`crate::analysis::regime`]).

use std::collections::BTreeMap;

use clap::{Args, ValueEnum};

use crate::analysis::bifurcation::DEFAULT_SWEEP_PERIODS;
use crate::analysis::regime::Cell;
use crate::analysis::regime::{
    check_axes, regime_cells, regime_map, CellClass, Colouring, RegimeAxis, RegimeMap,
};
use crate::cli::bifurcation::parse_size;
use crate::cli::budget::{short, Budget, CSV_ROW_BYTES, JSON_NUMBER_BYTES, POINT_BYTES};
use crate::cli::common::{range_count, range_spec, CommonArgs, IntegratorArg};
use crate::cli::output::{check_outputs, csv_num, num, Columns, Fields, FigureArgs, Format, Out};
use crate::cli::progress::Progress;
use crate::cli::provenance;
use crate::cli::shard::{
    bits, from_bits, from_opt_bits, opt_bits, run_shard, Job, ShardArgs, Shards,
};
use crate::error::{Error, Result};
use crate::integrate::ensemble::LANES;
use crate::plot::{CurveOverlay, RegimeFigure};
use crate::preset::Preset;

#[derive(Debug, Args)]
pub struct RegimeArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Horizontal axis: NAME:FROM:TO:COUNT, e.g. gamma:1.8:2.4:60.
    #[arg(long, allow_hyphen_values = true, value_parser = range_spec)]
    pub x: String,
    /// Vertical axis: NAME:FROM:TO:COUNT, e.g. d:0:0.5:40.
    #[arg(long, allow_hyphen_values = true, value_parser = range_spec)]
    pub y: String,
    /// Colour the cells by the attractor's period class or by λ1 (λ1 for every cell: slower).
    #[arg(long, value_enum, default_value_t = ColourArg::Period)]
    pub colour: ColourArg,
    /// The map as a figure (--png F.png, --svg F.svg, --caption TEXT), at --size: the cells
    /// coloured by their attractor (or λ1), the legend beside the map.
    #[command(flatten)]
    pub figure: FigureArgs,
    /// Draw bifurcation curves over the map's figure: CSV files written by `orbit --continue-pd` or
    /// `--continue-fold` (--curve-out), comma-separated, whose two parameters are the map's
    /// axes, e.g. --curves pd1.csv,pd2.csv. Their codimension-two rows are marked.
    #[arg(long, value_name = "F.csv,…", value_delimiter = ',')]
    pub curves: Vec<String>,
    /// Write the cells as CSV: X,Y,classification,period,lambda1.
    #[arg(long, value_name = "F.csv")]
    pub csv: Option<String>,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "900x700")]
    pub size: String,
    /// Print one JSON object: provenance, units, x {param, values}, y {param, values}, rows
    /// [{X, Y, classification, period, lambda1}] (the CSV's columns), counts.
    #[arg(long)]
    pub json: bool,
    /// Leave out the CSV's first line, the `# pendulab VERSION command=… preset=…` comment
    /// naming how the rows were made (docs/output.md).
    #[arg(long)]
    pub no_header: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub shard: ShardArgs,
}

/// `--colour` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ColourArg {
    Period,
    Lyapunov,
}

/// Cell counts by class label.
pub fn class_counts(map: &RegimeMap) -> BTreeMap<String, usize> {
    let mut m = BTreeMap::new();
    for c in &map.cells {
        *m.entry(c.class.label()).or_default() += 1;
    }
    m
}

/// Refuse, before the axes are made, a map whose RK4 steps are absurd or whose cells (a preset
/// each while the map is computed, the section points of the cells in flight, the output text)
/// exceed the memory limit.
fn check_regime_cost(a: &RegimeArgs, base: &Preset) -> Result<()> {
    crate::cli::budget::check_ensembles("regime", base.run.steps_per_period)?;
    let budget = Budget::current();
    let cells = range_count(&a.x) as f64 * range_count(&a.y) as f64;
    let cause = format!(
        "--x {} --y {} with --periods {}",
        a.x,
        a.y,
        short(base.run.periods as f64)
    );
    let periods = base.run.periods as f64;
    let steps = cells * (base.run.transient as f64 + periods) * base.run.steps_per_period as f64;
    let remedy = "lower the axis counts, --periods or --transient";
    // controlled cells run on the scalar stepper, the others fill the ensembles' lanes
    if base.control.is_active() {
        budget.steps("regime", &cause, steps, remedy)?;
    } else {
        budget.lane_steps("regime", &cause, steps, remedy)?;
    }
    let text = if a.json {
        6.0 * (8.0 + JSON_NUMBER_BYTES)
    } else {
        CSV_ROW_BYTES
    };
    let per_cell = (std::mem::size_of::<Preset>() + std::mem::size_of::<Cell>() + 32) as f64 + text;
    let in_flight = (budget.cores * LANES) as f64 * periods * POINT_BYTES;
    budget.keep(
        "regime",
        &cause,
        cells + in_flight / per_cell,
        "cells",
        per_cell,
        "lower the axis counts or --periods",
    )
}

/// A regime command line checked, with its base preset and axes.
struct Plan {
    base: Preset,
    x: RegimeAxis,
    y: RegimeAxis,
    colouring: Colouring,
    size: (u32, u32),
}

impl Plan {
    fn cells(&self) -> usize {
        self.x.values.len() * self.y.values.len()
    }
}

/// Check a command line before any work and make its axes.
fn plan(a: &RegimeArgs) -> Result<Plan> {
    a.figure.check()?;
    if !a.curves.is_empty() && !a.figure.any() {
        return Err(Error::Usage(
            "--curves draws over the map's figure: add --png F.png or --svg F.svg".into(),
        ));
    }
    let [png, svg] = a.figure.outputs_png_or_svg();
    check_outputs(&[png, svg, ("--csv", a.csv.as_deref(), Format::Csv)])?;
    if a.common.integrator == IntegratorArg::Dopri {
        return Err(Error::Usage(
            "--integrator dopri: regime maps use fixed-step RK4 (the ensemble integrator)".into(),
        ));
    }
    let mut base = a.common.preset()?;
    if a.common.periods.is_none() {
        base.run.periods = DEFAULT_SWEEP_PERIODS;
    }
    check_regime_cost(a, &base)?;
    let x = RegimeAxis::parse(&a.x)?;
    let y = RegimeAxis::parse(&a.y)?;
    // the curves to draw are read before the map's work
    for c in &a.curves {
        read_curve(c, x.param.name(), y.param.name())?;
    }
    if a.shard.shard.is_none() {
        // every cell a valid model (a shard checks its own cells before its work)
        check_axes(&base, &x, &y)?;
    }
    let size = parse_size(&a.size)?;
    let colouring = match a.colour {
        ColourArg::Period => Colouring::Period,
        ColourArg::Lyapunov => Colouring::Lyapunov,
    };
    Ok(Plan {
        base,
        x,
        y,
        colouring,
        size,
    })
}

pub fn run(a: &RegimeArgs) -> Result<()> {
    let plan = plan(a)?;
    if let Some(shard) = a.shard.shard {
        let job = Job::of_this_run::<RegimeArgs>("regime", &plan.base, shard, plan.cells())?;
        return run_shard(&job, shard, a.shard.shard_out.as_deref(), |range| {
            let progress = Progress::new(range.len() as u64, "regime map", a.quiet);
            let (x, y) = (&plan.x, &plan.y);
            let cells = regime_cells(
                &plan.base,
                x,
                y,
                plan.colouring,
                range,
                |n| progress.inc(n as u64),
                None,
            )?;
            progress.finish();
            Ok(serde_json::Value::Array(
                cells.iter().map(cell_body).collect(),
            ))
        });
    }
    let progress = Progress::new(plan.cells() as u64, "regime map", a.quiet);
    let map = regime_map(
        &plan.base,
        plan.x,
        plan.y,
        plan.colouring,
        |n| progress.inc(n as u64),
        None,
    )?;
    progress.finish();
    write(a, (&plan.base, map, plan.size), None)
}

/// Join the shards of a regime run into its outputs (standard output into `stdout`).
pub fn merge(a: &RegimeArgs, shards: &Shards, stdout: Option<&str>) -> Result<()> {
    let plan = plan(a)?;
    shards.check_job(&Job::new::<RegimeArgs>(
        "regime",
        shards.argv(),
        &plan.base,
        shards.n(),
        plan.cells(),
    )?)?;
    let cells = shards.join(|body, _| body.as_array()?.iter().map(cell_from_body).collect())?;
    let map = RegimeMap {
        x: plan.x,
        y: plan.y,
        cells,
        colouring: plan.colouring,
    };
    write(a, (&plan.base, map, plan.size), stdout)
}

/// A cell in a shard body: [x, y, class, λ1] (class: the period, or 0 chaotic, -1
/// quasi-periodic, -2 divergent).
fn cell_body(c: &Cell) -> serde_json::Value {
    let class: i64 = match c.class {
        CellClass::Periodic { period } => period as i64,
        CellClass::Chaotic => 0,
        CellClass::QuasiPeriodic => -1,
        CellClass::Divergent => -2,
    };
    serde_json::json!([bits(c.x), bits(c.y), class, opt_bits(c.lambda1)])
}

fn cell_from_body(v: &serde_json::Value) -> Option<Cell> {
    let [x, y, class, l] = v.as_array()?.as_slice() else {
        return None;
    };
    let class = match class.as_i64()? {
        0 => CellClass::Chaotic,
        -1 => CellClass::QuasiPeriodic,
        -2 => CellClass::Divergent,
        p => CellClass::Periodic {
            period: usize::try_from(p).ok()?,
        },
    };
    Some(Cell {
        x: from_bits(x)?,
        y: from_bits(y)?,
        class,
        lambda1: from_opt_bits(l)?,
    })
}

/// Write the outputs of a map: the image and CSV its flags name, and its JSON or text summary
/// on standard output (or into the file `stdout`).
fn write(
    a: &RegimeArgs,
    plan: (&Preset, RegimeMap, (u32, u32)),
    stdout: Option<&str>,
) -> Result<()> {
    let (base, map, size) = plan;
    let map = &map;
    let prov = provenance::of_run("regime", &a.common, base)?;
    let colouring = map.colouring;
    if a.figure.any() {
        let (xn, yn) = (map.x.param.name(), map.y.param.name());
        let curves = a
            .curves
            .iter()
            .map(|c| read_curve(c, xn, yn))
            .collect::<Result<Vec<_>>>()?;
        let figure = RegimeFigure {
            map,
            curves: &curves,
        };
        a.figure.save_sized(&figure, &prov.json(), size)?;
    }
    let (xn, yn) = (map.x.param.name(), map.y.param.name());
    if let Some(path) = &a.csv {
        let mut w = Out::create(path)?;
        if !a.no_header {
            w.line(prov.csv_line())?;
        }
        w.csv(
            &format!("{xn},{yn},classification,period,lambda1"),
            map.cells.iter().map(|c| {
                let period = match c.class {
                    CellClass::Periodic { period } => period.to_string(),
                    _ => String::new(),
                };
                let l = c.lambda1.map_or(String::new(), csv_num);
                format!(
                    "{},{},{},{period},{l}",
                    csv_num(c.x),
                    csv_num(c.y),
                    c.class.label()
                )
            }),
        )?;
        w.finish()?;
    }
    let counts = class_counts(map);
    let divergent = map
        .cells
        .iter()
        .filter(|c| c.class == CellClass::Divergent)
        .count();
    if divergent > 0 {
        eprintln!(
            "regime: {divergent} of {} cells diverged; they are classified divergent, with no \
             period or λ1",
            map.cells.len()
        );
    }
    if a.json {
        let cells: Vec<serde_json::Value> = map
            .cells
            .iter()
            .map(|c| {
                let why = match c.class {
                    CellClass::Divergent => "the run diverged",
                    _ if colouring == Colouring::Lyapunov => "λ1 is not finite",
                    CellClass::Periodic { .. } => {
                        "periodic on the section: λ1 only with --colour lyapunov"
                    }
                    _ => "λ1 is not finite",
                };
                let period = match c.class {
                    CellClass::Periodic { period } => Ok(period.into()),
                    CellClass::Divergent => Err("the run diverged".to_string()),
                    _ => Err(format!("not periodic on the section ({})", c.class.label())),
                };
                let mut record = serde_json::Map::new();
                record.insert(xn.into(), num(c.x));
                record.insert(yn.into(), num(c.y));
                record.insert("classification".into(), c.class.label().into());
                Fields::from(serde_json::Value::Object(record))
                    .value("period", period)
                    .opt("lambda1", c.lambda1.map(num), why)
                    .build()
            })
            .collect();
        let columns = Columns(&[
            (xn, "the model's units (docs/model.md)"),
            (yn, "the model's units (docs/model.md)"),
            (
                "classification",
                "period-p, chaotic, quasi-periodic or divergent",
            ),
            ("period", "section periods"),
            ("lambda1", "natural log per unit τ"),
        ]);
        let mut out = Out::to(stdout)?;
        out.json(&serde_json::json!({
            "provenance": prov.json(),
            "units": columns.units(),
            "x": {"param": xn, "values": map.x.values},
            "y": {"param": yn, "values": map.y.values},
            "rows": cells,
            "counts": counts,
        }))?;
        return out.finish();
    }
    let mut out = Out::to(stdout)?;
    out.line(format_args!(
        "{} × {} cells over ({xn}, {yn}):",
        map.x.values.len(),
        map.y.values.len()
    ))?;
    for (k, n) in &counts {
        out.line(format_args!("  {k:<16} {n}"))?;
    }
    out.line(format_args!("set  {}", prov.changed_text()))?;
    out.finish()
}

/// A curve CSV of `orbit --curve-out` (curve,NAME1,NAME2,…,codim2) as an overlay in the map's
/// axes `x`, `y` (either column order); several curves in one file are joined in order and each
/// row with a codimension-two kind becomes a marked point.
fn read_curve(path: &str, x: &str, y: &str) -> Result<CurveOverlay> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::Input(format!("--curves: cannot read {path}: {e}")))?;
    // the provenance comment of `orbit --curve-out` (a `#` line) is not data
    let comments = text.lines().take_while(|l| l.starts_with('#')).count();
    let mut lines = text.lines().skip(comments);
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| header.iter().position(|h| h.trim() == name);
    let (Some(ix), Some(iy), Some(ik), Some(ic)) = (col(x), col(y), col("curve"), col("codim2"))
    else {
        return Err(Error::Input(format!(
            "--curves: {path} is not a curve CSV over ({x}, {y}): its header must name curve, \
             {x}, {y} and codim2 (got '{}')",
            header.join(",")
        )));
    };
    let mut overlay = CurveOverlay {
        label: String::new(),
        points: Vec::new(),
        marks: Vec::new(),
    };
    for (k, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let get = |i: usize| -> Result<f64> {
            f.get(i)
                .and_then(|s| s.trim().parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    Error::Input(format!(
                        "--curves: {path} line {}: column {} is not a number",
                        k + 2 + comments,
                        header[i]
                    ))
                })
        };
        let (px, py) = (get(ix)?, get(iy)?);
        if overlay.label.is_empty() {
            overlay.label = format!("{} curve ({path})", f.get(ik).copied().unwrap_or(""));
        }
        match f.get(ic).map(|s| s.trim()) {
            Some(kind) if !kind.is_empty() => overlay.marks.push((px, py, kind.to_string())),
            _ => overlay.points.push((px, py)),
        }
    }
    if overlay.points.is_empty() {
        return Err(Error::Input(format!(
            "--curves: {path} has no curve points"
        )));
    }
    Ok(overlay)
}
