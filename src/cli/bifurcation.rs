//! `pendulab bifurcation`: section points (and λ1) against one swept parameter, as CSV, JSON
//! and PNG/SVG images (see [`crate::analysis::bifurcation`]).

use std::collections::BTreeMap;
use std::path::Path;

use clap::{Args, ValueEnum};

use crate::analysis::bifurcation::{
    run_sweep, Column, Diagram, Direction, Seeding, SweepOptions, SweepSpec, DEFAULT_SWEEP_PERIODS,
};
use crate::analysis::Attractor;
use crate::cli::budget::{short, Budget, CSV_ROW_BYTES, JSON_NUMBER_BYTES, POINT_BYTES};
use crate::cli::common::{check_width, finite, positive_count, CommonArgs, IntegratorArg};
use crate::cli::output::{check_outputs, num, Fields, Format, Out};
use crate::cli::progress::Progress;
use crate::cli::provenance;
use crate::cli::shard::{
    bits, from_bits, from_opt_bits, opt_bits, run_shard, Job, ShardArgs, Shards,
};
use crate::error::{fmt_num, Error, Result};
use crate::model::wrap_angle;
use crate::plot::style::{save, Meta};
use crate::plot::{BifurcationFigure, Observable};

#[derive(Debug, Args)]
pub struct BifurcationArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// The swept parameter by its name in docs/model.md (gamma, d, rho, eta, eta_s, c, j11 … j23).
    #[arg(long)]
    pub param: String,
    /// First value of the sweep.
    #[arg(long, allow_hyphen_values = true, value_parser = finite)]
    pub from: f64,
    /// Last value of the sweep.
    #[arg(long, allow_hyphen_values = true, value_parser = finite)]
    pub to: f64,
    /// Number of values, evenly spaced from --from to --to.
    #[arg(long, value_parser = positive_count)]
    pub count: usize,
    /// Section coordinate shown on the image: β (wrapped) or v.
    #[arg(long, value_enum, default_value_t = ObservableArg::Beta)]
    pub observable: ObservableArg,
    /// Seed each value from the last state of the previous one (attractor continuation).
    #[arg(long, conflicts_with = "fresh")]
    pub follow: bool,
    /// Start every value from the preset's initial state (the default; parallel, SIMD).
    #[arg(long)]
    pub fresh: bool,
    /// With --follow: sweep up and down, to show hysteresis.
    #[arg(long, requires = "follow")]
    pub both_ways: bool,
    /// Compute λ1 per value (Benettin; slower: scalar tangent integration).
    #[arg(long)]
    pub lyapunov: bool,
    /// Write the points as CSV: PARAM,beta,v[,lambda1][,direction] (β wrapped to (−π, π]).
    #[arg(long, value_name = "F.csv")]
    pub out: Option<String>,
    /// Write the diagram as a PNG image.
    #[arg(long, value_name = "F.png")]
    pub png: Option<String>,
    /// Write the diagram as an SVG image.
    #[arg(long, value_name = "F.svg")]
    pub svg: Option<String>,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "1000x700")]
    pub size: String,
    /// Print one JSON object: param, seeding, columns [{index, value, direction,
    /// classification, period, lambda1, diverged, points [[beta, v], …]}].
    #[arg(long)]
    pub json: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Leave out the CSV's first line, the `# pendulab VERSION command=… preset=…` comment
    /// naming how the rows were made (docs/output.md).
    #[arg(long)]
    pub no_header: bool,
    /// A one-line caption under the figure (and in its metadata).
    #[arg(long, value_name = "TEXT")]
    pub caption: Option<String>,
    #[command(flatten)]
    pub shard: ShardArgs,
}

/// `--observable` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ObservableArg {
    Beta,
    V,
}

impl From<ObservableArg> for Observable {
    fn from(o: ObservableArg) -> Self {
        match o {
            ObservableArg::Beta => Observable::Beta,
            ObservableArg::V => Observable::V,
        }
    }
}

/// Parse `WIDTHxHEIGHT` (each 100 … 10000 pixels).
pub fn parse_size(s: &str) -> Result<(u32, u32)> {
    let bad = || Error::Input(format!("--size {s}: expected WIDTHxHEIGHT, e.g. 1000x700"));
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if !(100..=10_000).contains(&w) || !(100..=10_000).contains(&h) {
        return Err(Error::Input(format!(
            "--size {s}: width and height must be 100 to 10000 pixels"
        )));
    }
    Ok((w, h))
}

/// The validated sweep of a command line (every check before any work).
pub fn sweep_spec(a: &BifurcationArgs) -> Result<SweepSpec> {
    if a.common.integrator == IntegratorArg::Dopri {
        return Err(Error::Usage(
            "--integrator dopri: sweeps use fixed-step RK4 (the ensemble integrator)".into(),
        ));
    }
    let mut base = a.common.preset()?;
    if a.common.periods.is_none() {
        base.run.periods = DEFAULT_SWEEP_PERIODS;
    }
    if base.run.periods == 0 {
        return Err(Error::Input("--periods must be at least 1".into()));
    }
    check_width(a.from, a.to)?;
    check_sweep_cost(a, &base)?;
    SweepSpec::new(
        base,
        &a.param,
        (a.from, a.to, a.count),
        SweepOptions {
            seeding: if a.follow {
                Seeding::Follow
            } else {
                Seeding::Fresh
            },
            both_ways: a.both_ways,
            lyapunov: a.lyapunov,
        },
    )
}

/// Refuse, before the values are made, a sweep whose RK4 steps are absurd or whose columns
/// (every section point of every value, and the CSV or JSON text of them) exceed the memory
/// limit.
fn check_sweep_cost(a: &BifurcationArgs, base: &crate::preset::Preset) -> Result<()> {
    crate::cli::budget::check_ensembles("bifurcation", base.run.steps_per_period)?;
    let budget = Budget::current();
    let columns = a.count as f64 * if a.both_ways { 2.0 } else { 1.0 };
    let periods = base.run.periods as f64;
    let steps = columns * (base.run.transient as f64 + periods) * base.run.steps_per_period as f64;
    let cause = format!(
        "--count {} × --periods {}",
        short(a.count as f64),
        short(periods)
    );
    let remedy = "lower --count, --periods or --transient";
    // controlled values run on the scalar stepper, a followed sweep one value after another
    // on an ensemble, fresh values fill the ensembles' lanes
    if base.control.is_active() {
        budget.steps("bifurcation", &cause, steps, remedy)?;
    } else if a.follow {
        budget
            .serial()
            .ensemble_steps("bifurcation", &cause, steps, remedy)?;
    } else {
        budget.lane_steps("bifurcation", &cause, steps, remedy)?;
    }
    let text = if a.json {
        2.0 * (8.0 + JSON_NUMBER_BYTES) + 32.0
    } else {
        CSV_ROW_BYTES
    };
    let column = std::mem::size_of::<Column>() as f64 + 8.0;
    budget.keep(
        "bifurcation",
        &format!(
            "--count {} × --periods {}",
            short(a.count as f64),
            short(periods)
        ),
        columns * periods,
        "section points",
        POINT_BYTES + text + column / periods,
        "lower --count or --periods",
    )
}

/// One CSV row: a section point of one value.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvPoint {
    pub value: f64,
    /// β wrapped to (−π, π] (NaN for a diverged value).
    pub beta: f64,
    pub v: f64,
    pub lambda1: Option<f64>,
    pub direction: Direction,
}

/// The CSV header for a diagram.
pub fn csv_header(d: &Diagram) -> String {
    let mut h = format!("{},beta,v", d.param);
    if d.columns.iter().any(|c| c.lambda1.is_some()) {
        h.push_str(",lambda1");
    }
    if d.columns.iter().any(|c| c.direction == Direction::Down) {
        h.push_str(",direction");
    }
    h
}

/// The CSV rows of a diagram (shortest round-trip number format); a diverged value has no
/// points, so no row ([`diverged_warning`] says which were left out).
pub fn csv_rows(d: &Diagram) -> Vec<String> {
    let lyap = d.columns.iter().any(|c| c.lambda1.is_some());
    let dirs = d.columns.iter().any(|c| c.direction == Direction::Down);
    let row = |c: &Column, b: f64, v: f64| {
        let mut r = format!("{},{},{}", c.value, b, v);
        if lyap {
            let l = c.lambda1.filter(|l| l.is_finite());
            r.push_str(&format!(",{}", l.map_or(String::new(), |l| l.to_string())));
        }
        if dirs {
            r.push_str(match c.direction {
                Direction::Up => ",up",
                Direction::Down => ",down",
            });
        }
        r
    };
    let mut out = Vec::new();
    for c in &d.columns {
        for p in &c.points {
            out.push(row(c, wrap_angle(p[0]), p[1]));
        }
    }
    out
}

/// "bifurcation: 3 of 20 columns diverged (gamma = 38, 39, 40); they are left out", or None
/// when every column ran.
pub fn diverged_warning(command: &str, d: &Diagram) -> Option<String> {
    let diverged: Vec<String> = d
        .columns
        .iter()
        .filter(|c| c.diverged.is_some())
        .map(|c| fmt_num(c.value))
        .collect();
    (!diverged.is_empty()).then(|| {
        format!(
            "{command}: {} of {} columns diverged ({} = {}); they are left out",
            diverged.len(),
            d.columns.len(),
            d.param,
            diverged.join(", ")
        )
    })
}

/// Read a CSV written by `bifurcation --out` back (the header decides the columns).
pub fn read_csv(text: &str) -> Result<Vec<CsvPoint>> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| Error::Input("empty CSV".into()))?
        .split(',')
        .collect();
    if header.len() < 3 || header[1] != "beta" || header[2] != "v" {
        return Err(Error::Input(format!(
            "CSV header '{}' is not PARAM,beta,v[,lambda1][,direction]",
            header.join(",")
        )));
    }
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (li, di) = (col("lambda1"), col("direction"));
    lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(n, line)| {
            let f: Vec<&str> = line.split(',').collect();
            let bad = || Error::Input(format!("CSV line {}: '{line}'", n + 2));
            if f.len() != header.len() {
                return Err(bad());
            }
            let x = |i: usize| f[i].parse::<f64>().map_err(|_| bad());
            Ok(CsvPoint {
                value: x(0)?,
                beta: x(1)?,
                v: x(2)?,
                lambda1: li.map(x).transpose()?,
                direction: match di.map(|i| f[i]) {
                    None | Some("up") => Direction::Up,
                    Some("down") => Direction::Down,
                    Some(_) => return Err(bad()),
                },
            })
        })
        .collect()
}

/// The JSON object of `bifurcation --json`.
pub fn diagram_json(d: &Diagram) -> serde_json::Value {
    let columns: Vec<serde_json::Value> = d
        .columns
        .iter()
        .map(|c| {
            let diverged = c.diverged.as_ref().map(|e| format!("the run diverged: {e}"));
            let missing = |otherwise: &str| {
                if diverged.is_some() {
                    "the run diverged (see reason)".into()
                } else {
                    otherwise.to_string()
                }
            };
            let f = Fields::from(serde_json::json!({
                "index": c.index,
                "value": num(c.value),
                "direction": c.direction,
                "diverged": c.diverged.is_some(),
                "points": c.points.iter().map(|p| [num(wrap_angle(p[0])), num(p[1])]).collect::<Vec<_>>(),
            }))
            .opt(
                "classification",
                c.attractor.as_ref().map(|a| a.label().into()),
                &missing("not periodic on the section; chaos needs λ1 (--lyapunov)"),
            )
            .opt(
                "period",
                c.period().map(Into::into),
                &missing("not periodic on the section"),
            )
            .opt(
                "lambda1",
                c.lambda1.map(num),
                &missing("not computed (--lyapunov)"),
            );
            match &diverged {
                Some(why) => f.value("reason", Ok(why.clone().into())),
                None => f,
            }
            .build()
        })
        .collect();
    serde_json::json!({
        "param": d.param,
        "seeding": d.seeding,
        "complete": d.complete,
        "beta": "wrapped to (-pi, pi]",
        "columns": columns,
    })
}

/// "period-1 ×120, period-2 ×80, not periodic ×150, diverged ×2".
pub fn summary(d: &Diagram) -> String {
    let mut counts: BTreeMap<(usize, usize, String), usize> = BTreeMap::new();
    for c in &d.columns {
        let key = match (&c.attractor, &c.diverged) {
            (_, Some(_)) => (3, 0, "diverged".to_string()),
            (Some(a), _) => match a.period() {
                Some(p) => (0, p, a.label()),
                None => (1, 0, a.label()),
            },
            (None, _) => (2, 0, "not periodic".to_string()),
        };
        *counts.entry(key).or_default() += 1;
    }
    counts
        .into_iter()
        .map(|((_, _, k), n)| format!("{k} ×{n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Check a command line before any work: its outputs, its sweep and the image size.
fn plan(a: &BifurcationArgs) -> Result<(SweepSpec, (u32, u32))> {
    check_outputs(&[
        ("--out", a.out.as_deref(), Format::Csv),
        ("--png", a.png.as_deref(), Format::Png),
        ("--svg", a.svg.as_deref(), Format::Svg),
    ])?;
    if a.caption.is_some() && a.png.is_none() && a.svg.is_none() {
        return Err(Error::Usage(
            "--caption needs a figure to go under: add --png F.png or --svg F.svg".into(),
        ));
    }
    let spec = sweep_spec(a)?;
    Ok((spec, parse_size(&a.size)?))
}

pub fn run(a: &BifurcationArgs) -> Result<()> {
    let (spec, size) = plan(a)?;
    if let Some(shard) = a.shard.shard {
        if spec.seeding == Seeding::Follow {
            return Err(Error::Usage(
                "--shard with --follow: each value starts from the last state of the previous \
                 one, so the sweep cannot be split; shard a --fresh sweep"
                    .into(),
            ));
        }
        let job = Job::of_this_run::<BifurcationArgs>(
            "bifurcation",
            &spec.base,
            shard,
            spec.values.len(),
        )?;
        return run_shard(&job, shard, a.shard.shard_out.as_deref(), |range| {
            let mut part = spec.clone();
            part.values = spec.values[range.clone()].to_vec();
            let progress = Progress::new(part.column_count() as u64, "sweeping", a.quiet);
            let d = run_sweep(&part, |_| progress.inc(1), None)?;
            progress.finish();
            Ok(serde_json::Value::Array(
                d.columns
                    .iter()
                    .map(|c| column_body(c, range.start))
                    .collect(),
            ))
        });
    }
    let progress = Progress::new(spec.column_count() as u64, "sweeping", a.quiet);
    let d = run_sweep(&spec, |_| progress.inc(1), None)?;
    progress.finish();
    write(a, &spec, &d, size, None)
}

/// Join the shards of a fresh sweep into its outputs (standard output into `stdout`).
pub fn merge(a: &BifurcationArgs, shards: &Shards, stdout: Option<&str>) -> Result<()> {
    let (spec, size) = plan(a)?;
    let job = Job::new::<BifurcationArgs>(
        "bifurcation",
        shards.argv(),
        &spec.base,
        shards.n(),
        spec.values.len(),
    )?;
    shards.check_job(&job)?;
    let columns = shards.join(|body, _| body.as_array()?.iter().map(column_from_body).collect())?;
    let d = Diagram {
        param: spec.param.name(),
        seeding: spec.seeding,
        complete: columns.len() == spec.column_count(),
        columns,
    };
    write(a, &spec, &d, size, stdout)
}

/// A column in a shard body, its index moved on by `offset` (the shard's first value):
/// [index, value, direction, points, λ1, attractor, diverged], the attractor null or
/// [class, rotation] (class: the period, or 0 chaotic, -1 quasi-periodic).
fn column_body(c: &Column, offset: usize) -> serde_json::Value {
    let attractor = c.attractor.as_ref().map(|a| match a {
        Attractor::Periodic { period, rotation } => serde_json::json!([period, bits(*rotation)]),
        Attractor::Chaotic => serde_json::json!([0, null]),
        Attractor::QuasiPeriodic => serde_json::json!([-1, null]),
    });
    let points: Vec<serde_json::Value> = c.points.iter().flatten().map(|&x| bits(x)).collect();
    serde_json::json!([
        c.index + offset,
        bits(c.value),
        c.direction,
        points,
        opt_bits(c.lambda1),
        attractor,
        c.diverged,
    ])
}

fn column_from_body(v: &serde_json::Value) -> Option<Column> {
    let [index, value, direction, points, lambda1, attractor, diverged] = v.as_array()?.as_slice()
    else {
        return None;
    };
    let flat: Vec<f64> = points
        .as_array()?
        .iter()
        .map(from_bits)
        .collect::<Option<_>>()?;
    if !flat.len().is_multiple_of(2) {
        return None;
    }
    let attractor = match attractor {
        serde_json::Value::Null => None,
        a => {
            let [class, rotation] = a.as_array()?.as_slice() else {
                return None;
            };
            Some(match class.as_i64()? {
                0 => Attractor::Chaotic,
                -1 => Attractor::QuasiPeriodic,
                p => Attractor::Periodic {
                    period: usize::try_from(p).ok()?,
                    rotation: from_bits(rotation)?,
                },
            })
        }
    };
    Some(Column {
        index: usize::try_from(index.as_u64()?).ok()?,
        value: from_bits(value)?,
        direction: match direction.as_str()? {
            "up" => Direction::Up,
            "down" => Direction::Down,
            _ => return None,
        },
        points: flat.chunks(2).map(|p| [p[0], p[1]]).collect(),
        lambda1: from_opt_bits(lambda1)?,
        attractor,
        diverged: match diverged {
            serde_json::Value::Null => None,
            d => Some(d.as_str()?.to_string()),
        },
    })
}

/// Write the outputs of a diagram: the images and CSV its flags name, and its JSON or CSV on
/// standard output (or into the file `stdout`).
fn write(
    a: &BifurcationArgs,
    spec: &SweepSpec,
    d: &Diagram,
    size: (u32, u32),
    stdout: Option<&str>,
) -> Result<()> {
    let obs = Observable::from(a.observable);
    let prov = provenance::of_run("bifurcation", &a.common, &spec.base)?;
    let meta = Meta {
        provenance: prov.json().to_string(),
        caption: a.caption.clone(),
    };
    for path in [&a.png, &a.svg].into_iter().flatten() {
        let figure = BifurcationFigure {
            diagram: d,
            observable: obs,
        };
        save(&figure, Path::new(path), size, &meta)?;
        eprintln!("wrote {path}");
    }
    if let Some(w) = diverged_warning("bifurcation", d) {
        eprintln!("{w}");
    }
    if a.json {
        let mut out = Out::to(stdout)?;
        let mut v = diagram_json(d);
        v["provenance"] = prov.json();
        v["units"] = serde_json::json!({
            "value": format!("{} in the model's units (docs/model.md)", d.param),
            "points": "[β, v] on the section: β rad wrapped to (−π, π], v rad per unit τ",
            "lambda1": "natural log per unit τ",
            "period": "section periods",
        });
        out.json(&v)?;
        return out.finish();
    }
    if a.out.is_some() || (a.png.is_none() && a.svg.is_none()) {
        let mut w = Out::to(a.out.as_deref().or(stdout))?;
        if !a.no_header {
            w.line(prov.csv_line())?;
        }
        w.csv(&csv_header(d), csv_rows(d).into_iter())?;
        w.finish()?;
    }
    if !a.quiet {
        eprintln!(
            "{} values of {}: {}",
            spec.values.len(),
            d.param,
            summary(d)
        );
    }
    Ok(())
}
