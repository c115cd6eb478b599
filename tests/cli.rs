//! The command line as a user meets it: help with examples, JSON output, clear errors.

use std::process::Command;

fn pendulab(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args(args)
        .output()
        .expect("run pendulab")
}

#[test]
fn every_subcommand_has_help_with_an_example() {
    for sub in ["presets", "simulate", "poincare", "spectrum", "lyapunov"] {
        let out = pendulab(&[sub, "--help"]);
        assert!(out.status.success(), "{sub} --help failed");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains("Example"),
            "{sub} --help has no example:\n{text}"
        );
        assert!(text.contains("pendulab"), "{sub}");
    }
}

#[test]
fn lyapunov_json_is_one_object_with_the_documented_fields() {
    let out = pendulab(&[
        "lyapunov",
        "--preset",
        "period-doubling",
        "--periods",
        "600",
        "--transient",
        "300",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.trim().lines().count(), 1);
    let v: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
    for key in [
        "exponents",
        "sum",
        "expected_sum",
        "error",
        "kaplan_yorke_flow",
        "kaplan_yorke_map",
        "classification",
        "period",
        "periods_integrated",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert_eq!(v["periods_integrated"], 600);
    assert_eq!(v["expected_sum"], -0.2);
    let sum = v["sum"].as_f64().unwrap();
    assert!((sum + 0.2).abs() < 1e-5);
    assert_eq!(v["classification"], "period-8");
    assert_eq!(v["period"], 8);
}

#[test]
fn csv_outputs_have_their_headers_and_rows() {
    let out = pendulab(&[
        "poincare",
        "--periods",
        "5",
        "--transient",
        "10",
        "--no-header",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "k,tau,beta,v");
    assert_eq!(lines.len(), 6);
    let out = pendulab(&[
        "spectrum",
        "--periods",
        "64",
        "--transient",
        "10",
        "--no-header",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("frequency_over_eta,power_db\n"));
    let out = pendulab(&[
        "simulate",
        "--periods",
        "1",
        "--transient",
        "0",
        "--every",
        "50",
        "--no-header",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().count(), 1 + 200 / 50 + 1);
}

#[test]
fn dopri_and_rk4_sections_agree_on_a_periodic_preset() {
    let get = |integrator: &str| -> Vec<f64> {
        let out = pendulab(&[
            "poincare",
            "--preset",
            "period-one",
            "--periods",
            "3",
            "--transient",
            "50",
            "--integrator",
            integrator,
            "--no-header",
        ]);
        assert!(out.status.success());
        String::from_utf8(out.stdout)
            .unwrap()
            .lines()
            .skip(1)
            .flat_map(|l| {
                l.split(',')
                    .skip(2)
                    .map(|x| x.parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let (a, b) = (get("rk4"), get("dopri"));
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-7, "rk4 {x} vs dopri {y}");
    }
}

#[test]
fn bad_input_exits_with_a_message() {
    let out = pendulab(&["lyapunov", "--set", "d=1.5"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("d must be in [0, 1), got 1.5"), "{err}");
    // four RK4 steps per period at gamma = 1e6 are now refused before the run by the step
    // rule (docs/model.md §3, "Step size"); a run that leaves RK4's range on the way — an
    // undamped constant torque spinning the pendulum up until |v| h > 1 — stops with where it
    // left it and the steps per period that speed needs (docs/model.md §3, "Speed")
    let out = pendulab(&["lyapunov", "--set", "gamma=1e6", "--steps-per-period", "4"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("RK4 needs steps_per_period ≥"), "{err}");
    let out = pendulab(&[
        "lyapunov",
        "--control",
        "torque",
        "--set",
        "c=0",
        "--set",
        "control.T0=1e4",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("left the range where RK4 is accurate at tau"),
        "{err}"
    );
    assert!(err.contains("steps_per_period ≥"), "{err}");
}

#[test]
fn usage_errors_exit_2_and_bad_values_exit_1_with_one_line() {
    // clap rejects an unknown option
    let out = pendulab(&["lyapunov", "--no-such-flag"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--no-such-flag"), "{err}");
    // our own check of options that do not go together
    let out = pendulab(&["stability", "--png", "chart.png"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with("pendulab: ") && err.contains("--chart"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    // a value out of range: one line naming the field
    let out = pendulab(&["lyapunov", "--set", "gamma=-1"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err, "pendulab: gamma must be >= 0, got -1\n");
    // a file that cannot be created: the path, the flag and the reason, found before the run
    let out = pendulab(&[
        "simulate",
        "--periods",
        "1",
        "--out",
        "/nonexistent-dir/x.csv",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        err,
        "pendulab: cannot create /nonexistent-dir/x.csv (--out): the directory \
         /nonexistent-dir does not exist\n"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}
