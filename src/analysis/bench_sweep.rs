//! The bifurcation-sweep benchmark workload, exactly as the numba reference
//! `bench/peer_sweep.py` runs it: all terms of the model active (docs/model.md §1), γ from
//! 1.8 to 3.2 in 400 values (numpy `linspace` spacing), 300 transient + 100 recorded periods,
//! 100 RK4 steps per period, fresh initial state (β0 = π + 0.5, v0 = 0): 1.6·10⁷ RK4 steps.
//! The checksum is the peer's: the sum of all recorded β wrapped to [−π, π).

use std::f64::consts::{PI, TAU};
use std::time::Instant;

use rayon::prelude::*;

use crate::error::Result;
use crate::integrate::ensemble::{batch_section_points, Kernel, LANES};
use crate::integrate::Section;
use crate::model::{Model, Params};
use crate::registry::{linspace, Spacing};

/// The benchmark's model parameters (the top of `peer_sweep.py`); γ is swept.
pub fn bench_params(gamma: f64) -> Params {
    Params {
        j11: 1.0,
        j22: 1.0,
        j33: 0.2,
        j12: 0.1,
        j13: 0.05,
        j23: 0.02,
        c: 0.2,
        rho: 0.5,
        d: 0.2,
        eta: 2.0,
        eta_s: 2.0,
        gamma,
    }
}

/// The benchmark's initial state (β0, v0) = (π + 0.5, 0).
pub const BENCH_X0: [f64; 2] = [PI + 0.5, 0.0];
/// Transient periods discarded.
pub const BENCH_TRANSIENT: usize = 300;
/// Periods recorded.
pub const BENCH_RECORDED: usize = 100;
/// RK4 steps per period.
pub const BENCH_STEPS_PER_PERIOD: usize = 100;

/// What one run of the benchmark measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchReport {
    pub values: usize,
    pub rk4_steps: u64,
    pub threads: usize,
    pub wall_seconds: f64,
    /// Wall time per RK4 step, all threads together.
    pub ns_per_step_all_cores: f64,
    /// Wall time × threads per RK4 step: the cost of one step on one core.
    pub ns_per_step_per_core: f64,
    /// CPU time of the whole process per RK4 step (Linux: from /proc/self/task/*/schedstat),
    /// unaffected by other programs competing for the cores.
    pub cpu_ns_per_step: Option<f64>,
    /// Sum of all recorded β wrapped to [−π, π) (the peer's checksum).
    pub checksum: f64,
    /// Values whose trajectory diverged (none on this workload).
    pub diverged: usize,
    /// Trajectories per ensemble.
    pub lanes: usize,
    /// The vector kernel the ensemble ran on (the widest the CPU has).
    pub kernel: Kernel,
}

/// The section points of the workload: for each γ, the recorded (β, v) (or the divergence).
pub fn bench_section_points(gammas: &[f64]) -> Result<Vec<Result<Vec<[f64; 2]>>>> {
    let models: Vec<Model> = gammas
        .iter()
        .map(|&g| Model::new(bench_params(g)))
        .collect::<Result<_>>()?;
    let batches: Vec<_> = models
        .par_chunks(LANES)
        .map(|ms| {
            batch_section_points(
                ms,
                &vec![BENCH_X0; ms.len()],
                Section::Eta,
                BENCH_STEPS_PER_PERIOD,
                0.0,
                BENCH_TRANSIENT,
                BENCH_RECORDED,
            )
        })
        .collect::<Result<_>>()?;
    Ok(batches.into_iter().flatten().collect())
}

/// A timed run: the report, the γ values and their section points (empty where diverged).
#[derive(Debug, Clone)]
pub struct BenchRun {
    pub report: BenchReport,
    pub gammas: Vec<f64>,
    pub points: Vec<Vec<[f64; 2]>>,
}

/// Run the workload with `count` γ values on the current rayon pool and time it.
pub fn run_bench_sweep(count: usize) -> Result<BenchRun> {
    let gammas = linspace(1.8, 3.2, count, Spacing::Numpy);
    let threads = rayon::current_num_threads();
    let cpu0 = process_cpu_ns();
    let t0 = Instant::now();
    let results = bench_section_points(&gammas)?;
    let wall = t0.elapsed().as_secs_f64();
    let cpu = process_cpu_ns().zip(cpu0).map(|(b, a)| b.saturating_sub(a));
    let steps = (count * (BENCH_TRANSIENT + BENCH_RECORDED) * BENCH_STEPS_PER_PERIOD) as u64;
    let diverged = results.iter().filter(|r| r.is_err()).count();
    let points: Vec<Vec<[f64; 2]>> = results.into_iter().map(|r| r.unwrap_or_default()).collect();
    let checksum = points
        .iter()
        .flatten()
        .map(|p| (p[0] + PI).rem_euclid(TAU) - PI)
        .sum();
    let report = BenchReport {
        values: count,
        rk4_steps: steps,
        threads,
        wall_seconds: wall,
        ns_per_step_all_cores: wall * 1e9 / steps as f64,
        ns_per_step_per_core: wall * 1e9 * threads as f64 / steps as f64,
        cpu_ns_per_step: cpu.map(|ns| ns as f64 / steps as f64),
        checksum,
        diverged,
        lanes: LANES,
        kernel: Kernel::detect(),
    };
    Ok(BenchRun {
        report,
        gammas,
        points,
    })
}

/// CPU time consumed so far by all threads of this process, in ns (None where the kernel does
/// not expose /proc/self/task/*/schedstat).
fn process_cpu_ns() -> Option<u64> {
    let mut total = 0u64;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let stat = std::fs::read_to_string(task.ok()?.path().join("schedstat")).ok()?;
        total += stat.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(total)
}

/// One side of a workload measured: the SIMD path or the scalar one on the same work.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct PathTiming {
    pub wall_seconds: f64,
    /// Wall time × threads per RK4 step of the work.
    pub ns_per_step_per_core: f64,
    /// CPU time of the process per RK4 step (None without /proc/self/task/*/schedstat).
    pub cpu_ns_per_step: Option<f64>,
}

/// A workload of one analysis timed on the SIMD ensemble and on the scalar path in the same
/// process: the RK4 steps of the work (those the scalar path takes) and the two timings.
#[derive(Debug, Clone, serde::Serialize)]
pub struct WorkloadReport {
    pub workload: String,
    /// What the work is, in words.
    pub work: String,
    pub rk4_steps: u64,
    pub threads: usize,
    pub simd: PathTiming,
    pub scalar: PathTiming,
    /// Scalar time over SIMD time (CPU time when both are known, else wall time).
    pub speedup: f64,
    pub lanes: usize,
    pub kernel: Kernel,
}

/// Time `f` on the current rayon pool for `steps` RK4 steps of work.
pub fn time_path<T>(steps: u64, f: impl FnOnce() -> Result<T>) -> Result<(PathTiming, T)> {
    let threads = rayon::current_num_threads();
    let cpu0 = process_cpu_ns();
    let t0 = Instant::now();
    let out = f()?;
    let wall = t0.elapsed().as_secs_f64();
    let cpu = process_cpu_ns().zip(cpu0).map(|(b, a)| b.saturating_sub(a));
    Ok((
        PathTiming {
            wall_seconds: wall,
            ns_per_step_per_core: wall * 1e9 * threads as f64 / steps as f64,
            cpu_ns_per_step: cpu.map(|ns| ns as f64 / steps as f64),
        },
        out,
    ))
}

/// The report of a workload from its two timings.
pub fn workload_report(
    workload: &str,
    work: String,
    steps: u64,
    simd: PathTiming,
    scalar: PathTiming,
) -> WorkloadReport {
    let speedup = match (simd.cpu_ns_per_step, scalar.cpu_ns_per_step) {
        (Some(a), Some(b)) if a > 0.0 => b / a,
        _ => scalar.wall_seconds / simd.wall_seconds,
    };
    WorkloadReport {
        workload: workload.into(),
        work,
        rk4_steps: steps,
        threads: rayon::current_num_threads(),
        simd,
        scalar,
        speedup,
        lanes: LANES,
        kernel: Kernel::detect(),
    }
}

/// Transient and averaged periods of the regime, λ1-map and control-scan workloads.
pub const WORKLOAD_PERIODS: (usize, usize) = (100, 200);

/// The models of a workload: the benchmark model over γ ∈ [1.8, 2.4] (a regime map's row).
fn workload_models(count: usize) -> Result<Vec<Model>> {
    linspace(1.8, 2.4, count, Spacing::Fraction)
        .into_iter()
        .map(|g| Model::new(bench_params(g)))
        .collect()
}

/// The regime-map workload: `count` cells' section points (100 + 200 periods of 100 steps) on
/// the ensemble against scalar [`Trajectory`](crate::integrate::Trajectory) runs.
pub fn bench_regime(count: usize) -> Result<WorkloadReport> {
    use crate::integrate::{Rk4, Trajectory};
    let models = workload_models(count)?;
    let (tr, pe) = WORKLOAD_PERIODS;
    let steps = (count * (tr + pe) * BENCH_STEPS_PER_PERIOD) as u64;
    let x0 = vec![BENCH_X0; count];
    let (simd, _) = time_path(steps, || {
        crate::integrate::ensemble::ensemble_section_points(
            &models,
            &x0,
            Section::Eta,
            BENCH_STEPS_PER_PERIOD,
            0.0,
            tr,
            pe,
        )
    })?;
    let (scalar, _) = time_path(steps, || {
        Ok(models
            .par_iter()
            .map(|m| {
                let rk = Rk4::new(*m, Section::Eta, BENCH_STEPS_PER_PERIOD, 0.0);
                let mut t = Trajectory::new(rk, BENCH_X0);
                t.skip_periods(tr)?;
                (0..pe)
                    .map(|_| t.advance_period())
                    .collect::<Result<Vec<_>>>()
            })
            .collect::<Vec<_>>())
    })?;
    let work = format!("{count} cells, {tr} + {pe} periods of {BENCH_STEPS_PER_PERIOD} steps");
    Ok(workload_report("regime", work, steps, simd, scalar))
}

/// The λ1-map workload: Benettin's spectrum of `count` cells (100 transient + 200 averaged
/// periods) on the tangent ensemble against the scalar [`lyapunov_spectrum`]; a tangent step
/// counts as one RK4 step.
///
/// [`lyapunov_spectrum`]: crate::analysis::lyapunov::lyapunov_spectrum
pub fn bench_lyapunov_map(count: usize) -> Result<WorkloadReport> {
    use crate::analysis::lyapunov::lyapunov_spectrum;
    use crate::integrate::Rk4;
    let models = workload_models(count)?;
    let (tr, pe) = WORKLOAD_PERIODS;
    let steps = (count * (tr + pe) * BENCH_STEPS_PER_PERIOD) as u64;
    let x0 = vec![BENCH_X0; count];
    let (simd, _) = time_path(steps, || {
        crate::integrate::tangent_ensemble::ensemble_lyapunov_spectra(
            &models,
            &x0,
            Section::Eta,
            BENCH_STEPS_PER_PERIOD,
            0.0,
            tr,
            pe,
        )
    })?;
    let (scalar, _) = time_path(steps, || {
        Ok(models
            .par_iter()
            .map(|m| {
                let rk = Rk4::new(*m, Section::Eta, BENCH_STEPS_PER_PERIOD, 0.0);
                lyapunov_spectrum(rk, BENCH_X0, tr, pe)
            })
            .collect::<Vec<_>>())
    })?;
    let work =
        format!("{count} cells, {tr} + {pe} periods of {BENCH_STEPS_PER_PERIOD} steps, λ1 and λ2");
    Ok(workload_report("lyapunov-map", work, steps, simd, scalar))
}
