//! The command line of the two-parameter curves and the cascade: JSON that says how it was
//! made, and one-line refusals of flags that cannot be used.

use std::process::{Command, Output};

fn pendulab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args(args)
        .output()
        .expect("run pendulab")
}

#[test]
fn the_cascade_json_names_its_preset_and_agrees_with_itself() {
    let out = pendulab(&[
        "orbit",
        "--preset",
        "period-doubling",
        "--cascade",
        "gamma:1.4:2.1",
        "--max-subharmonic",
        "4",
        "--no-confirm",
        "--json",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["made_by"]["preset"], "period-doubling");
    let d = v["doublings"].as_array().unwrap();
    assert_eq!(d.len(), 3);
    let vals: Vec<f64> = d.iter().map(|x| x["param"].as_f64().unwrap()).collect();
    let floquet: Vec<f64> = d
        .iter()
        .map(|x| x["floquet_param"].as_f64().unwrap())
        .collect();
    for (a, b) in vals.iter().zip(&floquet) {
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    }
    // δ2 from the printed values
    let delta = d[1]["delta"].as_f64().unwrap();
    assert!(((vals[1] - vals[0]) / (vals[2] - vals[1]) - delta).abs() < 1e-12);
    assert!(d[0]["simulated_period_below"].is_null());
    assert!(d[0]["simulated_period_below_reason"].is_string());
}

#[test]
fn curve_flags_without_their_prerequisites_are_refused_on_one_line() {
    for (args, code) in [
        (
            vec!["orbit", "--preset", "chaos", "--continue-pd", "d:0:0.5"],
            2,
        ),
        (
            vec![
                "orbit",
                "--preset",
                "chaos",
                "--set",
                "gamma=1.9",
                "--continue",
                "gamma:1.9:1.4",
                "--continue-pd",
                "nosuch:0:1",
            ],
            1,
        ),
        (
            vec![
                "regime",
                "--preset",
                "chaos",
                "--x",
                "gamma:1.5:1.6:2",
                "--y",
                "d:0.1:0.2:2",
                "--png",
                "/tmp/pendulab-never.png",
                "--curves",
                "/nonexistent/pd.csv",
            ],
            1,
        ),
    ] {
        let out = pendulab(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert_eq!(err.trim_end().matches('\n').count(), 0, "{args:?}: {err}");
    }
}
