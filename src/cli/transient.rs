//! `pendulab transient`: transient chaos from a box of initial conditions (docs/analytic.md,
//! "Transient chaos"): the distribution of the finite-time λ1 over a window, the lifetimes on
//! the chaotic saddle, the survival fraction P(t), its escape rate κ (least squares and maximum
//! likelihood), the mean lifetime and the saddle's partial dimension d1 = 1 − κ/(λ̄1 T).

use clap::Args;

use crate::analysis::transient::{
    histogram, transient_stats, transient_trajectories, TransientOptions, TransientStats,
};
use crate::cli::budget::{short, Budget, CSV_ROW_BYTES};
use crate::cli::common::{positive_count, CommonArgs, IntegratorArg};
use crate::cli::output::{check_outputs, csv_num, num, print_json, Columns, Format, Out};
use crate::cli::output::{fixed, OutputArgs};
use crate::cli::progress::Progress;
use crate::cli::provenance;
use crate::error::{Error, Result};

#[derive(Debug, Args)]
pub struct TransientArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// β range of the box of initial conditions, FROM:TO.
    #[arg(long, default_value = "-3.14159265:3.14159265", allow_hyphen_values = true, value_parser = interval)]
    pub beta: (f64, f64),
    /// v range of the box, FROM:TO.
    #[arg(long, default_value = "-2.5:2.5", allow_hyphen_values = true, value_parser = interval)]
    pub v: (f64, f64),
    /// Initial states per side of the box (GRID × GRID at the cell centres).
    #[arg(long, default_value_t = 24, value_parser = positive_count)]
    pub grid: usize,
    /// Section periods of the finite-time λ1.
    #[arg(long, default_value_t = 30, value_parser = positive_count)]
    pub window: usize,
    /// Section periods each trajectory is followed at most (≥ --window).
    #[arg(long, default_value_t = 1500, value_parser = positive_count)]
    pub max_periods: usize,
    /// A section point back within this distance after p ≤ --max-period periods, 8 periods in
    /// a row, counts as settled on a periodic attractor.
    #[arg(long, default_value_t = 1e-4)]
    pub tol: f64,
    /// Largest period looked for when deciding that a trajectory has settled.
    #[arg(long, default_value_t = 16, value_parser = positive_count)]
    pub max_period: usize,
    /// Bins of the finite-time λ1 histogram.
    #[arg(long, default_value_t = 20, value_parser = positive_count)]
    pub bins: usize,
    /// Write every trajectory as CSV here (beta0, v0, lambda1, lambda1_late, lifetime,
    /// diverged).
    #[arg(long, value_name = "F.csv")]
    pub csv: Option<String>,
    /// Print one JSON object: provenance, the escape fit, the mean lifetime, the saddle's λ1
    /// and d1, the histogram, P(t) and the trajectories as records (docs/output.md).
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// The clap value parser of `FROM:TO` (finite, FROM < TO).
fn interval(text: &str) -> std::result::Result<(f64, f64), String> {
    let (a, b) = text
        .split_once(':')
        .ok_or_else(|| format!("'{text}' is not a range FROM:TO"))?;
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("'{s}' in '{text}' is not a finite number"))
    };
    let (a, b) = (num(a)?, num(b)?);
    if a < b {
        Ok((a, b))
    } else {
        Err(format!("'{text}': FROM must be below TO"))
    }
}

/// The columns of the trajectories: (name, unit).
pub const COLUMNS: Columns<'static> = Columns(&[
    ("beta0", "rad"),
    ("v0", "per unit tau"),
    ("lambda1", "per unit tau, finite-time over the window"),
    (
        "lambda1_late",
        "per unit tau, over the second half of the window",
    ),
    (
        "lifetime",
        "section periods until settled (empty: still on the saddle or diverged)",
    ),
    ("diverged", "true or false"),
]);

/// Bytes kept per trajectory: the record and its CSV row.
const TRAJECTORY_BYTES: f64 = 48.0;

pub fn run(a: &TransientArgs) -> Result<()> {
    check_outputs(&[("--csv", a.csv.as_deref(), Format::Csv)])?;
    let p = a.common.preset()?;
    if p.control.is_active() {
        return Err(Error::Input(
            "transient: the box runs on the SIMD ensemble, which has no control laws; \
             use --control none"
                .into(),
        ));
    }
    if a.common.integrator != IntegratorArg::Rk4 {
        return Err(Error::Input(
            "transient: --integrator dopri is not available here (the box runs on the RK4 \
             ensemble)"
                .into(),
        ));
    }
    let o = TransientOptions {
        beta: a.beta,
        v: a.v,
        grid: a.grid,
        extra: vec![],
        section: p.run.section,
        steps_per_period: p.run.steps_per_period,
        tau0: p.run.tau0,
        window: a.window,
        max_periods: a.max_periods,
        tol: a.tol,
        max_period: a.max_period,
    };
    o.check()?;
    let count = (a.grid * a.grid) as f64;
    let budget = Budget::current();
    budget.keep(
        "transient",
        &format!("--grid {}", short(a.grid as f64)),
        count,
        "trajectories",
        TRAJECTORY_BYTES + if a.csv.is_some() { CSV_ROW_BYTES } else { 0.0 },
        "lower --grid",
    )?;
    budget.lane_steps(
        "transient",
        &format!(
            "--grid {} with --max-periods {}",
            short(a.grid as f64),
            short(a.max_periods as f64)
        ),
        o.lane_periods() * p.run.steps_per_period as f64,
        "lower --grid or --max-periods",
    )?;
    let prov = provenance::of_run("transient", &a.common, &p)?;
    let model = p.model()?;
    let period = p.rk4()?.period;
    let progress = Progress::new(count as u64, "trajectories", a.output.quiet);
    let ts = transient_trajectories(&model, &o, &|n| progress.inc(n as u64))?;
    progress.finish();
    let stats = transient_stats(ts, &o, period);
    if let Some(path) = &a.csv {
        let mut out = Out::create(path)?;
        out.provenance(&a.output, &prov.csv_line())?;
        out.csv(
            &COLUMNS.header(),
            stats.trajectories.iter().map(|t| {
                format!(
                    "{},{},{},{},{},{}",
                    csv_num(t.x0[0]),
                    csv_num(t.x0[1]),
                    csv_num(t.lambda1),
                    csv_num(t.lambda1_late),
                    t.lifetime.map_or(String::new(), |l| l.to_string()),
                    t.diverged
                )
            }),
        )?;
        out.finish()?;
    }
    if a.json {
        return print_json(&document(&stats, a.bins, period, prov.json()));
    }
    text(&stats, a, period, &prov.changed_text())
}

/// The JSON document (docs/output.md): the fields of the box and its trajectories as records.
fn document(
    s: &TransientStats,
    bins: usize,
    period: f64,
    prov: serde_json::Value,
) -> serde_json::Value {
    let lambdas: Vec<f64> = s.trajectories.iter().map(|t| t.lambda1).collect();
    let (edges, counts) = histogram(&lambdas, bins);
    let hist: Vec<serde_json::Value> = counts
        .iter()
        .enumerate()
        .map(|(i, c)| serde_json::json!({"from": num(edges[i]), "to": num(edges[i + 1]), "count": c}))
        .collect();
    let (fit, reason) = match &s.escape {
        Ok(f) => (
            serde_json::json!({
                "kappa_per_period": num(f.kappa),
                "kappa_error": num(f.error),
                "kappa_mle_per_period": num(f.kappa_mle),
                "kappa_per_tau": num(f.kappa / period),
                "fitted_from_period": f.from,
                "fitted_to_period": f.to,
                "escapes": f.escapes,
            }),
            serde_json::Value::Null,
        ),
        Err(why) => (serde_json::Value::Null, serde_json::json!(why)),
    };
    let rows = s
        .trajectories
        .iter()
        .map(|t| {
            COLUMNS.record([
                num(t.x0[0]),
                num(t.x0[1]),
                num(t.lambda1),
                num(t.lambda1_late),
                t.lifetime.map_or(serde_json::Value::Null, |l| l.into()),
                t.diverged.into(),
            ])
        })
        .collect();
    let fields = serde_json::json!({
        "section_period": num(period),
        "escape": fit,
        "escape_reason": reason,
        "mean_lifetime_periods": s.mean_lifetime.map(num),
        "survivors": s.survivors,
        "diverged": s.diverged,
        "saddle_lambda1": s.saddle_lambda1.map(num),
        "dimension_d1": s.dimension.map(num),
        "lambda1_histogram": hist,
        "survival": s.survival.iter().map(|x| num(*x)).collect::<Vec<_>>(),
    });
    COLUMNS.document(prov, fields, rows)
}

/// The text summary.
fn text(s: &TransientStats, a: &TransientArgs, period: f64, changed: &str) -> Result<()> {
    let mut out = Out::stdout();
    let n = s.trajectories.len();
    out.line(format_args!(
        "preset            {} ({n} initial states, β {}:{}, v {}:{}; λ1 over {} periods, followed up to {})",
        a.common.preset, a.beta.0, a.beta.1, a.v.0, a.v.1, a.window, a.max_periods
    ))?;
    if !changed.is_empty() {
        out.line(format_args!("set               {changed}"))?;
    }
    match &s.escape {
        Ok(f) => {
            out.line(format_args!(
                "escape rate       κ = {} ± {} per period ({} per unit τ), maximum likelihood {}; fitted on periods {}–{} ({} escapes)",
                fixed(f.kappa, 6, false),
                short(f.error),
                fixed(f.kappa / period, 6, false),
                fixed(f.kappa_mle, 6, false),
                f.from,
                f.to,
                f.escapes
            ))?;
        }
        Err(why) => out.line(format_args!("escape rate       not fitted: {why}"))?,
    }
    out.line(format_args!(
        "lifetimes         mean {} periods of those that settled; {} still on the saddle, {} diverged",
        s.mean_lifetime
            .map_or("none settled".into(), |m| fixed(m, 2, false)),
        s.survivors,
        s.diverged
    ))?;
    out.line(format_args!(
        "saddle            λ1 = {} (mean over the window of those not settled by its end), d1 = {}",
        s.saddle_lambda1
            .map_or("none on the saddle".into(), |l| fixed(l, 6, true)),
        s.dimension
            .map_or("not known (no fit or λ1 ≤ 0)".into(), |d| fixed(
                d, 4, false
            ))
    ))?;
    let lambdas: Vec<f64> = s.trajectories.iter().map(|t| t.lambda1).collect();
    let (edges, counts) = histogram(&lambdas, a.bins);
    let most = counts.iter().copied().max().unwrap_or(0).max(1);
    out.line("finite-time λ1    histogram (from, to, count)")?;
    for (i, c) in counts.iter().enumerate() {
        out.line(format_args!(
            "  {:>10} {:>10} {:>6} {}",
            fixed(edges[i], 4, true),
            fixed(edges[i + 1], 4, true),
            c,
            "#".repeat(40 * c / most)
        ))?;
    }
    out.finish()
}
