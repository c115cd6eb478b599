//! `pendulab bench sweep`: the bifurcation-sweep benchmark workload (see [`crate::analysis::bench_sweep`]),
//! timed on all cores, with the peer's checksum; optionally the section points as CSV.

use clap::{Args, Subcommand};

use crate::analysis::bench_sweep::{
    run_bench_sweep, BenchRun, BENCH_RECORDED, BENCH_STEPS_PER_PERIOD, BENCH_TRANSIENT,
};
use crate::cli::budget::{short, Budget, CSV_ROW_BYTES, POINT_BYTES};
use crate::cli::common::positive_count;
use crate::cli::output::{check_outputs, print_json, write_csv, Format, Out};
use crate::error::{Error, Result};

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
    }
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
        return print_json(
            &serde_json::to_value(&report)
                .map_err(|e| Error::json("cannot encode the report as JSON", e))?,
        );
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
