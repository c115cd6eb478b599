//! What a command line may cost, checked from its flags before anything is allocated or
//! integrated: the bytes a command keeps (samples, section points, grid cells, matrices) against
//! a memory limit, and its RK4 steps against a bound on absurd run times.
//!
//! The memory limit is half the physical memory (`MemTotal` of /proc/meminfo, or the page count
//! of `sysconf`), or what the global `--max-memory SIZE` flag says. A refusal names the command,
//! the flag and its value, the estimate, the limit and what to change:
//! "simulate: --periods 1e7 would keep 2e9 samples (180 GB), more than the memory limit 12 GB;
//! lower --periods or raise --every, or raise --max-memory".
//!
//! The time limit is what [`MAX_STEPS`] RK4 steps take, or the global `--max-time DURATION`
//! when that is shorter: a command whose estimated run time exceeds it is refused with the
//! estimate ("regime: --x gamma:0:2:1000 would take 4e11 RK4 steps (about 2.2 h on 2 cores),
//! more than --max-time 10 min; …"). The estimates count [`SECONDS_PER_STEP`] a step, a
//! generous figure (the scalar stepper runs at about half of it), so a run accepted under a
//! limit finishes within it.

use std::sync::OnceLock;

use crate::analytic::chart::{Axis, ChartCell};
use crate::error::{Error, Result};

/// The share of physical memory a command may keep by default.
pub const DEFAULT_MEMORY_SHARE: f64 = 0.5;

/// The limit when the physical memory cannot be read (4 GiB).
pub const FALLBACK_MEMORY: u64 = 4 << 30;

/// Runs of more RK4 steps than this are refused (weeks of computing on the scalar stepper).
pub const MAX_STEPS: f64 = 1e13;

/// What one scalar RK4 step of the pendulum (the drive and sin/cos of β at each stage) costs on
/// one core, in seconds, with or without a control law: a generous figure (about 230 ns measured
/// without control, 420 ns with the constant torque, on a shared x86-64-v3 core).
pub const SECONDS_PER_STEP: f64 = 500e-9;

/// What one RK4 step of one lane of the SIMD ensemble costs on one core (about 25 ns measured).
pub const SECONDS_PER_LANE_STEP: f64 = 50e-9;

/// What classifying one stability-chart cell (its equilibria and their stability) costs on one
/// core: a generous figure (about 0.3 ms measured on a shared core).
pub const SECONDS_PER_CHART_CELL: f64 = 1e-3;

/// Bytes of one recorded sample (τ, β, v) as three f64.
pub const SAMPLE_BYTES: f64 = 24.0;

/// Bytes of one section point (β, v).
pub const POINT_BYTES: f64 = 16.0;

/// Bytes a number costs in a JSON document held in memory before it is printed (the value, its
/// slot in an array and its text).
pub const JSON_NUMBER_BYTES: f64 = 56.0;

/// Bytes of one CSV row held in memory before it is written.
pub const CSV_ROW_BYTES: f64 = 96.0;

/// A command's resource limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// Bytes a command may keep.
    pub memory: u64,
    /// Cores the time estimates divide by.
    pub cores: usize,
}

static LIMIT: OnceLock<u64> = OnceLock::new();
static TIME_LIMIT: OnceLock<f64> = OnceLock::new();

/// Set the memory limit of this process (the `--max-memory` flag); `None` keeps the default.
/// Only the first call has an effect.
pub fn set_max_memory(bytes: Option<u64>) {
    if let Some(b) = bytes {
        // a second call keeps the first limit: one command line, one limit
        let _ = LIMIT.set(b);
    }
}

/// Set the time limit of this process in seconds (the `--max-time` flag); `None` keeps the
/// default. Only the first call has an effect.
pub fn set_max_time(seconds: Option<f64>) {
    if let Some(s) = seconds {
        let _ = TIME_LIMIT.set(s);
    }
}

impl Budget {
    /// The budget of this process: `--max-memory` if given, otherwise
    /// [`DEFAULT_MEMORY_SHARE`] of the physical memory.
    pub fn current() -> Budget {
        let memory = LIMIT.get().copied().unwrap_or_else(|| {
            physical_memory().map_or(FALLBACK_MEMORY, |m| {
                (m as f64 * DEFAULT_MEMORY_SHARE) as u64
            })
        });
        Budget {
            memory,
            cores: rayon::current_num_threads().max(1),
        }
    }

    /// Refuse keeping `count` `noun` of `bytes_each` bytes when that exceeds the memory limit.
    /// `cause` is the flag and value that set the count ("--periods 1e7"), `remedy` what lowers
    /// it ("lower --periods or raise --every").
    pub fn keep(
        &self,
        command: &str,
        cause: &str,
        count: f64,
        noun: &str,
        bytes_each: f64,
        remedy: &str,
    ) -> Result<()> {
        let bytes = count * bytes_each;
        if bytes <= self.memory as f64 {
            return Ok(());
        }
        Err(Error::Input(format!(
            "{command}: {cause} would keep {} {noun} ({}), more than the memory limit {}; \
             {remedy}, or raise --max-memory",
            short(count),
            size_text(bytes),
            size_text(self.memory as f64)
        )))
    }

    /// This budget for work done on one thread (the time estimates divide by one core).
    pub fn serial(self) -> Budget {
        Budget { cores: 1, ..self }
    }

    /// Seconds `steps` scalar RK4 steps take on this budget's cores (a rough estimate).
    pub fn seconds(&self, steps: f64) -> f64 {
        steps * SECONDS_PER_STEP / self.cores as f64
    }

    /// Refuse a run of more than [`MAX_STEPS`] scalar RK4 steps (or longer than `--max-time`),
    /// with the time it would take.
    pub fn steps(&self, command: &str, cause: &str, steps: f64, remedy: &str) -> Result<()> {
        self.timed_steps(command, cause, steps, SECONDS_PER_STEP, remedy)
    }

    /// [`Self::steps`] for `steps` lane steps of SIMD ensembles whose lanes are filled.
    pub fn lane_steps(&self, command: &str, cause: &str, steps: f64, remedy: &str) -> Result<()> {
        self.timed_steps(command, cause, steps, SECONDS_PER_LANE_STEP, remedy)
    }

    /// [`Self::steps`] for `steps` steps each taken by a whole ensemble of which only one or
    /// two lanes are in use (a sweep that follows its attractor from value to value).
    pub fn ensemble_steps(
        &self,
        command: &str,
        cause: &str,
        steps: f64,
        remedy: &str,
    ) -> Result<()> {
        let lanes = crate::integrate::ensemble::LANES as f64;
        self.timed_steps(command, cause, steps, lanes * SECONDS_PER_LANE_STEP, remedy)
    }

    /// [`Self::work`] for `steps` RK4 steps of `seconds_per_step` each on one core.
    fn timed_steps(
        &self,
        command: &str,
        cause: &str,
        steps: f64,
        seconds_per_step: f64,
        remedy: &str,
    ) -> Result<()> {
        let what = format!("{} RK4 steps", short(steps));
        let seconds = steps * seconds_per_step / self.cores as f64;
        self.work(command, cause, &what, seconds, remedy)
    }

    /// Refuse work (`what`, e.g. "2e14 RK4 steps") estimated at `seconds` on this budget's cores
    /// when that is longer than [`MAX_STEPS`] scalar RK4 steps would take on them, or than
    /// `--max-time`.
    pub fn work(
        &self,
        command: &str,
        cause: &str,
        what: &str,
        seconds: f64,
        remedy: &str,
    ) -> Result<()> {
        let max = self.seconds(MAX_STEPS);
        let limit = TIME_LIMIT.get().copied().filter(|&l| l < max);
        if seconds <= limit.unwrap_or(max) {
            return Ok(());
        }
        let (bound, raise) = match limit {
            Some(l) => (
                format!("--max-time {}", duration_text(l)),
                ", or raise --max-time",
            ),
            None => (
                format!(
                    "the {} {} RK4 steps take",
                    duration_text(max),
                    short(MAX_STEPS)
                ),
                "",
            ),
        };
        Err(Error::Input(format!(
            "{command}: {cause} would take {what} (about {} on {}), more than \
             {bound}; {remedy}{raise}",
            duration_text(seconds),
            if self.cores == 1 {
                "1 core".to_string()
            } else {
                format!("{} cores", self.cores)
            },
        )))
    }
}

/// Refuse ensembles (one per core, each with its drive table of one period) whose tables exceed
/// the memory limit: `cause` is the flag that set the steps per period.
pub fn check_ensembles(command: &str, steps_per_period: usize) -> Result<()> {
    let budget = Budget::current();
    budget.keep(
        command,
        &format!("steps_per_period {}", short(steps_per_period as f64)),
        (budget.cores * steps_per_period) as f64,
        "drive-table steps",
        crate::integrate::ensemble::DRIVE_TABLE_BYTES_PER_STEP as f64,
        "lower --steps-per-period",
    )
}

/// Refuse a stability chart `X:A:B:N,Y:A:B:M` whose N·M cells (and their CSV rows) exceed the
/// memory limit or whose classification would take longer than the time limit. A spec that does not parse is left to the chart's own parser and its message.
pub fn check_chart(spec: &str) -> Result<()> {
    let Some((x, y)) = spec.split_once(',') else {
        return Ok(());
    };
    let (Ok(x), Ok(y)) = (Axis::parse(x), Axis::parse(y)) else {
        return Ok(());
    };
    let cells = x.n as f64 * y.n as f64;
    let budget = Budget::current();
    let cause = format!("--chart {spec}");
    budget.keep(
        "stability",
        &cause,
        cells,
        "chart cells",
        std::mem::size_of::<ChartCell>() as f64 + CSV_ROW_BYTES,
        "lower the counts N of --chart",
    )?;
    budget.work(
        "stability",
        &cause,
        &format!("{} chart cells", short(cells)),
        cells * SECONDS_PER_CHART_CELL / budget.cores as f64,
        "lower the counts N of --chart",
    )
}

/// Physical memory in bytes: /proc/meminfo's MemTotal, else the page count of `sysconf`.
pub fn physical_memory() -> Option<u64> {
    let from_proc = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| {
        t.lines()
            .find_map(|l| l.strip_prefix("MemTotal:"))
            .and_then(|rest| {
                rest.trim()
                    .trim_end_matches("kB")
                    .trim()
                    .parse::<u64>()
                    .ok()
            })
            .map(|kb| kb * 1024)
    });
    from_proc.or_else(sysconf_memory)
}

#[cfg(unix)]
fn sysconf_memory() -> Option<u64> {
    // SAFETY: sysconf only reads system configuration values.
    let (pages, size) = unsafe {
        (
            libc::sysconf(libc::_SC_PHYS_PAGES),
            libc::sysconf(libc::_SC_PAGESIZE),
        )
    };
    (pages > 0 && size > 0).then(|| pages as u64 * size as u64)
}

#[cfg(not(unix))]
fn sysconf_memory() -> Option<u64> {
    None
}

/// The clap value parser of `--max-memory`: bytes (`1000000`) or a number with a binary unit
/// K, M, G or T (`512M`, `8G`, `1.5T`; a trailing B or iB is allowed: `8GB`, `8GiB`).
pub fn parse_size(text: &str) -> std::result::Result<u64, String> {
    let t = text.trim();
    let upper = t.to_ascii_uppercase();
    let body = upper
        .strip_suffix("IB")
        .or_else(|| upper.strip_suffix('B'))
        .unwrap_or(&upper);
    let (digits, unit) = match body.chars().last() {
        Some('K') => (&body[..body.len() - 1], 1u64 << 10),
        Some('M') => (&body[..body.len() - 1], 1 << 20),
        Some('G') => (&body[..body.len() - 1], 1 << 30),
        Some('T') => (&body[..body.len() - 1], 1 << 40),
        _ => (body, 1),
    };
    let x: f64 = digits
        .trim()
        .parse()
        .map_err(|_| format!("'{t}' is not a size (e.g. 512M, 8G, 1.5T or a number of bytes)"))?;
    let bytes = x * unit as f64;
    if !(bytes.is_finite() && bytes >= 1.0) {
        return Err(format!("'{t}' must be a size of at least one byte"));
    }
    if bytes > u64::MAX as f64 {
        return Err(format!("'{t}' is too large"));
    }
    Ok(bytes as u64)
}

/// The clap value parser of `--max-time`: seconds (`90`, `0.5`) or a number with a unit s, m
/// (or min), h or d (`90s`, `20m`, `2h`, `1d`).
pub fn parse_duration(text: &str) -> std::result::Result<f64, String> {
    let t = text.trim();
    let split = t
        .find(|c: char| c.is_ascii_alphabetic() && c != 'e' && c != 'E')
        .unwrap_or(t.len());
    let (digits, unit) = t.split_at(split);
    let scale = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "s" => 1.0,
        "m" | "min" => 60.0,
        "h" => 3600.0,
        "d" => 86_400.0,
        _ => {
            return Err(format!(
                "'{t}' is not a duration (e.g. 90s, 20m, 2h, 1d or seconds)"
            ))
        }
    };
    let x: f64 = digits
        .trim()
        .parse()
        .map_err(|_| format!("'{t}' is not a duration (e.g. 90s, 20m, 2h, 1d or seconds)"))?;
    let seconds = x * scale;
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(format!("'{t}' must be a positive, finite duration"));
    }
    Ok(seconds)
}

/// A count in the short form a user types: `400`, `1e7`, `2.5e9`.
pub fn short(x: f64) -> String {
    if x.abs() < 1e5 && x.fract() == 0.0 {
        format!("{x}")
    } else {
        let s = format!("{x:.2e}");
        // 2.50e9 → 2.5e9, 1.00e7 → 1e7
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = m.trim_end_matches('0').trim_end_matches('.');
        format!("{m}e{e}")
    }
}

/// Bytes as `512 B`, `3.2 MB`, `48 GB` (binary multiples).
pub fn size_text(bytes: f64) -> String {
    const UNITS: [&str; 6] = ["B", "KB", "MB", "GB", "TB", "PB"];
    let mut x = bytes;
    let mut u = 0;
    while x >= 1024.0 && u + 1 < UNITS.len() {
        x /= 1024.0;
        u += 1;
    }
    if x >= 10.0 || u == 0 {
        format!("{x:.0} {}", UNITS[u])
    } else {
        format!("{x:.1} {}", UNITS[u])
    }
}

/// Seconds as `40 s`, `12 min`, `3.5 h`, `46 days`.
pub fn duration_text(seconds: f64) -> String {
    if seconds < 120.0 {
        format!("{seconds:.0} s")
    } else if seconds < 7200.0 {
        format!("{:.0} min", seconds / 60.0)
    } else if seconds < 172_800.0 {
        format!("{:.1} h", seconds / 3600.0)
    } else {
        format!("{} days", short((seconds / 86_400.0).round()))
    }
}

/// The cores the atlas's per-entry estimates were measured on ([`check_atlas`]).
pub const ATLAS_REFERENCE_CORES: f64 = 2.0;

/// Refuse an atlas run (`cause`: "the whole atlas" or its `--only`) whose entries, estimated
/// at `seconds` each on [`ATLAS_REFERENCE_CORES`] cores, would take longer than `--max-time`;
/// the estimate on this machine's cores (fewer cores take longer; more are not counted on,
/// since not every entry's work spreads over them). Each entry's command still checks its own
/// memory and steps when it starts.
pub fn check_atlas(cause: &str, seconds: &[f64]) -> Result<f64> {
    let budget = Budget::current();
    let cores = (budget.cores as f64).min(ATLAS_REFERENCE_CORES);
    let total = seconds.iter().sum::<f64>() * ATLAS_REFERENCE_CORES / cores;
    let budget = Budget {
        cores: cores as usize,
        ..budget
    };
    budget.work(
        "atlas",
        cause,
        &format!("{} commands", seconds.len()),
        total,
        "run fewer entries with --only",
    )?;
    Ok(total)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_binary_units() {
        assert_eq!(parse_size("512M"), Ok(512 << 20));
        assert_eq!(parse_size("8G"), Ok(8 << 30));
        assert_eq!(parse_size("8GiB"), Ok(8 << 30));
        assert_eq!(parse_size("1.5T"), Ok(3 << 39));
        assert_eq!(parse_size("1000"), Ok(1000));
        assert!(parse_size("0").is_err());
        assert!(parse_size("nanG").is_err());
        assert!(parse_size("-1G").is_err());
        assert!(parse_size("lots").is_err());
    }

    #[test]
    fn durations_parse_with_units() {
        assert_eq!(parse_duration("90"), Ok(90.0));
        assert_eq!(parse_duration("90s"), Ok(90.0));
        assert_eq!(parse_duration("20m"), Ok(1200.0));
        assert_eq!(parse_duration("20min"), Ok(1200.0));
        assert_eq!(parse_duration("1.5h"), Ok(5400.0));
        assert_eq!(parse_duration("1d"), Ok(86_400.0));
        assert_eq!(parse_duration("1e2s"), Ok(100.0));
        for bad in ["0", "-1s", "nan", "inf", "5 years", "", "h"] {
            assert!(parse_duration(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn short_forms() {
        assert_eq!(short(400.0), "400");
        assert_eq!(short(1e7), "1e7");
        assert_eq!(short(2.5e9), "2.5e9");
        assert_eq!(size_text(48.0 * (1u64 << 30) as f64), "48 GB");
        assert_eq!(size_text(1.5 * (1u64 << 20) as f64), "1.5 MB");
    }

    #[test]
    fn refusals_name_the_cause_and_the_limit() {
        let b = Budget {
            memory: 1 << 30,
            cores: 2,
        };
        assert!(b
            .keep("simulate", "--periods 10", 10.0, "samples", 24.0, "x")
            .is_ok());
        let e = b
            .keep(
                "simulate",
                "--periods 1e7",
                2e9,
                "samples",
                24.0,
                "lower --periods",
            )
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--periods 1e7 would keep 2e9 samples (45 GB)"),
            "{e}"
        );
        assert!(e.contains("memory limit 1.0 GB"), "{e}");
        assert!(b
            .steps("simulate", "--periods 1e12", 2e14, "lower --periods")
            .is_err());
        assert!(b
            .steps("simulate", "--periods 1e3", 2e5, "lower --periods")
            .is_ok());
    }
}
