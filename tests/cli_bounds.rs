//! Every command line either does the work or refuses before it starts: counts in plain or
//! scientific form, refused zeros, NaN and infinities, memory and run-time bounds, streamed
//! output, and flags that go together.

use std::process::Output;
use std::time::{Duration, Instant};

use pendulab::cli::common::IntegratorArg;
use pendulab::cli::output::csv_num;
use pendulab::cli::poincare::section_points;
use pendulab::cli::progress::Progress;
use pendulab::cli::simulate::time_history;
use pendulab::model::wrap_angle;
use pendulab::preset::Preset;
use pendulab::registry::{linspace, Spacing};

/// A refusal must come before any work: well under this.
const QUICK: Duration = Duration::from_secs(5);

fn pendulab(args: &[&str]) -> (Output, Duration) {
    let start = Instant::now();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args(args)
        .output()
        .expect("run pendulab");
    (out, start.elapsed())
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A refusal found after parsing: exit 1, one line on stderr containing every `needle`,
/// nothing on stdout, quickly.
fn refused(args: &[&str], needles: &[&str]) {
    let (out, took) = pendulab(args);
    let e = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{args:?}: {e}");
    assert_eq!(e.lines().count(), 1, "{args:?}: {e}");
    for n in needles {
        assert!(e.contains(n), "{args:?}: '{n}' not in {e}");
    }
    assert!(out.stdout.is_empty(), "{args:?}: {}", stdout(&out));
    assert!(took < QUICK, "{args:?} took {took:?}");
}

/// A clap usage error: exit 2, its first line names the flag and the cause, nothing on stdout.
fn usage(args: &[&str], flag: &str, cause: &str) {
    let (out, took) = pendulab(args);
    let e = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {e}");
    let first = e.lines().next().unwrap_or("");
    assert!(
        first.contains(flag) && first.contains(cause),
        "{args:?}: '{flag}' / '{cause}' not in {first}"
    );
    assert!(out.stdout.is_empty(), "{args:?}");
    assert!(took < QUICK, "{args:?} took {took:?}");
}

#[test]
fn counts_accept_scientific_integers() {
    // 1e3 periods of 200 steps, every 1e3 steps (2.5e3 is a whole number too)
    let (out, _) = pendulab(&[
        "simulate",
        "--periods",
        "1e3",
        "--transient",
        "0",
        "--every",
        "1e3",
        "--no-header",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(stdout(&out).lines().count(), 1 + 1000 * 200 / 1000 + 1);
    let (out, _) = pendulab(&[
        "simulate",
        "--periods",
        "1",
        "--transient",
        "0",
        "--every",
        "2.5e1",
        "--no-header",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(stdout(&out).lines().count(), 1 + 200 / 25 + 1);
}

#[test]
fn bad_counts_are_usage_errors_naming_the_flag() {
    usage(
        &["simulate", "--periods", "1.5"],
        "--periods",
        "not a whole number",
    );
    usage(&["simulate", "--periods=-3"], "--periods", "negative");
    usage(
        &["simulate", "--periods", "nan"],
        "--periods",
        "not a finite number",
    );
    usage(
        &["simulate", "--periods", "1e400"],
        "--periods",
        "not a finite number",
    );
    usage(&["simulate", "--periods", "0"], "--periods", "at least 1");
    usage(
        &["simulate", "--transient", "x"],
        "--transient",
        "not a whole number",
    );
    usage(
        &["simulate", "--steps-per-period", "0"],
        "--steps-per-period",
        "at least 1",
    );
    usage(&["simulate", "--every", "0"], "--every", "at least 1");
    usage(
        &["spectrum", "--samples-per-period", "0"],
        "--samples-per-period",
        "at least 1",
    );
    usage(
        &["orbit", "--max-points", "0"],
        "--max-points",
        "at least 1",
    );
    usage(&["orbit", "--harmonics", "0"], "--harmonics", "at least 1");
    usage(
        &["orbit", "--subharmonic", "0.5"],
        "--subharmonic",
        "not a whole number",
    );
    usage(&["orbit", "--step", "inf"], "--step", "not a finite number");
    usage(&["basins", "--grid", "0x5"], "--grid", "at least 1");
    usage(
        &["basins", "--grid", "1.5x5"],
        "--grid",
        "not a whole number",
    );
    usage(&["basins", "--check", "0"], "--check", "at least 1");
    usage(&["bench", "sweep", "--count", "0"], "--count", "at least 1");
    usage(
        &["bench", "sweep", "--threads", "0"],
        "--threads",
        "at least 1",
    );
    usage(
        &[
            "bifurcation",
            "--param",
            "gamma",
            "--from",
            "1",
            "--to",
            "2",
            "--count",
            "0",
        ],
        "--count",
        "at least 1",
    );
    usage(
        &[
            "bifurcation",
            "--param",
            "gamma",
            "--from",
            "nan",
            "--to",
            "2",
            "--count",
            "3",
        ],
        "--from",
        "not a finite number",
    );
    usage(
        &[
            "control-scan",
            "--scheme",
            "torque",
            "--param",
            "T0",
            "--from",
            "0",
            "--to",
            "inf",
        ],
        "--to",
        "not a finite number",
    );
    usage(
        &["melnikov", "--lambda-min", "nan"],
        "--lambda-min",
        "not a finite number",
    );
    usage(
        &["melnikov", "--eta", "1:2:2.5"],
        "--eta",
        "not a whole number",
    );
    usage(
        &["stability", "--chart", "rho:0:3:1.5,a:-1:0.9:10"],
        "--chart",
        "not a whole number",
    );
    usage(
        &["regime", "--x", "gamma:1:2:-1", "--y", "d:0:0.5:4"],
        "--x",
        "negative",
    );
    usage(
        &["simulate", "--max-memory", "lots"],
        "--max-memory",
        "not a size",
    );
}

#[test]
fn memory_bounds_fire_before_any_allocation() {
    refused(
        &["spectrum", "--periods", "1e8"],
        &[
            "spectrum: --periods 1e8 would keep",
            "samples",
            "memory limit",
            "--max-memory",
        ],
    );
    refused(
        &["simulate", "--periods", "1e7", "--json"],
        &[
            "simulate: --periods 1e7 would keep 2e9 samples",
            "raise --every",
        ],
    );
    refused(
        &[
            "simulate",
            "--periods",
            "100",
            "--json",
            "--max-memory",
            "1M",
        ],
        &["--periods 100 would keep", "memory limit 1.0 MB"],
    );
    refused(
        &["stability", "--chart", "rho:0:3:100000,a:-1:0.9:100000"],
        &["stability: --chart", "1e10 chart cells"],
    );
    refused(
        &[
            "bifurcation",
            "--param",
            "gamma",
            "--from",
            "1",
            "--to",
            "2",
            "--count",
            "10000000",
        ],
        &[
            "bifurcation: --count 1e7",
            "section points",
            "lower --count",
        ],
    );
    refused(
        &["orbit", "--harmonics", "10000", "--max-memory", "4G"],
        &["orbit: --harmonics 10000 would keep", "memory limit 4.0 GB"],
    );
    refused(
        &["orbit", "--subharmonic", "1000", "--max-memory", "4G"],
        &[
            "orbit: --subharmonic 1000 (harmonics 12·q = 12000)",
            "memory limit",
        ],
    );
    refused(
        &["basins", "--grid", "5000x5000", "--max-memory", "1G"],
        &["basins: --grid 5000x5000 would keep 2.5e7 cells"],
    );
}

#[test]
fn melnikov_grids_are_bounded_by_their_largest_eta() {
    for eta in ["1e8:1e9:3", "1e15:1e16:3"] {
        refused(
            &["melnikov", "--set", "d=0", "--eta", eta],
            &["melnikov: --eta", "orbit samples", "lower the largest η"],
        );
    }
}

#[test]
fn absurd_run_times_are_refused_with_the_estimate() {
    refused(
        &["simulate", "--periods", "1e12"],
        &["simulate: --periods 1e12", "RK4 steps (about", "days"],
    );
    refused(
        &["poincare", "--periods", "1e12"],
        &["poincare: --periods 1e12", "RK4 steps"],
    );
    refused(
        &[
            "bifurcation",
            "--periods",
            "1e12",
            "--param",
            "gamma",
            "--from",
            "1",
            "--to",
            "2",
            "--count",
            "10",
        ],
        &["bifurcation: --count 10 × --periods 1e12", "RK4 steps"],
    );
    refused(
        &[
            "regime",
            "--periods",
            "1e12",
            "--x",
            "gamma:1.8:2.4:6",
            "--y",
            "d:0:0.5:4",
        ],
        &[
            "regime: --x gamma:1.8:2.4:6 --y d:0:0.5:4 with --periods 1e12",
            "RK4 steps",
        ],
    );
    refused(
        &[
            "control-scan",
            "--scheme",
            "torque",
            "--param",
            "T0",
            "--from",
            "0",
            "--to",
            "1",
            "--count",
            "1e9",
        ],
        &["control-scan: --count 1e9", "RK4 steps"],
    );
    refused(
        &["orbit", "--transient", "1e12"],
        &["orbit: --transient 1e12 (the simulated guess)", "RK4 steps"],
    );
    refused(
        &["bench", "sweep", "--count", "1e4", "--repeat", "1e9"],
        &["bench sweep: --count 10000 with --repeat 1e9", "RK4 steps"],
    );
}

#[test]
fn scan_ranges_are_checked() {
    refused(
        &[
            "control-scan",
            "--scheme",
            "torque",
            "--param",
            "T0",
            "--from",
            "1",
            "--to",
            "1",
        ],
        &["--from 1 --to 1: the range is empty", "--count 1"],
    );
    refused(
        &[
            "control-scan",
            "--scheme",
            "torque",
            "--param",
            "T0",
            "--from",
            "-1e308",
            "--to",
            "1e308",
        ],
        &["width of the range is not a finite number"],
    );
    refused(
        &[
            "bifurcation",
            "--param",
            "gamma",
            "--from",
            "-1e308",
            "--to",
            "1e308",
            "--count",
            "3",
        ],
        &["width of the range is not a finite number"],
    );
    // a wide range whose width is finite: no value the user never typed (inf) appears
    let (out, _) = pendulab(&[
        "control-scan",
        "--scheme",
        "torque",
        "--param",
        "T0",
        "--from",
        "0",
        "--to",
        "1e308",
        "--count",
        "3",
        "--periods",
        "2",
        "--transient",
        "0",
    ]);
    let (o, e) = (stdout(&out), stderr(&out));
    assert!(!o.contains("inf") && !e.contains("inf"), "{o}{e}");
    for spacing in [Spacing::Fraction, Spacing::Numpy] {
        for (a, b) in [(0.0, 1e308), (-1e308, 1e308), (1e308, -1e308)] {
            let v = linspace(a, b, 3, spacing);
            assert!(v.iter().all(|x| x.is_finite()), "{a} {b}: {v:?}");
            assert_eq!((v[0], v[2]), (a, b));
        }
    }
    // a count of 1 with equal ends is one value
    let (out, _) = pendulab(&[
        "control-scan",
        "--scheme",
        "torque",
        "--param",
        "T0",
        "--from",
        "0.5",
        "--to",
        "0.5",
        "--count",
        "1",
        "--periods",
        "2",
        "--transient",
        "0",
        "--no-header",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(stdout(&out).lines().count(), 2);
}

#[test]
fn a_flag_wins_over_a_set_of_the_same_setting() {
    let base = [
        "simulate",
        "--periods",
        "1",
        "--transient",
        "0",
        "--every",
        "50",
        "--no-header",
    ];
    let (plain, _) = pendulab(&[&base[..], &["--steps-per-period", "100"]].concat());
    let (both, _) = pendulab(
        &[
            &base[..],
            &["--set", "steps_per_period=3", "--steps-per-period", "100"],
            &["--set", "periods=0", "--set", "transient=x"],
        ]
        .concat(),
    );
    assert!(both.status.success(), "{}", stderr(&both));
    assert_eq!(stdout(&plain), stdout(&both));
    assert_eq!(stdout(&both).lines().count(), 1 + 100 / 50 + 1);
    // without the flag the --set applies (and is checked)
    let (out, _) = pendulab(&[&base[..], &["--set", "steps_per_period=3"]].concat());
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
}

#[test]
fn the_scan_scheme_is_the_scheme_of_set_control() {
    let (out, _) = pendulab(&[
        "control-scan",
        "--scheme",
        "delayed",
        "--set",
        "control.tau_d=3",
        "--param",
        "K",
        "--from",
        "0.3",
        "--to",
        "0.3",
        "--count",
        "1",
        "--periods",
        "3",
        "--transient",
        "2",
        "--no-header",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stdout(&out).starts_with("K,classification"),
        "{}",
        stdout(&out)
    );
    let (out, _) = pendulab(&[
        "control-scan",
        "--scheme",
        "delayed",
        "--control",
        "torque",
        "--param",
        "K",
        "--from",
        "0",
        "--to",
        "1",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("--control torque and --scheme delayed"));
}

/// The streamed CSV of `simulate` and `poincare` equals the rows of the collected history.
#[test]
fn streamed_output_equals_the_collected_rows() {
    let mut p = Preset::load("chaos").expect("preset");
    p.run.periods = 3;
    p.run.transient = 2;
    let quiet = Progress::new(0, "", true);
    for (integrator, name) in [(IntegratorArg::Rk4, "rk4"), (IntegratorArg::Dopri, "dopri")] {
        let rows = time_history(&p, integrator, 7, &quiet).expect("history");
        let mut want = String::from("tau,beta,v\n");
        for r in rows {
            want += &format!("{},{},{}\n", csv_num(r[0]), csv_num(r[1]), csv_num(r[2]));
        }
        let (out, _) = pendulab(&[
            "simulate",
            "--periods",
            "3",
            "--transient",
            "2",
            "--every",
            "7",
            "--integrator",
            name,
            "--no-header",
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        assert_eq!(stdout(&out), want, "{name}");
    }
    p.run.periods = 40;
    let pts = section_points(&p, IntegratorArg::Rk4).expect("section");
    let period = p.rk4().expect("rk4").period;
    let mut want = String::from("k,tau,beta,v\n");
    for (k, x) in pts.iter().enumerate() {
        let tau = p.run.tau0 + (p.run.transient + k + 1) as f64 * period;
        want += &format!(
            "{k},{},{},{}\n",
            csv_num(tau),
            csv_num(wrap_angle(x[0])),
            csv_num(x[1])
        );
    }
    let (out, _) = pendulab(&[
        "poincare",
        "--periods",
        "40",
        "--transient",
        "2",
        "--no-header",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(stdout(&out), want);
}
