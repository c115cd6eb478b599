//! Sharded runs (`--shard K/N`, `pendulab merge`): N shards run in separate processes at once,
//! as a scheduler runs them, merge into the bytes of the unsharded run; merge refuses shards
//! that do not belong together, names a missing one and rejects a damaged one; a rerun skips
//! the shards already complete.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The words of a command line.
fn words(line: &'static str) -> Vec<&'static str> {
    line.split_whitespace().collect()
}

fn pendulab(dir: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_pendulab"));
    c.current_dir(dir).args(args);
    c
}

fn run(dir: &Path, args: &[&str]) -> Output {
    pendulab(dir, args).output().expect("pendulab runs")
}

fn ok(dir: &Path, args: &[&str]) -> Output {
    let out = run(dir, args);
    assert!(
        out.status.success(),
        "pendulab {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pendulab-shard-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir
}

/// Run shards 0..n of `args` in `dir/shards`, all at once, then merge them into `dir/stdout`.
fn sharded(dir: &Path, args: &[&str], n: usize) {
    std::fs::create_dir_all(dir.join("shards")).expect("shards directory");
    let children: Vec<_> = (0..n)
        .map(|k| {
            let shard = format!("{k}/{n}");
            let mut a = args.to_vec();
            a.extend(["--shard", &shard, "--shard-out", "shards", "--threads", "1"]);
            pendulab(dir, &a).output()
        })
        .collect();
    for c in children {
        let out = c.expect("a shard runs");
        assert!(
            out.status.success(),
            "shard of {args:?} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    ok(dir, &["merge", "stdout", "shards"]);
}

/// `args` (writing the files `files`, relative to the run's directory) unsharded and as 1, 3
/// and 7 shards: every file and the standard output, passed through `canonical`, agree byte
/// for byte.
fn agrees_unsharded(
    name: &str,
    args: &[&str],
    files: &[&str],
    canonical: fn(&str, String) -> String,
) {
    let root = scratch(name);
    let full = root.join("full");
    std::fs::create_dir_all(&full).expect("directory");
    let out = ok(&full, args);
    std::fs::write(full.join("stdout"), &out.stdout).expect("stdout saved");
    let read = &|dir: &Path, f: &str| {
        let text = std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        canonical(f, text)
    };
    std::thread::scope(|s| {
        for n in [1, 3, 7] {
            let (root, full) = (&root, &full);
            s.spawn(move || {
                let dir = root.join(format!("n{n}"));
                sharded(&dir, args, n);
                for f in files.iter().chain(&["stdout"]) {
                    let (a, b) = (read(full, f), read(&dir, f));
                    assert!(*f == "stdout" || !a.is_empty(), "{name}: {f} is empty");
                    assert!(
                        a == b,
                        "{name}: {f} of {n} shards differs from the unsharded run"
                    );
                }
            });
        }
    });
    let _ = std::fs::remove_dir_all(&root);
}

fn as_is(_: &str, text: String) -> String {
    text
}

#[test]
fn a_regime_map_merges_into_the_unsharded_bytes() {
    let args = words(
        "regime --x gamma:1.8:2.4:9 --y d:0:0.4:5 --periods 60 --transient 30 \
        --colour lyapunov --csv map.csv --json --quiet",
    );
    agrees_unsharded("regime", &args, &["map.csv"], as_is);
}

#[test]
fn a_bifurcation_diagram_merges_into_the_unsharded_bytes() {
    let base = words(
        "bifurcation --param gamma --from 1.9 --to 2.2 --count 17 --periods 60 \
        --transient 40 --quiet",
    );
    let with = |extra: &[&'static str]| [&base[..], extra].concat();
    // the CSV on standard output, and the JSON with λ1 per value
    agrees_unsharded("bifurcation-csv", &with(&[]), &[], as_is);
    agrees_unsharded(
        "bifurcation-json",
        &with(&["--lyapunov", "--json"]),
        &[],
        as_is,
    );
}

#[test]
fn a_control_scan_merges_into_the_unsharded_bytes() {
    let base = words(
        "control-scan --scheme torque --param T0 --from 0 --to 1.2 --count 11 \
        --periods 60 --transient 30",
    );
    agrees_unsharded(
        "scan-csv",
        &[&base[..], &["--out", "scan.csv"]].concat(),
        &["scan.csv"],
        as_is,
    );
    agrees_unsharded("scan-json", &[&base[..], &["--json"]].concat(), &[], as_is);
}

/// The basin JSON without its wall-clock seconds (the timing of each stage, the check's
/// seconds): the merge measures its own.
fn without_seconds(file: &str, text: String) -> String {
    if file != "stdout" {
        return text;
    }
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("basins JSON");
    let o = v.as_object_mut().expect("an object");
    assert!(o.remove("timing").is_some(), "the JSON has its timing");
    if let Some(check) = o.get_mut("check").and_then(|c| c.as_object_mut()) {
        check.remove("seconds");
    }
    serde_json::to_string(&v).expect("JSON")
}

#[test]
fn a_basin_map_merges_into_the_unsharded_labels() {
    let full_turn =
        words("basins --preset basins-coexisting --grid 28x24 --check 25 --csv cells.csv --json");
    agrees_unsharded("basins", &full_turn, &["cells.csv"], without_seconds);
    // a zoom: the context map's node rows are shared out too
    let zoom = words(
        "basins --preset basins-coexisting --grid 16x16 --window -1:1:-1:1 \
        --context-grid 24x24 --csv cells.csv --json",
    );
    agrees_unsharded("basins-zoom", &zoom, &["cells.csv"], without_seconds);
}

fn small() -> Vec<&'static str> {
    words("regime --x gamma:1.8:2.4:6 --y d:0:0.4:4 --periods 40 --transient 20 --quiet")
}

/// The shards of SMALL (with `extra`) as 3 parts in `dir/shards`, one after another.
fn small_shards(dir: &Path, extra: &[&str], ks: &[usize]) {
    std::fs::create_dir_all(dir.join("shards")).expect("directory");
    for k in ks {
        let shard = format!("{k}/3");
        let a = [
            &small()[..],
            extra,
            &["--shard", &shard, "--shard-out", "shards"],
        ]
        .concat();
        ok(dir, &a);
    }
}

fn shard_file(dir: &Path, k: usize) -> PathBuf {
    std::fs::read_dir(dir.join("shards"))
        .expect("shards")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.to_string_lossy().ends_with(&format!("-{k}-of-3.shard")))
        .expect("the shard file")
}

/// Merge `dir/shards`: it fails with exit code 1 and one line naming `what`.
fn merge_refuses(dir: &Path, what: &[&str]) {
    let out = run(dir, &["merge", "out.json", "shards"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "merge should fail: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    for w in what {
        assert!(err.contains(w), "'{w}' not in: {err}");
    }
}

#[test]
fn merge_refuses_a_shard_of_other_parameters_naming_them() {
    let dir = scratch("other-params");
    small_shards(&dir, &[], &[0, 2]);
    small_shards(&dir, &["--set", "gamma=1.9"], &[1]);
    merge_refuses(&dir, &["shard 1", "gamma=1.9", "shard 0", "gamma=2.1"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// FNV-1a (64 bit) of the `key=value` lines of the fields: the hash a shard header carries.
fn fields_hash(fields: &serde_json::Map<String, serde_json::Value>) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for (k, v) in fields {
        let line = format!("{k}={}\n", v.as_str().expect("text"));
        for b in line.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

#[test]
fn merge_refuses_a_shard_of_another_version_naming_it() {
    let dir = scratch("other-version");
    small_shards(&dir, &[], &[0, 1, 2]);
    // shard 2 as another pendulab version would write it: its header says so, its hash agrees
    let path = shard_file(&dir, 2);
    let bytes = std::fs::read(&path).expect("shard");
    let split = bytes
        .iter()
        .position(|&b| b == b'\n')
        .expect("a header line");
    let mut header: serde_json::Value = serde_json::from_slice(&bytes[..split]).expect("header");
    header["version"] = "9.9.9".into();
    header["fields"]["version"] = "9.9.9".into();
    let hash = fields_hash(header["fields"].as_object().expect("fields"));
    header["hash"] = hash.into();
    let mut edited = serde_json::to_vec(&header).expect("header");
    edited.extend_from_slice(&bytes[split..]);
    std::fs::write(&path, edited).expect("written");
    merge_refuses(
        &dir,
        &[
            "shard 2",
            "version=9.9.9",
            "shard 0",
            &format!("version={}", env!("CARGO_PKG_VERSION")),
        ],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn merge_names_a_missing_shard_and_rejects_a_truncated_one() {
    let dir = scratch("missing");
    small_shards(&dir, &[], &[0, 2]);
    merge_refuses(&dir, &["shard 1 of 3 is missing"]);
    small_shards(&dir, &[], &[1]);
    ok(&dir, &["merge", "out.json", "shards"]);
    // a shard cut short, as a full disk or a copy stopped half-way leaves it
    let path = shard_file(&dir, 1);
    let bytes = std::fs::read(&path).expect("shard");
    std::fs::write(&path, &bytes[..bytes.len() - 10]).expect("truncated");
    merge_refuses(
        &dir,
        &["truncated", &path.file_name().unwrap().to_string_lossy()],
    );
    // the rerun of that shard recomputes it, and skips the complete ones
    let shard = ["--shard", "1/3", "--shard-out", "shards"];
    let again = ok(&dir, &[&small()[..], &shard].concat());
    assert!(String::from_utf8_lossy(&again.stderr).contains("recomputing shard 1/3"));
    assert_eq!(
        std::fs::read(&path).expect("shard"),
        bytes,
        "the same shard again"
    );
    let skip = ok(&dir, &[&small()[..], &shard].concat());
    assert!(String::from_utf8_lossy(&skip.stderr).contains("skipped"));
    // the merge's provenance: what the shards share
    let merged = ok(&dir, &["merge", "--json", "out.txt", "shards"]);
    let p: serde_json::Value = serde_json::from_slice(&merged.stdout).expect("JSON");
    assert_eq!(p["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(p["command"], "regime");
    assert_eq!(p["fields"]["gamma"], "2.1");
    assert_eq!(p["fields"]["--x"], "gamma:1.8:2.4:6");
    assert_eq!(p["shards"], 3);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_shard_values_are_named() {
    let dir = scratch("bad-values");
    for bad in ["3/3", "1", "x/4", "0/0"] {
        let out = run(&dir, &[&small()[..], &["--shard", bad]].concat());
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.lines().next().unwrap_or("").contains("--shard"),
            "{err}"
        );
    }
    let follow =
        words("bifurcation --param gamma --from 1.9 --to 2 --count 4 --follow --shard 0/2");
    let out = run(&dir, &follow);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--follow"));
    let _ = std::fs::remove_dir_all(&dir);
}
