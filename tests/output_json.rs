//! One JSON convention (docs/output.md): every `--json` result of simulate, poincare,
//! spectrum, lyapunov, control-scan and presets parses, carries `"provenance"` (version,
//! preset, the parameters actually used), gives tables as `"rows"` of named records whose keys
//! are the CSV's columns, and states their units; every CSV starts with the provenance comment
//! (left out by `--no-header`); the text report names what differs from the preset.

use std::process::{Command, Output};

fn pendulab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args(args)
        .output()
        .expect("run pendulab")
}

fn stdout(args: &[&str]) -> String {
    let out = pendulab(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

fn json(args: &[&str]) -> serde_json::Value {
    let mut a = args.to_vec();
    a.push("--json");
    serde_json::from_str(&stdout(&a)).unwrap_or_else(|e| panic!("{args:?}: {e}"))
}

/// The table commands on small workloads, each with and without --json.
const TABLES: &[&str] = &[
    "simulate --periods 1 --transient 0 --every 50",
    "simulate --preset control-adaptive --periods 1 --transient 0 --every 50",
    "poincare --periods 4 --transient 2",
    "spectrum --periods 8 --transient 2",
    "control-scan --scheme torque --param T0 --from 0 --to 1 --count 2 --periods 20 --transient 5",
];

#[test]
fn every_table_has_named_records_keyed_as_its_csv_columns() {
    for command in TABLES {
        let args: Vec<&str> = command.split(' ').collect();
        let csv = stdout(&args);
        let mut lines = csv.lines();
        let comment = lines.next().expect("a provenance line");
        assert!(comment.starts_with("# pendulab "), "{command}: {comment}");
        let columns: Vec<&str> = lines.next().expect("a header").split(',').collect();
        let v = json(&args);
        let rows = v["rows"].as_array().expect("rows");
        assert!(!rows.is_empty(), "{command}");
        for r in rows {
            let keys: Vec<&str> = r
                .as_object()
                .expect("a record")
                .keys()
                .map(String::as_str)
                .collect();
            let mut want = columns.clone();
            want.sort_unstable();
            // a value that cannot be given is null with a KEY_reason next to it
            let keys: Vec<&str> = keys
                .into_iter()
                .filter(|k| !k.ends_with("_reason"))
                .collect();
            assert_eq!(keys, want, "{command}");
        }
        let units = v["units"].as_object().expect("units");
        for c in &columns {
            assert!(
                units.get(*c).is_some_and(|u| u.is_string()),
                "{command}: unit of {c}"
            );
        }
        let prov = &v["provenance"];
        assert_eq!(prov["pendulab"], env!("CARGO_PKG_VERSION"), "{command}");
        assert!(prov["preset"].is_string(), "{command}");
        assert!(prov["parameters"]["gamma"].is_number(), "{command}");
        assert!(prov["run"]["steps_per_period"].is_u64(), "{command}");
        assert!(prov["control"]["scheme"].is_string(), "{command}");
        // --no-header leaves the comment out, and only it
        let mut bare = args.clone();
        bare.push("--no-header");
        let plain = stdout(&bare);
        assert_eq!(plain.lines().next(), csv.lines().nth(1), "{command}");
    }
}

#[test]
fn the_csv_comment_and_the_json_provenance_show_the_parameters_used() {
    let args = [
        "spectrum",
        "--set",
        "gamma=1.9",
        "--periods",
        "8",
        "--transient",
        "2",
    ];
    let csv = stdout(&args);
    let comment = csv.lines().next().expect("comment");
    assert!(comment.contains(" preset=chaos "), "{comment}");
    assert!(comment.contains(" gamma=1.9 "), "{comment}");
    assert!(comment.contains(" periods=8 "), "{comment}");
    assert!(comment.contains(" integrator=rk4 "), "{comment}");
    assert!(comment.contains(" control.scheme=none"), "{comment}");
    let v = json(&args);
    assert_eq!(v["provenance"]["parameters"]["gamma"], 1.9);
    let changed = v["provenance"]["changed"].as_array().expect("changed");
    assert!(changed
        .iter()
        .any(|c| c["key"] == "gamma" && c["value"] == "1.9"));
    // the spectrum's JSON key is its CSV column
    assert!(v["peak_frequency_over_eta"].is_number());
}

#[test]
fn lyapunov_says_what_was_set_in_text_and_json() {
    let args = [
        "lyapunov",
        "--set",
        "gamma=1.9",
        "--periods",
        "20",
        "--transient",
        "5",
    ];
    let text = stdout(&args);
    assert!(text.contains("γ = 1.9 (preset "), "{text}");
    let v = json(&args);
    let prov = &v["provenance"];
    assert_eq!(prov["preset"], "chaos");
    assert_eq!(prov["parameters"]["gamma"], 1.9);
    assert_eq!(prov["pendulab"], env!("CARGO_PKG_VERSION"));
    assert_eq!(prov["run"]["periods"], 20);
    // under control too
    let args = [
        "lyapunov",
        "--preset",
        "control-torque",
        "--set",
        "control.T0=0.4",
        "--periods",
        "20",
        "--transient",
        "5",
    ];
    assert!(stdout(&args).contains("control.T0 = 0.4 (preset "));
    assert_eq!(json(&args)["provenance"]["control"]["T0"], 0.4);
}

#[test]
fn control_scan_names_its_column_after_the_scanned_parameter() {
    let args = [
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
        "2",
        "--periods",
        "20",
        "--transient",
        "5",
        "--no-header",
    ];
    let csv = stdout(&args);
    assert!(csv.starts_with("T0,classification,"), "{csv}");
    let v = json(&args);
    assert!(v["rows"][0]["T0"].is_number(), "{v}");
    assert!(v["rows"][0].get("value").is_none());
}

#[test]
fn presets_json_gives_parameters_and_the_control_table() {
    let v = json(&["presets"]);
    let rows = v["rows"].as_array().expect("rows");
    let names: Vec<&str> = rows.iter().filter_map(|r| r["name"].as_str()).collect();
    let text = stdout(&["presets"]);
    assert_eq!(names.len(), text.lines().count());
    for r in rows {
        assert!(r["parameters"]["gamma"].is_number(), "{r}");
        assert!(r["control"]["scheme"].is_string(), "{r}");
        assert!(r["run"]["periods"].is_u64(), "{r}");
    }
    let torque = rows
        .iter()
        .find(|r| r["name"] == "control-torque")
        .expect("control-torque");
    assert_eq!(torque["control"]["scheme"], "torque");
    assert_eq!(v["provenance"]["pendulab"], env!("CARGO_PKG_VERSION"));
}
