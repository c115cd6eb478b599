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
