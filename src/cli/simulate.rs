//! `pendulab simulate`: the time history (τ, β, v) after the transient, written row by row as it
//! is computed (CSV); `--json` collects it first, within the memory limit.

use clap::Args;

use crate::cli::budget::{short, Budget, JSON_NUMBER_BYTES, SAMPLE_BYTES};
use crate::cli::common::{positive_count, CommonArgs, IntegratorArg};
use crate::cli::output::{
    check_outputs, csv_num, num, print_json, Columns, FigureArgs, Format, Out, OutputArgs,
};
use crate::cli::progress::{Progress, PROGRESS_STRIDE};
use crate::cli::provenance::{self, Provenance};
use crate::error::Result;
use crate::integrate::{check_finite, dopri5_sampled, state_rhs, DopriOptions};
use crate::model::wrap_angle;
use crate::plot::figures::{PhasePortrait, TimeHistory};
use crate::preset::Preset;

#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Record every N-th RK4 step (the dopri integrator samples the same times).
    #[arg(long, default_value_t = 1, value_parser = positive_count)]
    pub every: usize,
    /// Write CSV here instead of standard output.
    #[arg(long)]
    pub out: Option<String>,
    /// Print one JSON object instead of CSV: provenance, units and rows [{tau, beta, v}, …]
    /// (with control also u, and mu for adaptive control; docs/output.md).
    #[arg(long)]
    pub json: bool,
    /// With --png/--svg: draw β(τ) and v(τ) instead of the phase portrait (β, v).
    #[arg(long)]
    pub time_history: bool,
    #[command(flatten)]
    pub figure: FigureArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// The columns of `simulate` without control: (name, unit).
pub const COLUMNS: Columns<'static> = Columns(&[
    ("tau", "dimensionless time"),
    ("beta", "rad"),
    ("v", "rad per unit tau"),
]);

/// Draw the figure `a` asks for from the samples (τ, β, v).
pub fn simulate_figure(
    a: &SimulateArgs,
    p: &Preset,
    samples: Vec<[f64; 3]>,
    prov: &Provenance,
) -> Result<()> {
    if !a.figure.any() {
        return Ok(());
    }
    if a.time_history {
        let title = format!("Time history, preset {}", p.name);
        a.figure.save(&TimeHistory { title, samples }, &prov.json())
    } else {
        let title = format!("Phase portrait, preset {}", p.name);
        let points = samples.iter().map(|s| (wrap_angle(s[1]), s[2])).collect();
        a.figure
            .save(&PhasePortrait { title, points }, &prov.json())
    }
}

/// The number of samples a run of `p` records every `every` steps (both ends included).
pub fn sample_count(p: &Preset, every: usize) -> usize {
    p.run.periods * p.run.steps_per_period / every.max(1) + 1
}

/// Refuse, before any work, a run of `p` whose RK4 steps are absurd or whose `samples` `noun` kept
/// (`bytes_each` bytes each; 0 when they are streamed) exceed the memory limit.
pub fn check_history(
    command: &str,
    p: &Preset,
    (samples, noun): (f64, &str),
    bytes_each: f64,
    remedy: &str,
) -> Result<()> {
    let budget = Budget::current();
    let (periods, n) = (p.run.periods as f64, p.run.steps_per_period as f64);
    let cause = format!("--periods {}", short(periods));
    budget.serial().steps(
        command,
        &format!(
            "{cause} (with --transient {})",
            short(p.run.transient as f64)
        ),
        (p.run.transient as f64 + periods) * n,
        "lower --periods, --transient or --steps-per-period",
    )?;
    budget.keep(command, &cause, samples, noun, bytes_each, remedy)
}

/// The samples of `p` every `every` steps, as [`sample_count`] but in floating point (no
/// overflow for any count the flags accept).
pub fn sample_estimate(p: &Preset, every: usize) -> f64 {
    p.run.periods as f64 * p.run.steps_per_period as f64 / every.max(1) as f64 + 1.0
}

/// Call `row` with each recorded sample (τ, β, v) of a preset after its transient, in order.
pub fn for_each_sample(
    p: &Preset,
    integrator: IntegratorArg,
    every: usize,
    progress: &Progress,
    mut row: impl FnMut([f64; 3]) -> Result<()>,
) -> Result<()> {
    let every = every.max(1);
    let mut traj = p.trajectory()?;
    crate::cli::progress::transient(p.run.transient, progress.quiet(), |n| traj.skip_periods(n))?;
    let n_samples = sample_count(p, every);
    match integrator {
        IntegratorArg::Rk4 => {
            row([traj.tau(), traj.x[0], traj.x[1]])?;
            for i in 1..n_samples {
                traj.advance(every)?;
                row([traj.tau(), traj.x[0], traj.x[1]])?;
                if i % PROGRESS_STRIDE == 0 {
                    progress.set_position(i as u64);
                }
            }
            Ok(())
        }
        IntegratorArg::Dopri => {
            let model = p.model()?;
            let t_start = p.run.tau0;
            let t_rec = traj
                .rk
                .tau((p.run.transient * p.run.steps_per_period) as u64);
            let times: Vec<f64> = (0..n_samples)
                .map(|i| t_rec + (i * every) as f64 * traj.rk.h)
                .collect();
            let ys = dopri5_sampled(
                state_rhs(&model),
                t_start,
                p.x0,
                &times,
                &DopriOptions::default(),
            )?;
            for (t, y) in times.iter().zip(ys) {
                check_finite(*t, y)?;
                row([*t, y[0], y[1]])?;
            }
            Ok(())
        }
    }
}

/// The recorded samples (τ, β, v) of a preset after its transient.
pub fn time_history(
    p: &Preset,
    integrator: IntegratorArg,
    every: usize,
    progress: &Progress,
) -> Result<Vec<[f64; 3]>> {
    let mut out = Vec::with_capacity(sample_count(p, every));
    for_each_sample(p, integrator, every, progress, |r| {
        out.push(r);
        Ok(())
    })?;
    Ok(out)
}

/// Bytes `simulate` keeps per sample: none for streamed RK4 CSV; the dopri integrator's times
/// and states; the JSON document's numbers (a record of named fields); the samples a figure
/// draws.
fn kept_bytes(integrator: IntegratorArg, json: bool, figure: bool, columns: f64) -> f64 {
    let dopri = if integrator == IntegratorArg::Dopri {
        SAMPLE_BYTES + 8.0
    } else {
        0.0
    };
    let doc = if json {
        columns * (8.0 + JSON_NUMBER_BYTES) + 64.0
    } else {
        0.0
    };
    let drawn = if figure { SAMPLE_BYTES } else { 0.0 };
    dopri + doc + drawn
}

pub fn run(a: &SimulateArgs) -> Result<()> {
    a.figure.check()?;
    let [png, svg] = a.figure.outputs();
    check_outputs(&[("--out", a.out.as_deref(), Format::Csv), png, svg])?;
    let p = a.common.preset()?;
    let columns = if p.control.is_active() { 5.0 } else { 3.0 };
    check_history(
        "simulate",
        &p,
        (sample_estimate(&p, a.every), "samples"),
        kept_bytes(a.common.integrator, a.json, a.figure.any(), columns),
        "lower --periods or raise --every",
    )?;
    let prov = provenance::of_run("simulate", &a.common, &p)?;
    let progress = Progress::new(
        sample_count(&p, a.every) as u64,
        "simulating",
        a.output.quiet,
    );
    if p.control.is_active() {
        let output = crate::cli::control::SimulateOutput {
            integrator: a.common.integrator,
            every: a.every,
            out: a.out.as_deref(),
            json: a.json,
            header: &a.output,
            keep: a.figure.any(),
        };
        let drawn = crate::cli::control::simulate(&p, &output, &prov, &progress)?;
        return simulate_figure(a, &p, drawn, &prov);
    }
    if a.json {
        let rows = time_history(&p, a.common.integrator, a.every, &progress)?;
        progress.finish();
        let records = rows
            .iter()
            .map(|r| COLUMNS.record(r.iter().map(|x| num(*x))))
            .collect();
        let doc = COLUMNS.document(prov.json(), serde_json::json!({}), records);
        simulate_figure(a, &p, rows, &prov)?;
        return print_json(&doc);
    }
    let mut drawn = Vec::new();
    let keep = a.figure.any();
    let mut out = Out::to(a.out.as_deref())?;
    out.provenance(&a.output, &prov.csv_line())?;
    out.line(COLUMNS.header())?;
    for_each_sample(&p, a.common.integrator, a.every, &progress, |r| {
        if keep {
            drawn.push(r);
        }
        out.line(format_args!(
            "{},{},{}",
            csv_num(r[0]),
            csv_num(r[1]),
            csv_num(r[2])
        ))
    })?;
    progress.finish();
    out.finish()?;
    simulate_figure(a, &p, drawn, &prov)
}
