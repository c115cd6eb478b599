//! One JSON convention (docs/output.md): the `--json` result of every subcommand (listed from
//! the clap definition, so a new one must be added here) parses, carries `"provenance"`
//! (version, command, preset, the parameters and run settings actually used, the control
//! table), gives tables as `"rows"` of named records whose keys are the CSV's columns, and
//! states their units; every CSV starts with the provenance comment (left out by
//! `--no-header`); the text report names what differs from the preset.

use std::process::{Command, Output};

use clap::CommandFactory;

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

/// A small `--json` command line of every subcommand that prints a result (each runs in well
/// under a second).
const JSON_EXAMPLES: &[(&str, &str)] = &[
    ("presets", "presets"),
    ("simulate", "simulate --periods 1 --transient 0 --every 50"),
    ("poincare", "poincare --periods 4 --transient 2"),
    ("spectrum", "spectrum --periods 8 --transient 2"),
    ("lyapunov", "lyapunov --periods 20 --transient 5"),
    (
        "transient",
        "transient --set d=0 --set eta=1.5 --set eta_s=1.5 --set gamma=0.9 --grid 8",
    ),
    ("stability", "stability --set rho=1.5"),
    ("melnikov", "melnikov --set d=0 --eta 0.25:5:4"),
    ("orbit", "orbit --set gamma=1.9 --subharmonic 2"),
    (
        "control-scan",
        "control-scan --scheme torque --param T0 --from 0 --to 1 --count 2 --periods 20 --transient 5",
    ),
    (
        "bifurcation",
        "bifurcation --param gamma --from 1.8 --to 2.2 --count 3 --periods 10 --transient 5",
    ),
    (
        "regime",
        "regime --x gamma:1.8:2.4:3 --y d:0:0.5:2 --periods 20 --transient 5 --quiet",
    ),
    (
        "basins",
        "basins --preset basins-coexisting --grid 20x20 --sample 20",
    ),
    ("bench", "bench regime --count 8"),
];

/// Subcommands without a JSON result of their own, and why.
const NO_JSON: &[(&str, &str)] = &[
    ("tui", "the dashboard: a terminal screen, not a result"),
    ("completions", "prints a shell script"),
    ("man", "prints the manual page"),
    (
        "atlas",
        "an index of other commands' results: each entry carries its own command's provenance \
         (tests/cli_atlas.rs checks it against the command run alone)",
    ),
    (
        "merge",
        "checked by every_merge_json_carries_provenance (it needs shard files)",
    ),
];

/// Results that carry the provenance but no `"units"` object yet: lyapunov's fields are the
/// exponents of docs/output.md (natural log per unit τ), named there but not in its JSON.
const NO_UNITS_YET: &[&str] = &["lyapunov"];

/// The names of the subcommands, from the clap definition.
fn subcommands() -> Vec<String> {
    pendulab::cli::Cli::command()
        .get_subcommands()
        .map(|c| c.get_name().to_string())
        .collect()
}

/// The checks of docs/output.md on one JSON result of `name`.
fn check_convention(name: &str, v: &serde_json::Value) {
    let prov = &v["provenance"];
    assert_eq!(prov["pendulab"], env!("CARGO_PKG_VERSION"), "{name}: {v}");
    assert_eq!(prov["command"], name, "{name}");
    if name == "presets" {
        return;
    }
    assert!(prov["preset"].is_string(), "{name}: preset");
    for key in ["j11", "c", "rho", "d", "eta", "eta_s", "gamma"] {
        assert!(
            prov["parameters"][key].is_number(),
            "{name}: parameter {key}"
        );
    }
    for key in ["steps_per_period", "transient", "periods"] {
        assert!(prov["run"][key].is_u64(), "{name}: run.{key}");
    }
    for key in ["tau0", "beta0", "v0"] {
        assert!(prov["run"][key].is_number(), "{name}: run.{key}");
    }
    assert!(prov["run"]["section"].is_string(), "{name}: run.section");
    assert!(
        prov["run"]["integrator"].is_string(),
        "{name}: run.integrator"
    );
    assert!(prov["control"]["scheme"].is_string(), "{name}: control");
    assert!(prov["changed"].is_array(), "{name}: changed");
    // units stated, as text
    if NO_UNITS_YET.contains(&name) {
        return;
    }
    let units = v["units"]
        .as_object()
        .unwrap_or_else(|| panic!("{name}: no units object"));
    assert!(
        !units.is_empty() && units.values().all(|u| u.is_string()),
        "{name}"
    );
    // records are objects with named fields, each of them with a unit
    if let Some(rows) = v.get("rows") {
        let rows = rows.as_array().expect("rows is an array");
        for r in rows {
            let r = r
                .as_object()
                .unwrap_or_else(|| panic!("{name}: a record is an object"));
            for k in r.keys().filter(|k| !k.ends_with("_reason")) {
                assert!(units.contains_key(k), "{name}: the unit of {k}");
            }
        }
    }
}

#[test]
fn every_subcommand_json_carries_provenance_and_units() {
    let mut missing = Vec::new();
    for name in subcommands() {
        if NO_JSON.iter().any(|(n, _)| *n == name) {
            continue;
        }
        let Some((_, example)) = JSON_EXAMPLES.iter().find(|(n, _)| *n == name) else {
            missing.push(name);
            continue;
        };
        let args: Vec<&str> = example.split(' ').collect();
        check_convention(&name, &json(&args));
    }
    assert!(
        missing.is_empty(),
        "subcommands without a --json example in JSON_EXAMPLES (or a reason in NO_JSON): {missing:?}"
    );
}

/// A scratch directory of this test process.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("pendulab-json-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch");
    dir
}

/// The CSV of `args` written to a file by `flag`, and with `--no-header`.
fn csv_file(args: &[&str], flag: &str, dir: &std::path::Path) -> (String, String) {
    let path = dir.join("t.csv");
    let path = path.to_str().expect("path");
    let mut a = args.to_vec();
    a.extend([flag, path]);
    stdout(&a);
    let with = std::fs::read_to_string(path).expect("csv");
    a.push("--no-header");
    stdout(&a);
    let without = std::fs::read_to_string(path).expect("csv");
    (with, without)
}

#[test]
fn the_analyses_csv_start_with_the_provenance_and_json_rows_are_its_columns() {
    let dir = scratch("csv");
    // (command line, CSV flag, whether the JSON "rows" are the CSV's records)
    let cases: &[(&str, &str, bool)] = &[
        (
            "regime --x gamma:1.8:2.4:3 --y d:0:0.5:2 --periods 20 --transient 5 --quiet",
            "--csv",
            true,
        ),
        ("melnikov --set d=0 --eta 0.25:5:4", "--csv", true),
        ("stability --chart rho:0:3:5,a:-1:0.9:4", "--csv", false),
        (
            "basins --preset basins-coexisting --grid 20x20 --sample 20",
            "--csv",
            false,
        ),
        (
            "bifurcation --param gamma --from 1.8 --to 2.2 --count 3 --periods 10 --transient 5",
            "--out",
            false,
        ),
    ];
    for (command, flag, rows) in cases {
        let args: Vec<&str> = command.split(' ').collect();
        let (with, without) = csv_file(&args, flag, &dir);
        let mut lines = with.lines();
        let comment = lines.next().expect("a first line");
        assert!(comment.starts_with("# pendulab "), "{command}: {comment}");
        assert!(comment.contains(" gamma="), "{command}: {comment}");
        assert!(
            comment.contains(" steps_per_period="),
            "{command}: {comment}"
        );
        let header = lines.next().expect("a header");
        assert_eq!(without.lines().next(), Some(header), "{command}");
        if *rows {
            let v = json(&args);
            let mut want: Vec<&str> = header.split(',').collect();
            want.sort_unstable();
            for r in v["rows"].as_array().expect("rows") {
                let keys: Vec<&str> = r
                    .as_object()
                    .expect("record")
                    .keys()
                    .map(String::as_str)
                    .filter(|k| !k.ends_with("_reason"))
                    .collect();
                assert_eq!(keys, want, "{command}");
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_analyses_text_says_what_was_set() {
    for command in [
        "regime --x gamma:1.8:2.4:2 --y d:0:0.5:2 --periods 20 --transient 5 --quiet --set c=0.23",
        "melnikov --set d=0 --eta 0.25:5:4 --set c=0.23",
        "stability --set c=0.23",
        "orbit --set gamma=1.9 --subharmonic 2 --set c=0.23",
        "basins --preset basins-coexisting --grid 20x20 --sample 20 --set c=0.23",
    ] {
        let args: Vec<&str> = command.split(' ').collect();
        let text = stdout(&args);
        assert!(text.contains("c = 0.23 (preset "), "{command}: {text}");
        let v = json(&args);
        assert_eq!(v["provenance"]["parameters"]["c"], 0.23, "{command}");
    }
}

#[test]
fn every_merge_json_carries_provenance() {
    let dir = scratch("merge");
    let shards = dir.join("shards");
    let regime = [
        "regime",
        "--x",
        "gamma:1.8:2.4:2",
        "--y",
        "d:0:0.5:2",
        "--periods",
        "20",
        "--transient",
        "5",
        "--quiet",
        "--json",
    ];
    let whole = stdout(&regime);
    let mut part = regime.to_vec();
    part.extend([
        "--shard",
        "0/1",
        "--shard-out",
        shards.to_str().expect("path"),
    ]);
    stdout(&part);
    let out = dir.join("out.json");
    let merged = stdout(&[
        "merge",
        "--json",
        out.to_str().expect("path"),
        shards.to_str().expect("path"),
    ]);
    let v: serde_json::Value = serde_json::from_str(&merged).expect("JSON");
    assert_eq!(v["provenance"]["pendulab"], env!("CARGO_PKG_VERSION"));
    assert_eq!(v["provenance"]["command"], "merge");
    assert_eq!(v["provenance"]["merged_command"], "regime");
    // the merged run's own JSON is the whole run's, provenance included
    let joined = std::fs::read_to_string(&out).expect("merged output");
    assert_eq!(joined, whole);
    check_convention("regime", &serde_json::from_str(&joined).expect("JSON"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_figure_carries_its_provenance() {
    let dir = scratch("figures");
    let cases: &[(&str, &str)] = &[
        (
            "regime --x gamma:1.8:2.4:2 --y d:0:0.5:2 --periods 20 --transient 5 --quiet",
            "regime",
        ),
        (
            "bifurcation --param gamma --from 1.8 --to 2.2 --count 3 --periods 10 --transient 5",
            "bifurcation",
        ),
        (
            "basins --preset basins-coexisting --grid 20x20 --sample 20",
            "basins",
        ),
        ("melnikov --set d=0 --eta 0.25:5:4", "melnikov"),
        ("stability --chart rho:0:3:5,a:-1:0.9:4", "stability"),
        ("orbit --set gamma=1.9 --subharmonic 2", "orbit"),
    ];
    for (command, name) in cases {
        let png = dir.join(format!("{name}.png"));
        let mut args: Vec<&str> = command.split(' ').collect();
        args.extend(["--png", png.to_str().expect("path")]);
        stdout(&args);
        let bytes = std::fs::read(&png).expect("png");
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let reader = decoder.read_info().expect("a PNG");
        let text = reader
            .info()
            .uncompressed_latin1_text
            .iter()
            .find(|t| t.keyword == "pendulab-provenance")
            .unwrap_or_else(|| panic!("{name}: no provenance chunk"));
        let v: serde_json::Value = serde_json::from_str(&text.text).expect("JSON");
        assert_eq!(v["command"], *name);
        assert_eq!(v["pendulab"], env!("CARGO_PKG_VERSION"));
        assert!(v["parameters"]["gamma"].is_number(), "{name}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every `bench` workload's JSON follows the convention, its provenance naming the preset the
/// work runs (the benchmark model, or the bundled preset of the basins and control-scan work).
#[test]
fn every_bench_workload_json_carries_provenance() {
    for (args, preset) in [
        ("bench sweep --count 8", "benchmark"),
        ("bench regime --count 8", "benchmark"),
        ("bench lyapunov-map --count 8", "benchmark"),
        ("bench basins --count 8", "basins-coexisting"),
        ("bench control-scan --count 2", "control-torque"),
    ] {
        let v = json(&args.split(' ').collect::<Vec<_>>());
        check_convention("bench", &v);
        assert_eq!(v["provenance"]["preset"], preset, "{args}");
        assert!(v["rk4_steps"].is_u64(), "{args}: {v}");
    }
}
