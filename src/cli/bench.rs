//! `pendulab bench sweep`: the bifurcation-sweep benchmark workload (see [`crate::analysis::bench_sweep`]),
//! timed on all cores, with the peer's checksum; optionally the section points as CSV. `bench
//! regime`, `lyapunov-map`, `basins` and `control-scan`: one workload per analysis, timed on the
//! SIMD ensemble and on the scalar path on the same work in the same process, with the ratio.

use clap::{Args, Subcommand, ValueEnum};

use rayon::prelude::*;

use crate::analysis::bench_sweep::{
    bench_lyapunov_map, bench_regime, run_bench_sweep, time_path, workload_report, BenchRun,
    PathTiming, WorkloadReport, BENCH_RECORDED, BENCH_STEPS_PER_PERIOD, BENCH_TRANSIENT,
    WORKLOAD_PERIODS,
};
use crate::analysis::control_scan::{control_scan, scan_key};
use crate::analysis::controlled::controlled_lyapunov;
use crate::basins::interpolated::section_map;
use crate::basins::{map_nodes, Grid, InterpolatedMap, Window};
use crate::cli::budget::{short, Budget, CSV_ROW_BYTES, POINT_BYTES};
use crate::cli::common::positive_count;
use crate::cli::output::{check_outputs, print_json, write_csv, Format, Out};
use crate::cli::progress::Progress;
use crate::control::SchemeKind;
use crate::error::{Error, Result};
use crate::preset::Preset;
use crate::registry::{linspace, Spacing};

#[derive(Debug, Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub which: BenchWhich,
}

/// The benchmarks.
#[derive(Debug, Subcommand)]
pub enum BenchWhich {
    /// The bifurcation-sweep workload of `bench/peer_sweep.py`: γ 1.8..3.2 in 400 values, 300 + 100
    /// periods of 100 RK4 steps, all model terms on (1.6e7 RK4 steps).
    #[command(after_help = "Example:\n  pendulab bench sweep --json")]
    Sweep(BenchSweepArgs),
    /// A regime map's work: the section points of --count cells of the benchmark model
    /// (γ 1.8..2.4, 100 + 200 periods of 100 steps) on the SIMD ensemble and by scalar RK4.
    #[command(after_help = "Example:\n  pendulab bench regime --count 256 --json")]
    Regime(BenchWorkloadArgs),
    /// A λ1 map's work: Benettin's spectrum of --count cells (as `bench regime`) on the tangent
    /// ensemble and by the scalar Benettin.
    #[command(after_help = "Example:\n  pendulab bench lyapunov-map --count 128")]
    LyapunovMap(BenchWorkloadArgs),
    /// The node images of a basin map: one section period of the `basins-coexisting` preset
    /// from each node of a --count × --count grid, on the SIMD ensemble and by scalar RK4.
    #[command(after_help = "Example:\n  pendulab bench basins --count 200 --json")]
    Basins(BenchWorkloadArgs),
    /// A control scan's work: --count values of the --scheme's parameter on its control preset
    /// (100 + 200 periods, two trajectories each), the law in SIMD lanes and by the scalar
    /// controlled trajectory.
    #[command(
        after_help = "Examples:\n  pendulab bench control-scan --count 64\n  pendulab bench control-scan --scheme sliding --count 32 --json"
    )]
    ControlScan(BenchControlScanArgs),
}

/// The options of `bench control-scan`.
#[derive(Debug, Args)]
pub struct BenchControlScanArgs {
    #[command(flatten)]
    pub workload: BenchWorkloadArgs,
    /// The law scanned (the ones that run in SIMD lanes): none (γ 1.9..2.3 on control-torque),
    /// torque (T0 0..1.5 on control-torque), periodic (γ2 0..4 on control-periodic), sliding
    /// (λ 1..4 on control-sliding)
    #[arg(long, value_enum, default_value_t = BenchScheme::Torque)]
    pub scheme: BenchScheme,
}

/// The control laws `bench control-scan` measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BenchScheme {
    None,
    Torque,
    Periodic,
    Sliding,
}

impl BenchScheme {
    /// The scheme, and the preset, parameter and range its workload scans.
    fn workload(self) -> (SchemeKind, &'static str, &'static str, f64, f64) {
        match self {
            BenchScheme::None => (SchemeKind::None, "control-torque", "gamma", 1.9, 2.3),
            BenchScheme::Torque => (SchemeKind::Torque, "control-torque", "T0", 0.0, 1.5),
            BenchScheme::Periodic => (SchemeKind::Periodic, "control-periodic", "gamma2", 0.0, 4.0),
            BenchScheme::Sliding => (SchemeKind::Sliding, "control-sliding", "lambda", 1.0, 4.0),
        }
    }
}

/// The options of the per-analysis workloads.
#[derive(Debug, Args)]
pub struct BenchWorkloadArgs {
    /// Size of the work: cells, values, or grid nodes per side (basins).
    #[arg(long, default_value_t = 64, value_parser = positive_count)]
    pub count: usize,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = positive_count)]
    pub threads: Option<usize>,
    /// Print one JSON object: workload, work, rk4_steps, threads, simd and scalar
    /// {wall_seconds, ns_per_step_per_core, cpu_ns_per_step}, speedup, lanes, kernel.
    #[arg(long)]
    pub json: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct BenchSweepArgs {
    /// Number of γ values (the workload has 400).
    #[arg(long, default_value_t = 400, value_parser = positive_count)]
    pub count: usize,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = positive_count)]
    pub threads: Option<usize>,
    /// Timed repetitions; the fastest is reported.
    #[arg(long, default_value_t = 1, value_parser = positive_count)]
    pub repeat: usize,
    /// Write the section points as CSV gamma,beta,v (β unwrapped), like `peer_sweep.py`.
    #[arg(long, value_name = "F.csv")]
    pub out: Option<String>,
    /// Print one JSON object: values, rk4_steps, threads, wall_seconds, ns_per_step_all_cores,
    /// ns_per_step_per_core, cpu_ns_per_step, checksum, diverged, lanes.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &BenchArgs) -> Result<()> {
    match &a.which {
        BenchWhich::Sweep(s) => run_sweep(s),
        BenchWhich::Regime(w) => run_workload(w, "regime", None),
        BenchWhich::LyapunovMap(w) => run_workload(w, "lyapunov-map", None),
        BenchWhich::Basins(w) => run_workload(w, "basins", None),
        BenchWhich::ControlScan(c) => run_workload(&c.workload, "control-scan", Some(c.scheme)),
    }
}

/// RK4 steps of a workload of size `count` (the scalar path's), for the time estimate.
fn workload_steps(name: &str, count: usize) -> Result<f64> {
    let (tr, pe) = WORKLOAD_PERIODS;
    let n = count as f64;
    Ok(match name {
        "basins" => n * n * Preset::bundled("basins-coexisting")?.run.steps_per_period as f64,
        "control-scan" => {
            n * (tr + 2 * pe) as f64
                * Preset::bundled("control-torque")?.run.steps_per_period as f64
        }
        _ => n * ((tr + pe) * BENCH_STEPS_PER_PERIOD) as f64,
    })
}

/// The basins workload: the node images of a `count` × `count` grid of the `basins-coexisting`
/// preset by [`map_nodes`] (the ensemble) and by the scalar [`section_map`] of each node.
fn bench_basins(count: usize) -> Result<WorkloadReport> {
    let p = Preset::bundled("basins-coexisting")?;
    let rk = p.rk4()?;
    let grid = Grid {
        n_beta: count,
        n_v: count,
    };
    let nodes = InterpolatedMap::nodes(&Window::full_turn(-4.0, 4.0), &grid);
    let steps = (nodes.len() * rk.steps_per_period) as u64;
    let (simd, _) = time_path(steps, || Ok(map_nodes(&rk, &nodes)))?;
    let (scalar, _) = time_path(steps, || {
        Ok(nodes
            .par_iter()
            .map(|&x| section_map(&rk, x).unwrap_or([f64::NAN; 2]))
            .collect::<Vec<_>>())
    })?;
    let work = format!(
        "{} nodes of a {count} × {count} grid (β full turn, v in [−4, 4]), one period of {} steps",
        nodes.len(),
        rk.steps_per_period
    );
    Ok(workload_report("basins", work, steps, simd, scalar))
}

/// The control-scan workload of `scheme`: --count values of its parameter ([`BenchScheme`]) by
/// [`control_scan`] (the law in SIMD lanes) and by [`controlled_lyapunov`] per value (the
/// scalar controlled trajectories), 100 + 200 periods.
fn bench_control_scan(scheme: BenchScheme, count: usize) -> Result<WorkloadReport> {
    let (kind, preset, param, from, to) = scheme.workload();
    let mut base = Preset::bundled(preset)?;
    base.control.scheme = kind;
    (base.run.transient, base.run.periods) = WORKLOAD_PERIODS;
    let values = linspace(from, to, count, Spacing::Fraction);
    let (tr, pe, n) = (
        base.run.transient,
        base.run.periods,
        base.run.steps_per_period,
    );
    let steps = (count * (tr + 2 * pe) * n) as u64;
    let (simd, _) = time_path(steps, || control_scan(&base, kind, param, &values))?;
    let key = scan_key(param);
    let (scalar, _) = time_path(steps, || {
        Ok(values
            .par_iter()
            .map(|&x| {
                let mut p = base.clone();
                p.apply_overrides(&[format!("{key}={x}")])?;
                controlled_lyapunov(&p)
            })
            .collect::<Vec<_>>())
    })?;
    let work = format!(
        "{count} values of {param} on {preset} ({} control), {tr} + {pe} periods of {n} steps, \
         two trajectories",
        kind.name()
    );
    Ok(workload_report("control-scan", work, steps, simd, scalar))
}

fn run_workload(a: &BenchWorkloadArgs, name: &str, scheme: Option<BenchScheme>) -> Result<()> {
    if let Some(n) = a.threads.filter(|&n| n > MAX_THREADS) {
        return Err(Error::Input(format!(
            "bench {name}: --threads {} is more than {MAX_THREADS} threads",
            short(n as f64)
        )));
    }
    // both paths: the scalar one at the cost of a scalar step, the lanes cheaper
    Budget::current().steps(
        &format!("bench {name}"),
        &format!("--count {}", short(a.count as f64)),
        2.0 * workload_steps(name, a.count)?,
        "lower --count",
    )?;
    let threads = a.threads.unwrap_or_else(rayon::current_num_threads);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::thread_pool(format!("cannot start {threads} threads"), e))?;
    let progress = Progress::new(1, &format!("bench {name}"), a.quiet || a.json);
    let report = pool.install(|| match name {
        "regime" => bench_regime(a.count),
        "lyapunov-map" => bench_lyapunov_map(a.count),
        "basins" => bench_basins(a.count),
        _ => bench_control_scan(scheme.unwrap_or(BenchScheme::Torque), a.count),
    })?;
    progress.inc(1);
    progress.finish();
    if a.json {
        return print_json(&with_provenance(&report, name, WORKLOAD_UNITS)?);
    }
    let cpu = |t: &PathTiming| {
        t.cpu_ns_per_step
            .map_or(String::new(), |c| format!(", {c:.1} ns CPU per step"))
    };
    let mut out = Out::stdout();
    out.line(format_args!(
        "pendulab bench {name}: {}, {} RK4 steps, {} threads, {} lanes ({})",
        report.work,
        report.rk4_steps,
        report.threads,
        report.lanes,
        report.kernel.name()
    ))?;
    for (what, t) in [("simd", &report.simd), ("scalar", &report.scalar)] {
        out.line(format_args!(
            "  {what:<6} {:.3} s wall, {:.1} ns/step per core{}",
            t.wall_seconds,
            t.ns_per_step_per_core,
            cpu(t)
        ))?;
    }
    out.line(format_args!(
        "  the SIMD path is {:.1}× faster than the scalar path",
        report.speedup
    ))?;
    out.finish()
}

/// The most worker threads a benchmark starts.
pub const MAX_THREADS: usize = 1024;

/// Refuse a benchmark whose RK4 steps (per value and repetition) are absurd, or whose section
/// points (kept for the checksum and --out) exceed the memory limit.
fn check_bench_cost(a: &BenchSweepArgs) -> Result<()> {
    if let Some(n) = a.threads.filter(|&n| n > MAX_THREADS) {
        return Err(Error::Input(format!(
            "bench sweep: --threads {} is more than {MAX_THREADS} threads",
            short(n as f64)
        )));
    }
    let budget = Budget::current();
    let values = a.count as f64;
    let cause = format!(
        "--count {} with --repeat {}",
        short(values),
        short(a.repeat as f64)
    );
    budget.lane_steps(
        "bench sweep",
        &cause,
        values
            * a.repeat as f64
            * ((BENCH_TRANSIENT + BENCH_RECORDED) * BENCH_STEPS_PER_PERIOD) as f64,
        "lower --count or --repeat",
    )?;
    budget.keep(
        "bench sweep",
        &format!("--count {}", short(values)),
        values * BENCH_RECORDED as f64,
        "section points",
        POINT_BYTES + if a.out.is_some() { CSV_ROW_BYTES } else { 0.0 },
        "lower --count",
    )
}

fn run_sweep(a: &BenchSweepArgs) -> Result<()> {
    check_outputs(&[("--out", a.out.as_deref(), Format::Csv)])?;
    check_bench_cost(a)?;
    let threads = a.threads.unwrap_or_else(rayon::current_num_threads);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::thread_pool(format!("cannot start {threads} threads"), e))?;
    let mut best: Option<BenchRun> = None;
    for _ in 0..a.repeat {
        let run = pool.install(|| run_bench_sweep(a.count))?;
        if best
            .as_ref()
            .is_none_or(|b| run.report.wall_seconds < b.report.wall_seconds)
        {
            best = Some(run);
        }
    }
    let BenchRun {
        report,
        gammas,
        points,
    } = best.expect("at least one repetition");
    if let Some(path) = &a.out {
        write_csv(
            Some(path),
            "gamma,beta,v",
            gammas.iter().zip(&points).flat_map(|(g, pts)| {
                pts.iter()
                    .map(move |p| format!("{g:.17e},{:.17e},{:.17e}", p[0], p[1]))
            }),
        )?;
    }
    if a.json {
        return print_json(&with_provenance(&report, "sweep", SWEEP_UNITS)?);
    }
    let cpu = report
        .cpu_ns_per_step
        .map_or(String::new(), |c| format!(", {c:.1} ns CPU time per step"));
    let mut out = Out::stdout();
    out.line(format_args!(
        "pendulab sweep: {} values, {} RK4 steps, {:.3} s wall, {:.1} ns/step (all cores), \
         {:.1} ns/step per core ({} threads, {} SIMD lanes{cpu}), checksum {:.6}",
        report.values,
        report.rk4_steps,
        report.wall_seconds,
        report.ns_per_step_all_cores,
        report.ns_per_step_per_core,
        report.threads,
        report.lanes,
        report.checksum
    ))?;
    if report.diverged > 0 {
        out.line(format_args!("{} values diverged", report.diverged))?;
    }
    out.finish()
}

/// The units of `bench sweep --json`'s fields.
const SWEEP_UNITS: &[(&str, &str)] = &[
    ("values", "γ values swept (count)"),
    ("rk4_steps", "RK4 steps of the work (count)"),
    ("threads", "worker threads (count)"),
    ("wall_seconds", "s of wall time"),
    (
        "ns_per_step_all_cores",
        "ns of wall time per RK4 step, all threads together",
    ),
    (
        "ns_per_step_per_core",
        "ns of wall time × threads per RK4 step",
    ),
    (
        "cpu_ns_per_step",
        "ns of the process's CPU time per RK4 step",
    ),
    (
        "checksum",
        "rad: the sum of every recorded β wrapped to [−π, π)",
    ),
    ("diverged", "values whose trajectory diverged (count)"),
    ("lanes", "trajectories per SIMD ensemble (count)"),
    ("kernel", "the vector kernel the ensemble ran on"),
];

/// The units of the per-analysis workloads' `--json` fields.
const WORKLOAD_UNITS: &[(&str, &str)] = &[
    ("workload", "the analysis whose work is timed"),
    ("work", "the work, in words"),
    ("rk4_steps", "RK4 steps of the work (count)"),
    ("threads", "worker threads (count)"),
    (
        "simd",
        "the SIMD path: wall_seconds in s, ns_per_step_per_core (wall time × threads) and \
         cpu_ns_per_step (process CPU time) in ns per RK4 step",
    ),
    ("scalar", "the scalar path, in the units of simd"),
    ("speedup", "scalar time over SIMD time (dimensionless)"),
    ("lanes", "trajectories per SIMD ensemble (count)"),
    ("kernel", "the vector kernel the ensemble ran on"),
];

/// A report as the JSON every command prints: its fields, `"provenance"` (the preset and run
/// settings of `workload`'s work) and `"units"`.
fn with_provenance(
    report: &impl serde::Serialize,
    workload: &str,
    units: &[(&str, &str)],
) -> Result<serde_json::Value> {
    let mut v = serde_json::to_value(report)
        .map_err(|e| Error::json("cannot encode the report as JSON", e))?;
    v["provenance"] = crate::cli::provenance::of_bench(workload)?.json();
    v["units"] = units
        .iter()
        .map(|(k, u)| (k.to_string(), serde_json::Value::from(*u)))
        .collect::<serde_json::Map<_, _>>()
        .into();
    Ok(v)
}
