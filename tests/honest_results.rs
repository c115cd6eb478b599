//! Every result that cannot be computed says so: an error (exit 1, one line naming the
//! parameter or flag and the cause), or in JSON `null` with a `KEY_reason` — never a
//! classification, a Kaplan–Yorke dimension or an error bar derived from missing or
//! meaningless numbers (docs/model.md §3 "Step size", §4 "Classification").

use std::process::{Command, Output};

use pendulab::integrate::{check_step, fastest_rate, Section, MAX_STEP_RATE};
use pendulab::preset::{bundled_presets, Preset};

fn pendulab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args(args)
        .output()
        .expect("run pendulab")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The one-line error of a refused command line (exit 1).
fn refused(args: &[&str]) -> String {
    let out = pendulab(args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
    assert!(out.stdout.is_empty(), "{args:?} printed a result");
    assert_eq!(err.matches('\n').count(), 1, "{args:?}: {err}");
    err
}

/// The JSON a successful command prints, checked: every null (or array holding one) has a
/// `KEY_reason` string beside it.
fn json_of(args: &[&str]) -> serde_json::Value {
    let out = pendulab(args);
    assert!(out.status.success(), "{args:?}: {}", stderr(&out));
    let v: serde_json::Value =
        serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{args:?}: {e}"));
    let unexplained = unexplained_nulls(&v, "");
    assert!(
        unexplained.is_empty(),
        "{args:?}: nulls without a reason at {unexplained:?}"
    );
    v
}

fn holds_null(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Null => true,
        serde_json::Value::Array(a) => a.iter().any(holds_null),
        _ => false,
    }
}

fn unexplained_nulls(v: &serde_json::Value, path: &str) -> Vec<String> {
    let mut out = Vec::new();
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let at = format!("{path}.{k}");
                if holds_null(x) {
                    if !m.get(&format!("{k}_reason")).is_some_and(|r| r.is_string()) {
                        out.push(at);
                    }
                } else {
                    out.extend(unexplained_nulls(x, &at));
                }
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                out.extend(unexplained_nulls(x, &format!("{path}[{i}]")));
            }
        }
        _ => {}
    }
    out
}

/// The steps per period a refusal names ("RK4 needs steps_per_period ≥ 6300 (got 200)").
fn named_steps(err: &str) -> usize {
    let tail = err.split("steps_per_period ≥ ").nth(1).expect(err);
    let n: String = tail.chars().take_while(char::is_ascii_digit).collect();
    n.parse().expect(err)
}

#[test]
fn a_step_too_coarse_for_the_fastest_time_scale_is_refused() {
    for (set, name, scale) in [
        ("gamma=1e6", "gamma = 1e6", "1.0e-3"),
        ("rho=1e3", "rho = 1000", "9.3e-4"),
        ("j22=1e6", "a = (j22 − j33)/j11 = 1e6", "1.7e-3"),
    ] {
        let err = refused(&["lyapunov", "--set", set, "--json"]);
        assert!(err.contains(name), "{set}: {err}");
        assert!(
            err.contains(&format!("makes the fastest time scale {scale}")),
            "{set}: {err}"
        );
        assert!(err.contains("(got 200)"), "{set}: {err}");
        assert!(err.contains("--integrator dopri"), "{set}: {err}");
    }
    // η is a rate too: a period so short that the step changes nothing
    let err = refused(&["lyapunov", "--set", "eta=1e300", "--json"]);
    assert!(err.contains("eta") && err.contains("round-off"), "{err}");
    // the same rule for each value of a sweep
    let err = refused(&[
        "bifurcation",
        "--param",
        "gamma",
        "--from",
        "1.8",
        "--to",
        "1e6",
        "--count",
        "3",
    ]);
    assert!(err.contains("steps_per_period ≥"), "{err}");
}

#[test]
fn the_step_rule_accepts_the_steps_it_names_and_the_sum_rule_holds() {
    let err = refused(&["lyapunov", "--set", "gamma=1e6"]);
    let n = named_steps(&err);
    assert_eq!(n, 6300, "{err}");
    let run = |steps: usize| {
        let v = json_of(&[
            "lyapunov",
            "--set",
            "gamma=1e6",
            "--steps-per-period",
            &steps.to_string(),
            "--transient",
            "20",
            "--periods",
            "100",
            "--no-two-trajectory",
            "--json",
        ]);
        let sum = v["sum"].as_f64().expect("a finite sum");
        let l1 = v["exponents"][0].as_f64().expect("a finite λ1");
        (sum, l1)
    };
    // accepted at the named count: finite exponents, the sum near −c
    let (sum, _) = run(n);
    assert!((sum + 0.2).abs() < 0.2, "sum {sum} at {n} steps");
    // ten times finer (h r = 0.05) the RK4 error of λ1 + λ2 = −c, ∝ r (h r)⁵, is below 1e-6
    let (fine, l1) = run(10 * n);
    assert!((fine + 0.2).abs() < 1e-6, "sum {fine} at {} steps", 10 * n);
    assert!((fine + 0.2).abs() < (sum + 0.2).abs());
    assert!(l1 > 0.0, "λ1 = {l1}");
}

#[test]
fn the_step_rule_is_a_pure_function_of_the_parameters() {
    // every bundled preset passes at its own steps per period
    for p in bundled_presets().unwrap() {
        p.check_step().unwrap_or_else(|e| panic!("{}: {e}", p.name));
    }
    let mut p = Preset::bundled("chaos").unwrap();
    let model = p.model().unwrap();
    let (rate, what) = fastest_rate(&model);
    // the chaos preset: the drive η = 2 is faster than √(1 + γ + ρ²(1 + d)² a)
    assert_eq!(rate, 2.0, "{what}");
    assert_eq!(what, "eta = 2");
    // the boundary: h r = 0.5 exactly passes, one step fewer does not
    p.params.gamma = 1e6;
    let model = p.model().unwrap();
    let (rate, _) = fastest_rate(&model);
    let period = std::f64::consts::PI;
    let n = (period * rate / MAX_STEP_RATE).ceil() as usize;
    assert!(check_step(&model, Section::Eta, n).is_ok());
    assert!(check_step(&model, Section::Eta, n - 1).is_err());
    // damping is a rate: c = 1e4 needs h c ≤ 0.5
    let mut q = Preset::bundled("chaos").unwrap();
    q.params.c = 1e4;
    let e = check_step(&q.model().unwrap(), Section::Eta, 200).unwrap_err();
    assert!(e.to_string().starts_with("c = 10000 makes"), "{e}");
    // the adaptive integrator is exempt: the same parameters run with dopri
    let out = pendulab(&[
        "lyapunov",
        "--set",
        "gamma=1e3",
        "--steps-per-period",
        "8",
        "--integrator",
        "dopri",
        "--periods",
        "2",
        "--transient",
        "0",
        "--no-two-trajectory",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
}

#[test]
fn a_state_beyond_the_accurate_range_is_a_numerical_failure() {
    // an initial state outside the range is refused by its rule, one reached is a divergence
    let err = refused(&["lyapunov", "--set", "beta0=1e30", "--json"]);
    assert!(
        err.contains("beta0 must be in [-8.58993e9, 8.58993e9]"),
        "{err}"
    );
    let err = refused(&["lyapunov", "--set", "v0=-2e6"]);
    assert!(err.contains("v0 must be in [-1e6, 1e6]"), "{err}");
    let err = pendulab::integrate::check_finite(1.0, [1e10, 0.0])
        .unwrap_err()
        .to_string();
    assert!(err.contains("diverged at tau"), "{err}");
    assert!(err.contains("|beta| > 8.6e9"), "{err}");
    assert!(pendulab::integrate::check_finite(1.0, [8.5e9, -1e6]).is_ok());
    // an undamped constant torque spins the pendulum up without bound: |v| h passes 1
    let err = refused(&[
        "lyapunov",
        "--control",
        "torque",
        "--set",
        "c=0",
        "--set",
        "control.T0=1e4",
    ]);
    assert!(
        err.contains("left the range where RK4 is accurate"),
        "{err}"
    );
}

#[test]
fn a_speed_the_step_cannot_resolve_is_a_numerical_failure() {
    // T0 = 1e5 spins the damped pendulum up towards T0/c = 5e5: the run once printed exponents
    // and "chaotic"; now it stops one step after the torque starts, naming what that speed needs
    let err = refused(&[
        "lyapunov",
        "--preset",
        "control-torque",
        "--set",
        "control.T0=1e5",
        "--periods",
        "50",
    ]);
    assert!(err.contains("the speed |v| outruns the step"), "{err}");
    let needed: f64 = err
        .split("steps_per_period ≥ ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .expect("the steps per period the speed needs");
    // with that many steps the same speed is resolved: |v| h ≤ 1 at the reported v
    let v: f64 = err
        .split("v = ")
        .nth(1)
        .and_then(|t| t.split(')').next())
        .and_then(|n| n.parse().ok())
        .expect("the speed reached");
    let h = |n: f64| std::f64::consts::PI / n; // Ts = 2π/η with η = 2
    assert!(
        v.abs() * h(needed) <= 1.0 && v.abs() * h(200.0) > 1.0,
        "{v} {needed}"
    );
    // the scalar stepper's bound: |v| h ≤ 1
    let rk = pendulab::preset::Preset::bundled("chaos")
        .unwrap()
        .rk4()
        .unwrap();
    assert!(rk.check_state(0.0, [0.0, 0.99 / rk.h]).is_ok());
    assert!(rk.check_state(0.0, [0.0, -1.01 / rk.h]).is_err());
    // a constant torque whose terminal speed the step resolves still runs
    let out = pendulab(&[
        "lyapunov",
        "--preset",
        "control-torque",
        "--set",
        "control.T0=5",
        "--periods",
        "50",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
}

#[test]
fn zero_periods_are_refused_and_a_short_run_has_no_error_bar() {
    // the flag is refused by its parser (a usage error), the setting by the analysis itself
    for args in [
        &["lyapunov", "--periods", "0", "--json"][..],
        &["lyapunov", "--preset", "control-torque", "--periods", "0"],
    ] {
        let out = pendulab(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(stderr(&out).contains("--periods"), "{args:?}");
    }
    for args in [
        &["lyapunov", "--set", "periods=0", "--json"][..],
        &[
            "lyapunov",
            "--preset",
            "control-torque",
            "--set",
            "periods=0",
        ],
    ] {
        let err = refused(args);
        assert!(err.contains("periods"), "{err}");
    }
    let v = json_of(&["lyapunov", "--periods", "1", "--json"]);
    let why = "run too short for an error bar: 1 periods, need ≥ 16";
    assert!(v["error"].is_null());
    assert_eq!(v["error_reason"], why);
    assert!(v["classification"].is_null());
    assert_eq!(v["classification_reason"], why);
    assert!(v["lambda1_two_trajectory"]["error"].is_null());
    // the exponents themselves are there, and so is D_KY derived from them
    assert!(v["exponents"][0].is_f64() && v["kaplan_yorke_flow"].is_f64());
    let out = pendulab(&["lyapunov", "--periods", "1"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("± n/a (run too short)"), "{text}");
    assert!(text.contains("unclassified (run too short"), "{text}");
    assert!(!text.contains("chaotic"), "{text}");
    // at 16 periods the error bar is given
    let v = json_of(&["lyapunov", "--periods", "16", "--transient", "5", "--json"]);
    assert!(v["error"].is_f64(), "{v}");
}

#[test]
fn a_controlled_run_is_classified_by_the_controlled_exponents() {
    let args = [
        "lyapunov",
        "--preset",
        "period-one",
        "--control",
        "torque",
        "--periods",
        "20",
        "--transient",
        "5",
        "--json",
    ];
    let v = json_of(&args);
    let l1 = v["exponents"][0].as_f64().unwrap();
    assert!(l1 < 0.0, "Benettin λ1 of the controlled flow = {l1}");
    // the two-trajectory estimate of this short run is positive; it must not decide
    assert!(v["lambda1_two_trajectory"]["value"].as_f64().unwrap() > 0.0);
    assert_ne!(v["classification"], "chaotic", "{v}");
    let why = v["classification_reason"].as_str().unwrap_or_default();
    assert!(why.contains("< 0") && why.contains("settling"), "{v}");
    let out = pendulab(&args[..args.len() - 1]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!text.contains("chaotic"), "{text}");
    // a controlled chaotic run is still called so
    let v = json_of(&[
        "lyapunov",
        "--preset",
        "control-torque",
        "--set",
        "control.T0=0",
        "--periods",
        "400",
        "--transient",
        "100",
        "--json",
    ]);
    assert_eq!(v["classification"], "chaotic", "{v}");
}

#[test]
fn stability_refuses_overflowing_derived_quantities_and_prints_short_numbers() {
    let err = refused(&["stability", "--set", "rho=1e200"]);
    assert!(
        err.contains("rho = 1e200") && err.contains("k = aρ²"),
        "{err}"
    );
    let out = pendulab(&["stability", "--set", "j22=1e200"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("a = 1e200"), "{text}");
    for line in text.lines() {
        let digits = line
            .split(|c: char| !c.is_ascii_digit())
            .map(str::len)
            .max()
            .unwrap_or(0);
        assert!(digits < 20, "a long number: {line}");
    }
    json_of(&["stability", "--json"]);
}

/// A sweep whose upper values diverge: an undamped constant torque of 3333, 6667 and 10000
/// spins the pendulum up past the speed the step resolves (|v| h > 1) within the transient.
const SPIN_UP: [&str; 9] = [
    "--control",
    "torque",
    "--set",
    "c=0",
    "--periods",
    "5",
    "--transient",
    "50",
    "--quiet",
];

#[test]
fn diverged_sweep_columns_are_left_out_and_counted() {
    let sweep = [
        "bifurcation",
        "--param",
        "T0",
        "--from",
        "0",
        "--to",
        "1e4",
        "--count",
        "4",
    ];
    let out = pendulab(&[&sweep[..], &SPIN_UP[..]].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        stderr(&out),
        "bifurcation: 3 of 4 columns diverged (T0 = 3333.33, 6666.67, 10000); they are left out\n"
    );
    let csv = String::from_utf8_lossy(&out.stdout);
    assert!(!csv.contains("NaN"), "{csv}");
    assert_eq!(csv.lines().count(), 2 + 5, "{csv}");
    let v = json_of(&[&sweep[..], &SPIN_UP[..], &["--json"]].concat());
    let cols = v["columns"].as_array().unwrap();
    let diverged: Vec<_> = cols.iter().filter(|c| c["diverged"] == true).collect();
    assert_eq!(diverged.len(), 3);
    for c in diverged {
        assert!(c["reason"].as_str().unwrap().contains("diverged"), "{c}");
        assert_eq!(c["points"].as_array().unwrap().len(), 0);
    }
    // the regime map marks such cells divergent and says how many
    let args = [
        &["regime", "--x", "control.T0:0:1e4:2", "--y", "d:0:0.1:2"][..],
        &SPIN_UP[..],
    ]
    .concat();
    let out = pendulab(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("regime: 2 of 4 cells diverged"),
        "{}",
        stderr(&out)
    );
    let v = json_of(&[&args[..], &["--json"]].concat());
    assert_eq!(v["counts"]["divergent"], 2, "{v}");
}

#[test]
fn json_outputs_give_a_reason_for_every_null() {
    for command in [
        "lyapunov --periods 50 --transient 5 --json",
        "lyapunov --preset control-delayed --periods 30 --transient 5 --json",
        "lyapunov --preset control-adaptive --periods 30 --transient 5 --json",
        "control-scan --scheme torque --param T0 --from 0 --to 1 --count 3 --periods 20 \
         --transient 5 --json",
        "spectrum --periods 8 --transient 2 --json",
        "stability --json",
        "stability --preset upright-spin --json",
        "bifurcation --param gamma --from 1.8 --to 1.9 --count 3 --periods 3 --transient 3 --json",
        "bifurcation --param gamma --from 1.8 --to 1.9 --count 3 --periods 20 --transient 3 \
         --lyapunov --json",
        "regime --x gamma:1.8:2:2 --y d:0:0.1:2 --periods 3 --transient 3 --json",
        "simulate --periods 1 --transient 0 --json",
    ] {
        let args: Vec<&str> = command.split_whitespace().collect();
        json_of(&args);
    }
}

#[test]
fn a_control_law_faster_than_the_step_is_refused() {
    // a thin sliding layer relaxes at (F + eta)/phi = 1/1e-3: once λ1 = +27 and "chaotic"
    let sliding = ["lyapunov", "--preset", "control-sliding", "--periods", "50"];
    let err = refused(&[&sliding[..], &["--set", "control.phi=1e-3"]].concat());
    assert!(err.contains("control.phi = 0.001"), "{err}");
    let needed = named_steps(&err);
    // pure sgn has no finite rate
    let err = refused(&[&sliding[..], &["--set", "control.phi=0"]].concat());
    assert!(err.contains("pure sgn"), "{err}");
    // with the named steps the layer at phi = 0.02 is resolved and the sum rule holds
    let err = refused(&[&sliding[..], &["--set", "control.phi=0.02"]].concat());
    let needed_02 = named_steps(&err);
    assert!(needed_02 < needed, "{needed_02} {needed}");
    let v = json_of(
        &[
            &sliding[..],
            &[
                "--set",
                "control.phi=0.02",
                "--steps-per-period",
                &needed_02.to_string(),
                "--json",
            ],
        ]
        .concat(),
    );
    let (sum, expected) = (
        v["sum"].as_f64().unwrap(),
        v["expected_sum"].as_f64().unwrap(),
    );
    assert!((sum - expected).abs() < 0.1, "{sum} {expected}");
    assert!(v["exponents"][0].as_f64().unwrap() < 0.0, "{v}");
    // a control scan through such a value is refused before it starts, naming the value
    let err = refused(&[
        "control-scan",
        "--preset",
        "control-sliding",
        "--scheme",
        "sliding",
        "--param",
        "phi",
        "--from",
        "0",
        "--to",
        "0.05",
        "--count",
        "3",
    ]);
    assert!(err.contains("--param phi = 0: "), "{err}");
}
