//! Property-based hardening of the command line and the preset parser (docs/testing.md).
//!
//! Four classes of generated input, each drawn from a fixed seed:
//! - preset text: mutations of the bundled presets fed to `Preset::from_toml` (never a panic;
//!   Ok only for a preset whose `validate()` passes; its `to_toml()` reads back the same), and a
//!   smaller number through the binary (`--preset PATH`);
//! - `--set KEY=VALUE` pairs through a cheap `lyapunov` run;
//! - the flags of every subcommand, with valid, edge and hostile values;
//! - the fixed command lines of the hardening probe ([`REGRESSIONS`]).
//!
//! Every run of the binary goes through [`run`] and is judged by [`oracle`]. The cases per
//! class come from `PENDULAB_PROP_CASES` (default [`DEFAULT_CASES`]; the full run is 10 000);
//! the parser class runs 20 times as many.
#![cfg(unix)]

use std::io::Read;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use pendulab::preset::{bundled_names, Preset};
use pendulab::registry::{SchemeKind, CONTROL, MODEL, RUN};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use serde_json::Value;

/// Cases per class when `PENDULAB_PROP_CASES` is unset (the whole file in well under 90 s).
const DEFAULT_CASES: u32 = 24;
/// The seed of every class (ChaCha).
const SEED: [u8; 32] = *b"pendulab hardening property seed";
/// The time limit every run gets (`--max-time`): a command whose own estimate is longer refuses
/// before it starts, so an accepted run is stated to end within it.
const MAX_TIME: &str = "5s";
/// A run still going after this (four times [`MAX_TIME`], for a loaded machine) is a hang.
const WALL_CLOCK: Duration = Duration::from_secs(20);

fn cases() -> u32 {
    match std::env::var("PENDULAB_PROP_CASES") {
        Ok(s) => s
            .parse()
            .unwrap_or_else(|_| panic!("PENDULAB_PROP_CASES={s}: not a count")),
        Err(_) => DEFAULT_CASES,
    }
}

fn runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        rng_algorithm: RngAlgorithm::ChaCha,
        failure_persistence: None,
        max_shrink_iters: 256,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &SEED))
}

// ---------------------------------------------------------------------------------------------
// The runner and the oracle

/// What one run of the binary did.
#[derive(Debug)]
struct Outcome {
    /// None: killed after [`WALL_CLOCK`].
    status: Option<std::process::ExitStatus>,
    stdout: String,
    stderr: String,
    seconds: f64,
}

/// Where standard output goes.
#[derive(Clone, Copy, PartialEq)]
enum Stdout {
    Pipe,
    DevFull,
}

/// Run the release binary with `--max-time` [`MAX_TIME`] and `args`, stdin null, killed after
/// [`WALL_CLOCK`].
fn run(args: &[String], stdout: Stdout) -> Outcome {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_pendulab"));
    // in a scratch directory: what a command writes by default (shard files) lands there
    cmd.current_dir(scratch("cwd"))
        .args(["--max-time", MAX_TIME])
        .args(args)
        .env_remove("PENDULAB_TEST_WORKER_PANIC")
        .stdin(Stdio::null())
        .stderr(Stdio::piped());
    match stdout {
        Stdout::Pipe => cmd.stdout(Stdio::piped()),
        Stdout::DevFull => cmd.stdout(std::fs::File::create("/dev/full").unwrap()),
    };
    let t = Instant::now();
    let mut child = cmd.spawn().expect("spawn pendulab");
    let reader = |r: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut s = Vec::new();
            if let Some(mut r) = r {
                let _ = r.read_to_end(&mut s);
            }
            String::from_utf8_lossy(&s).into_owned()
        })
    };
    let out = reader(child.stdout.take().map(|r| Box::new(r) as _));
    let err = reader(child.stderr.take().map(|r| Box::new(r) as _));
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if t.elapsed() > WALL_CLOCK {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Outcome {
        status,
        stdout: out.join().unwrap(),
        stderr: err.join().unwrap(),
        seconds: t.elapsed().as_secs_f64(),
    }
}

/// The value of flag `name` on the command line.
fn flag<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    let i = args.iter().position(|a| a == name)?;
    args.get(i + 1).map(String::as_str)
}

/// Flags naming an output file.
const FILE_FLAGS: [&str; 5] = ["--out", "--csv", "--png", "--svg", "--compare-csv"];

/// The rules every run obeys: it ends by itself, by no signal, with 0, 1 or 2; a refusal says
/// why on standard error (exit 1: one line `pendulab: …`); a success prints something, its
/// JSON parses with no unexplained null, its CSV has no non-finite field.
fn oracle(args: &[String], o: &Outcome) -> Result<(), String> {
    let Some(status) = o.status else {
        return Err(format!("hang: still running after {WALL_CLOCK:?}"));
    };
    if let Some(sig) = status.signal() {
        return Err(format!("killed by signal {sig}: {}", first_line(&o.stderr)));
    }
    let code = status.code().unwrap();
    match code {
        0 => {}
        1 | 2 => {
            if o.stderr.trim().is_empty() {
                return Err(format!("exit {code} with nothing on standard error"));
            }
            if code == 1 {
                let lines: Vec<&str> = o.stderr.trim_end().lines().collect();
                if lines.len() != 1 || !lines[0].starts_with("pendulab: ") {
                    return Err(format!(
                        "exit 1 without exactly one `pendulab: ` line: {:?}",
                        o.stderr
                    ));
                }
            }
            return Ok(());
        }
        c => return Err(format!("exit code {c}: {}", first_line(&o.stderr))),
    }
    let files: Vec<&str> = FILE_FLAGS.iter().filter_map(|f| flag(args, f)).collect();
    // a shard run writes its shard file (into --shard-out or the working directory)
    let shard = flag(args, "--shard").is_some();
    if o.stdout.trim().is_empty() && files.is_empty() && !shard {
        return Err("exit 0 with nothing on standard output".into());
    }
    if args.iter().any(|a| a == "--json") && !o.stdout.trim().is_empty() {
        check_json(&o.stdout)?;
    } else {
        check_csv("standard output", &o.stdout)?;
    }
    for f in files.iter().filter(|f| f.ends_with(".csv")) {
        if let Ok(text) = std::fs::read_to_string(f) {
            check_csv(f, &text)?;
        }
    }
    Ok(())
}

fn first_line(s: &str) -> &str {
    s.lines().next().unwrap_or("")
}

/// Every JSON value on standard output parses; a null (alone or in an array) has a sibling
/// `reason` or `KEY_reason`; there is no non-finite number (JSON cannot hold one, so a
/// non-finite would not parse).
fn check_json(text: &str) -> Result<(), String> {
    let mut n = 0;
    for v in serde_json::Deserializer::from_str(text).into_iter::<Value>() {
        let v = v.map_err(|e| format!("JSON does not parse: {e}: {}", excerpt(text)))?;
        unexplained_null(&v, "$").map_or(Ok(()), Err)?;
        n += 1;
    }
    if n == 0 {
        return Err("--json printed no JSON value".into());
    }
    Ok(())
}

fn excerpt(s: &str) -> String {
    s.chars().take(300).collect()
}

/// The path of the first null without a reason beside it.
fn unexplained_null(v: &Value, path: &str) -> Option<String> {
    fn holds_null(v: &Value) -> bool {
        match v {
            Value::Null => true,
            Value::Array(a) => a.iter().any(holds_null),
            _ => false,
        }
    }
    match v {
        Value::Object(m) => m.iter().find_map(|(k, x)| {
            let explained = ["reason".to_string(), format!("{k}_reason")]
                .iter()
                .any(|r| m.get(r).is_some_and(|r| !r.is_null()));
            if holds_null(x) && !explained {
                Some(format!("null without a reason at {path}.{k}"))
            } else {
                unexplained_null(x, &format!("{path}.{k}"))
            }
        }),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| unexplained_null(x, &format!("{path}[{i}]"))),
        _ => None,
    }
}

/// Output whose first line is a CSV header (`a,b,c`): no field is NaN or infinite.
fn check_csv(what: &str, text: &str) -> Result<(), String> {
    // the provenance comment (`# pendulab …`) comes first: the header is the next line
    let text = text.strip_prefix('#').map_or(text, |rest| {
        rest.split_once('\n').map_or("", |(_, body)| body)
    });
    let header = first_line(text);
    let is_header = header.contains(',')
        && header
            .split(',')
            .all(|f| !f.is_empty() && f.chars().all(|c| c.is_alphanumeric() || c == '_'));
    if !is_header {
        return Ok(());
    }
    for (i, line) in text.lines().enumerate().skip(1) {
        for field in line.split(',') {
            let f = field.trim();
            if f.parse::<f64>().is_ok_and(|x| !x.is_finite()) {
                return Err(format!("{what} line {}: non-finite field {f:?}", i + 1));
            }
        }
    }
    Ok(())
}

/// Runs `lines` and collects every failure of the oracle (all of them, not the first).
fn failures(lines: &[Vec<String>]) -> Vec<String> {
    lines
        .iter()
        .filter_map(|args| {
            let o = run(args, Stdout::Pipe);
            oracle(args, &o)
                .err()
                .map(|e| format!("pendulab {} ({:.1} s): {e}", args.join(" "), o.seconds))
        })
        .collect()
}

fn assert_no_failures(class: &str, total: usize, f: Vec<String>) {
    assert!(
        f.is_empty(),
        "{class}: {} of {total} command lines failed:\n{}",
        f.len(),
        f.join("\n")
    );
}

/// `n` values of `strategy` from the class's seeded runner.
fn draw<S: Strategy>(runner: &mut TestRunner, strategy: S, n: u32) -> Vec<S::Value> {
    (0..n)
        .map(|_| strategy.new_tree(runner).unwrap().current())
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Values

/// Hostile values of any field: zeros, extremes, non-finite, empty, huge integers, unicode,
/// long strings, wrong types.
fn hostile_words() -> Vec<String> {
    let mut v: Vec<String> = [
        "0",
        "-0",
        "1e300",
        "-1e300",
        "1e308",
        "-1e308",
        "nan",
        "NaN",
        "inf",
        "-inf",
        "+inf",
        "",
        " ",
        "18446744073709551616",
        "99999999999999999999999999",
        "-9223372036854775809",
        "4294967296",
        "-1",
        "1e-320",
        "5e-324",
        "0x10",
        "1_000",
        "1,5",
        "true",
        "é漢字🙂",
        "\u{202e}1",
        "1e",
        "--",
        "=",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    v.push("9".repeat(400));
    v.push("a".repeat(5000));
    v
}

/// A value for a number field: ordinary, edge or hostile.
fn number_value() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => prop::sample::select(vec!["0.5", "1", "2", "0.1", "3", "-0.5", "1.5", "10"])
            .prop_map(str::to_string),
        3 => prop::sample::select(hostile_words()),
        1 => any::<f64>().prop_map(|x| format!("{x:e}")),
        1 => any::<i64>().prop_map(|x| x.to_string()),
        1 => "\\PC{0,12}",
    ]
}

// ---------------------------------------------------------------------------------------------
// Preset text

fn bundled_texts() -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("presets");
    bundled_names()
        .iter()
        .map(|n| std::fs::read_to_string(dir.join(format!("{n}.toml"))).unwrap())
        .collect()
}

/// TOML right-hand sides: the hostile words as bare and quoted values, and other types.
fn toml_values() -> Vec<String> {
    let mut v: Vec<String> = hostile_words()
        .iter()
        .flat_map(|w| [w.clone(), format!("{w:?}")])
        .collect();
    v.extend(
        [
            "1.7976931348623157e308",
            "-1.7976931348623157e308",
            "9223372036854775807",
            "-9223372036854775808",
            "[1, 2]",
            "[]",
            "{ a = 1 }",
            "{}",
            "1979-05-27T07:32:00Z",
            "'''multi\nline'''",
            "\"\\u0000\"",
            "0b11",
            "0o7",
            "+nan",
            "-nan",
            "false",
        ]
        .map(str::to_string),
    );
    v
}

/// Keys a preset may name or almost name.
fn key_words() -> Vec<String> {
    let mut v: Vec<String> = MODEL
        .iter()
        .chain(&RUN)
        .map(|e| e.name.to_string())
        .chain(CONTROL.iter().map(|e| format!("control.{}", e.name)))
        .collect();
    v.extend(
        [
            "description",
            "control",
            "gama",
            "Gamma",
            "j 11",
            "\"gamma\"",
            "unknown",
            "é",
            "control.scheme",
            "control.bogus",
        ]
        .map(str::to_string),
    );
    v
}

/// One edit of a preset's lines.
#[derive(Debug, Clone)]
enum Edit {
    Delete(usize),
    Duplicate(usize),
    /// Replace the value of line N (after its `=`).
    Value(usize, String),
    /// Replace the key of line N.
    Key(usize, String),
    /// Insert a line before line N.
    Insert(usize, String),
    /// Insert a table before line N: `[NAME]` then `KEY = VALUE`.
    Table(usize, String, String, String),
    /// Cut the text at this fraction of its length.
    Truncate(f64),
}

fn edit() -> impl Strategy<Value = Edit> {
    let idx = any::<usize>();
    let value = prop_oneof![
        4 => prop::sample::select(toml_values()),
        1 => any::<f64>().prop_map(|x| format!("{x:?}")),
        1 => "\\PC{0,20}",
    ];
    let key = prop_oneof![
        3 => prop::sample::select(key_words()),
        1 => "[a-zA-Z_.]{0,12}",
    ];
    let table = prop::sample::select(vec!["control", "control.sub", "gamma", "x", "[nested]"]);
    let scheme = prop::sample::select(
        SchemeKind::ALL
            .iter()
            .map(|s| format!("{:?}", s.name()))
            .chain(["\"bogus\"".to_string(), "1".to_string()])
            .collect::<Vec<_>>(),
    );
    prop_oneof![
        2 => idx.prop_map(Edit::Delete),
        1 => idx.prop_map(Edit::Duplicate),
        6 => (idx, value.clone()).prop_map(|(i, v)| Edit::Value(i, v)),
        2 => (idx, key.clone()).prop_map(|(i, k)| Edit::Key(i, k)),
        2 => (idx, key.clone(), value.clone())
            .prop_map(|(i, k, v)| Edit::Insert(i, format!("{k} = {v}"))),
        1 => (idx, "\\PC{0,40}").prop_map(|(i, s)| Edit::Insert(i, s)),
        2 => (idx, table, prop::sample::select(vec!["scheme", "T0", "K", "tau_d", "zeta", "bogus"]), prop_oneof![scheme, value])
            .prop_map(|(i, t, k, v)| Edit::Table(i, t.to_string(), k.to_string(), v)),
        1 => (0.0..1.0f64).prop_map(Edit::Truncate),
    ]
}

/// A bundled preset's text with 1–4 edits.
fn mutated_preset() -> impl Strategy<Value = String> {
    let texts = bundled_texts();
    (0..texts.len(), prop::collection::vec(edit(), 1..5))
        .prop_map(move |(i, edits)| apply_edits(&texts[i], &edits))
}

fn apply_edits(text: &str, edits: &[Edit]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for e in edits {
        let n = lines.len().max(1);
        match e {
            Edit::Delete(i) if !lines.is_empty() => {
                lines.remove(i % n);
            }
            Edit::Duplicate(i) if !lines.is_empty() => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Edit::Value(i, v) if !lines.is_empty() => {
                let l = &mut lines[i % n];
                if let Some(eq) = l.find('=') {
                    *l = format!("{}= {v}", &l[..eq]);
                }
            }
            Edit::Key(i, k) if !lines.is_empty() => {
                let l = &mut lines[i % n];
                if let Some(eq) = l.find('=') {
                    *l = format!("{k} {}", &l[eq..]);
                }
            }
            Edit::Insert(i, s) => lines.insert(i % (lines.len() + 1), s.clone()),
            Edit::Table(i, t, k, v) => {
                let at = i % (lines.len() + 1);
                lines.insert(at, format!("[{t}]"));
                lines.insert(at + 1, format!("{k} = {v}"));
            }
            Edit::Truncate(f) => {
                let joined = lines.join("\n");
                let mut cut = (joined.len() as f64 * f) as usize;
                while !joined.is_char_boundary(cut) {
                    cut -= 1;
                }
                lines = joined[..cut].lines().map(str::to_string).collect();
            }
            _ => {}
        }
    }
    lines.join("\n")
}

/// The parser's contract on any text: no panic; Ok only when `validate()` passes, and then
/// its TOML reads back to the same TOML.
fn parser_contract(text: &str) -> Result<(), String> {
    let parsed = std::panic::catch_unwind(|| Preset::from_toml("fuzz", text, "fuzz.toml"))
        .map_err(|_| format!("from_toml panicked on:\n{text}"))?;
    let Ok(p) = parsed else { return Ok(()) };
    p.validate()
        .map_err(|e| format!("from_toml accepted a preset validate() refuses ({e}):\n{text}"))?;
    let written = p.to_toml();
    let again = Preset::from_toml("fuzz", &written, "written.toml")
        .map_err(|e| format!("to_toml wrote what from_toml refuses ({e}):\n{written}"))?;
    if again.to_toml() != written {
        return Err(format!("to_toml does not round-trip:\n{written}"));
    }
    Ok(())
}

#[test]
fn every_bundled_preset_meets_the_parser_contract() {
    for text in bundled_texts() {
        parser_contract(&text).unwrap();
    }
}

#[test]
fn mutated_presets_never_panic_the_parser() {
    let mut r = runner(cases() * 20);
    r.run(&mutated_preset(), |text| {
        parser_contract(&text).map_err(TestCaseError::fail)
    })
    .unwrap();
}

#[test]
fn arbitrary_text_never_panics_the_parser() {
    let mut r = runner(cases() * 20);
    r.run(&"\\PC{0,300}", |text| {
        parser_contract(&text).map_err(TestCaseError::fail)
    })
    .unwrap();
}

/// A scratch directory of this test binary's own.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pendulab-props-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn strings(words: &[&str]) -> Vec<String> {
    words.iter().map(|s| s.to_string()).collect()
}

#[test]
fn mutated_presets_through_the_binary() {
    let dir = scratch("presets");
    let mut r = runner(cases());
    let texts = draw(&mut r, mutated_preset(), cases());
    let lines: Vec<Vec<String>> = texts
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let path = dir.join(format!("p{i}.toml"));
            std::fs::write(&path, t).unwrap();
            let mut a = strings(&["lyapunov", "--preset"]);
            a.push(path.display().to_string());
            a.extend(strings(&["--periods", "5", "--transient", "2", "--json"]));
            a
        })
        .collect();
    let f = failures(&lines);
    let _ = std::fs::remove_dir_all(&dir);
    assert_no_failures("preset files", lines.len(), f);
}

// ---------------------------------------------------------------------------------------------
// --set pairs

fn set_key() -> impl Strategy<Value = String> {
    let mut names: Vec<String> = MODEL
        .iter()
        .chain(&RUN)
        .map(|e| e.name.to_string())
        .chain(
            CONTROL
                .iter()
                .flat_map(|e| std::iter::once(e.name).chain(e.aliases.iter().copied()))
                .map(|n| format!("control.{n}")),
        )
        .collect();
    names.extend(strings(&[
        "control.scheme",
        "control.",
        "control.bogus",
        "gama",
        "GAMMA",
        "j 11",
        "",
        "description",
        "control",
        "x0",
        "steps-per-period",
    ]));
    prop_oneof![
        6 => prop::sample::select(names),
        1 => "[a-z_.]{0,10}",
    ]
}

fn set_value() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => number_value(),
        1 => prop::sample::select(
            SchemeKind::ALL.iter().map(|s| s.name().to_string()).collect::<Vec<_>>()
        ),
        1 => prop::sample::select(strings(&["poincare", "stroboscopic", "3T", "1e6T", "2.5T", "T"])),
    ]
}

/// `lyapunov` on a short run with one to three `--set`s and sometimes a control scheme.
fn set_line() -> impl Strategy<Value = Vec<String>> {
    (
        prop::collection::vec((set_key(), set_value()), 1..4),
        prop::option::of(prop::sample::select(
            SchemeKind::ALL.iter().map(|s| s.name()).collect::<Vec<_>>(),
        )),
        prop::sample::select(bundled_names()),
    )
        .prop_map(|(sets, scheme, preset)| {
            let mut a = strings(&[
                "lyapunov",
                "--preset",
                preset,
                "--periods",
                "5",
                "--transient",
                "2",
                "--json",
            ]);
            if let Some(s) = scheme {
                a.extend(strings(&["--control", s]));
            }
            for (k, v) in sets {
                a.push("--set".into());
                a.push(format!("{k}={v}"));
            }
            a
        })
}

#[test]
fn set_pairs_are_applied_or_refused() {
    let mut r = runner(cases());
    let lines = draw(&mut r, set_line(), cases());
    assert_no_failures("--set pairs", lines.len(), failures(&lines));
}

// ---------------------------------------------------------------------------------------------
// Flags of every subcommand

/// How a flag's value is drawn: valid values (cheap), edge values, hostile values.
#[derive(Clone, Copy)]
enum Val {
    Switch,
    /// A value from the list, or (1 in 3) a hostile word.
    Of(&'static [&'static str]),
    /// A file name in the scratch directory with this extension.
    File(&'static str),
}

use Val::{File, Of, Switch};

/// The flags every simulating subcommand has, with cheap valid values first.
const SIM_FLAGS: &[(&str, Val)] = &[
    (
        "--preset",
        Of(&[
            "chaos",
            "period-one",
            "control-delayed",
            "heavy-damping",
            "nosuch",
            "/nonexistent.toml",
        ]),
    ),
    (
        "--set",
        Of(&[
            "gamma=2.0",
            "d=0",
            "rho=1e3",
            "j22=1e6",
            "eta=1e300",
            "beta0=1e30",
            "control.tau_d=1e16",
            "c=-1",
            "nosuch=1",
        ]),
    ),
    ("--periods", Of(&["1", "5", "20", "0", "1e7", "1e12", "-3"])),
    ("--transient", Of(&["0", "2", "5", "1e12", "-1"])),
    (
        "--steps-per-period",
        Of(&[
            "20",
            "50",
            "200",
            "0",
            "1",
            "3",
            "1e9",
            "18446744073709551615",
        ]),
    ),
    ("--integrator", Of(&["rk4", "dopri", "euler"])),
    ("--threads", Of(&["1", "2", "0", "100000", "x"])),
    (
        "--control",
        Of(&[
            "none", "torque", "periodic", "delayed", "adaptive", "sliding", "bogus",
        ]),
    ),
];

/// Each subcommand: the flags it always gets (cheap values; the generator may override them),
/// and the flags of its own.
struct Sub {
    name: &'static [&'static str],
    sim: bool,
    base: &'static [(&'static str, &'static str)],
    flags: &'static [(&'static str, Val)],
}

const CHEAP: &[(&str, &str)] = &[("--periods", "5"), ("--transient", "2")];

const SUBS: &[Sub] = &[
    Sub {
        name: &["presets"],
        sim: false,
        base: &[],
        flags: &[("--json", Switch)],
    },
    Sub {
        name: &["simulate"],
        sim: true,
        base: CHEAP,
        flags: &[
            ("--every", Of(&["1", "10", "0", "-1", "1e12"])),
            ("--out", File("csv")),
            ("--json", Switch),
        ],
    },
    Sub {
        name: &["poincare"],
        sim: true,
        base: CHEAP,
        flags: &[
            ("--unwrapped", Switch),
            ("--out", File("csv")),
            ("--json", Switch),
        ],
    },
    Sub {
        name: &["spectrum"],
        sim: true,
        base: &[("--periods", "16"), ("--transient", "2")],
        flags: &[
            ("--samples-per-period", Of(&["4", "8", "0", "1", "1e9"])),
            ("--observable", Of(&["beta", "v", "auto", "x"])),
            ("--out", File("csv")),
            ("--json", Switch),
        ],
    },
    Sub {
        name: &["lyapunov"],
        sim: true,
        base: CHEAP,
        flags: &[
            ("--no-two-trajectory", Switch),
            ("--exponents", Of(&["1", "2", "4", "0", "1e6", "nan"])),
            ("--json", Switch),
        ],
    },
    Sub {
        name: &["stability"],
        sim: false,
        base: &[],
        flags: &[
            ("--preset", Of(&["chaos", "upright-spin", "nosuch"])),
            (
                "--set",
                Of(&["d=0", "gamma=0", "rho=1e200", "rho=nan", "a=1"]),
            ),
            ("--json", Switch),
            (
                "--chart",
                Of(&[
                    "rho:0:3:5,a:-1:0.9:5",
                    "j23:0:1:3,rho:0:2:3",
                    "rho:0:3:100000,a:-1:0.9:100000",
                    "x:0:1:5,a:0:1:5",
                    "rho:nan:3:5,a:0:1:5",
                    "rho:0:3:0,a:0:1:2",
                    "rho:0:3",
                    "",
                ]),
            ),
            ("--png", File("png")),
            ("--csv", File("csv")),
        ],
    },
    Sub {
        name: &["melnikov"],
        sim: true,
        base: CHEAP,
        flags: &[
            (
                "--eta",
                Of(&[
                    "1:3:5",
                    "0.5:1:2",
                    "1e8:1e9:3",
                    "1e15:1e16:3",
                    "0:0:1",
                    "nan:1:3",
                    "1:3:0",
                    "3:1:1000000000",
                ]),
            ),
            ("--json", Switch),
            ("--csv", File("csv")),
            ("--compare", Switch),
            ("--compare-eta", Of(&["1:2:2", "1:2:0", "1:2:1e9"])),
            ("--compare-gamma", Of(&["0:1:2", "0:1:0", "inf:1:2"])),
            ("--lambda-min", Of(&["0.01", "0", "-1", "nan"])),
        ],
    },
    Sub {
        name: &["orbit"],
        sim: true,
        base: &[("--periods", "20"), ("--transient", "20")],
        flags: &[
            ("--subharmonic", Of(&["1", "2", "0", "1000", "1e9"])),
            ("--harmonics", Of(&["2", "6", "0", "10000", "1e9"])),
            ("--guess", Of(&["from-simulation", "zero", "x"])),
            ("--rotation", Of(&["0", "1", "-1", "1e9", "nan"])),
            (
                "--continue",
                Of(&[
                    "gamma:1.9:1.85",
                    "gamma:1:1",
                    "nosuch:0:1",
                    "gamma:nan:1",
                    "gamma:0:1e308",
                ]),
            ),
            ("--step", Of(&["0.01", "0", "-1", "1e-300", "inf"])),
            ("--max-points", Of(&["3", "0", "1e9"])),
            ("--switch-at-pd", Switch),
            ("--json", Switch),
            ("--out", File("csv")),
        ],
    },
    Sub {
        name: &["control-scan"],
        sim: true,
        base: &[
            ("--periods", "5"),
            ("--transient", "2"),
            ("--scheme", "torque"),
            ("--param", "T0"),
            ("--from", "0"),
            ("--to", "1"),
            ("--count", "2"),
        ],
        flags: &[
            (
                "--scheme",
                Of(&[
                    "torque", "periodic", "delayed", "adaptive", "sliding", "none", "bogus",
                ]),
            ),
            (
                "--param",
                Of(&[
                    "T0", "K", "gamma", "beta0", "tau_d", "zeta", "lambda", "nosuch",
                ]),
            ),
            ("--from", Of(&["0", "0.1", "-0.2", "1e308", "nan"])),
            ("--to", Of(&["1", "0.3", "1e308", "-inf"])),
            (
                "--count",
                Of(&["1", "2", "3", "0", "1e7", "18446744073709551616"]),
            ),
            ("--out", File("csv")),
            (
                "--shard",
                Of(&["0/1", "1/3", "2/3", "3/3", "0/0", "1", "x/2"]),
            ),
            ("--shard-out", File("shard")),
            ("--json", Switch),
        ],
    },
    Sub {
        name: &["bifurcation"],
        sim: true,
        base: &[
            ("--periods", "5"),
            ("--transient", "2"),
            ("--param", "gamma"),
            ("--from", "1"),
            ("--to", "2"),
            ("--count", "3"),
        ],
        flags: &[
            (
                "--param",
                Of(&["gamma", "d", "rho", "c", "nosuch", "steps_per_period"]),
            ),
            ("--from", Of(&["0", "1", "-1", "1e308", "nan"])),
            ("--to", Of(&["1", "2", "inf", "1e308"])),
            ("--count", Of(&["1", "2", "3", "0", "10000000", "1e12"])),
            ("--observable", Of(&["beta", "v", "w"])),
            ("--follow", Switch),
            ("--fresh", Switch),
            ("--both-ways", Switch),
            ("--lyapunov", Switch),
            ("--out", File("csv")),
            ("--png", File("png")),
            ("--size", Of(&["64x48", "0x0", "100000x100000", "x"])),
            (
                "--shard",
                Of(&["0/1", "1/3", "2/3", "3/3", "0/0", "1", "x/2"]),
            ),
            ("--shard-out", File("shard")),
            ("--json", Switch),
            ("--quiet", Switch),
        ],
    },
    Sub {
        name: &["regime"],
        sim: true,
        base: &[
            ("--periods", "5"),
            ("--transient", "2"),
            ("--x", "gamma:1.8:2.4:2"),
            ("--y", "d:0:0.5:2"),
        ],
        flags: &[
            (
                "--x",
                Of(&[
                    "gamma:1.8:2.4:3",
                    "rho:0:1:2",
                    "gamma:1:2:0",
                    "gamma:1:2:100000",
                    "nosuch:0:1:2",
                    "gamma",
                ]),
            ),
            (
                "--y",
                Of(&["d:0:0.5:3", "c:0.1:0.2:2", "d:0:0.5:100000", "d:nan:1:2"]),
            ),
            ("--colour", Of(&["period", "lyapunov", "red"])),
            ("--png", File("png")),
            ("--csv", File("csv")),
            ("--size", Of(&["64x48", "0x0", "100000x100000"])),
            (
                "--shard",
                Of(&["0/1", "1/3", "2/3", "3/3", "0/0", "1", "x/2"]),
            ),
            ("--shard-out", File("shard")),
            ("--json", Switch),
            ("--quiet", Switch),
        ],
    },
    Sub {
        name: &["basins"],
        sim: true,
        base: &[("--grid", "8x8"), ("--transient", "5"), ("--periods", "5")],
        flags: &[
            (
                "--grid",
                Of(&["6x6", "10x8", "0x0", "5000x5000", "1x1", "x"]),
            ),
            (
                "--window",
                Of(&[
                    "-pi:pi:-3:3",
                    "0:1:0:1",
                    "1:0:0:1",
                    "nan:1:0:1",
                    "0:100:0:1",
                ]),
            ),
            ("--context-v", Of(&["-5:5", "5:-5", "nan:1"])),
            ("--context-grid", Of(&["10x10", "0x0", "100000x100000"])),
            ("--node-steps", Of(&["20", "100", "0", "1e9"])),
            ("--refine", Switch),
            ("--no-settle", Switch),
            ("--check", Of(&["0", "5", "1e9"])),
            ("--seed", Of(&["1", "7", "-1", "18446744073709551616"])),
            ("--csv", File("csv")),
            (
                "--shard",
                Of(&["0/1", "1/3", "2/3", "3/3", "0/0", "1", "x/2"]),
            ),
            ("--shard-out", File("shard")),
            ("--json", Switch),
        ],
    },
    Sub {
        name: &["bench", "sweep"],
        sim: false,
        base: &[("--count", "2"), ("--threads", "1")],
        flags: &[
            ("--count", Of(&["1", "2", "0", "1e9", "-1"])),
            ("--threads", Of(&["1", "2", "0", "100000"])),
            ("--repeat", Of(&["1", "0", "1e9"])),
            ("--out", File("csv")),
            ("--json", Switch),
        ],
    },
];

/// A command line of `sub`: its base flags, then one to four of its flags (a flag drawn twice
/// keeps the last value), each once.
fn flag_line(sub: &'static Sub, dir: PathBuf) -> impl Strategy<Value = Vec<String>> {
    let table: Vec<(&'static str, Val)> = if sub.sim {
        SIM_FLAGS.iter().chain(sub.flags).copied().collect()
    } else {
        sub.flags.to_vec()
    };
    let picks = prop::collection::vec(
        (
            0..table.len(),
            any::<prop::sample::Index>(),
            0..3u8,
            prop::sample::select(hostile_words()),
        ),
        1..5,
    );
    picks.prop_map(move |picks| {
        let mut chosen: Vec<(String, Option<String>)> = sub
            .base
            .iter()
            .map(|(f, v)| (f.to_string(), Some(v.to_string())))
            .collect();
        for (i, (which, index, hostile, word)) in picks.into_iter().enumerate() {
            let (name, val) = table[which];
            let value = match val {
                Switch => None,
                Of(_) if hostile == 0 => Some(word),
                Of(list) => Some(index.get(list).to_string()),
                File(ext) => Some(dir.join(format!("f{i}.{ext}")).display().to_string()),
            };
            chosen.retain(|(f, _)| f != name);
            chosen.push((name.to_string(), value));
        }
        let mut a = strings(sub.name);
        for (f, v) in chosen {
            a.push(f);
            a.extend(v);
        }
        a
    })
}

#[test]
fn flags_of_every_subcommand_are_handled() {
    let dir = scratch("flags");
    let mut r = runner(cases());
    // every subcommand gets its share of the cases, at least two
    let per = (cases() / SUBS.len() as u32).max(2);
    let lines: Vec<Vec<String>> = SUBS
        .iter()
        .flat_map(|s| draw(&mut r, flag_line(s, dir.clone()), per))
        .collect();
    let f = failures(&lines);
    let _ = std::fs::remove_dir_all(&dir);
    assert_no_failures("subcommand flags", lines.len(), f);
}

// ---------------------------------------------------------------------------------------------
// The hardening probe

/// What a probe line must do.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Expect {
    /// Exit 0 with valid output.
    Accepted,
    /// Exit 0 with valid output, or 1 (one line) or 2 (usage): the oracle holds.
    Handled,
}

use Expect::{Accepted, Handled};

/// The fixed command lines of the hardening probe (each once aborted, panicked, hung or printed
/// nonsense) and what each must give: handled (exit 0 with valid output, or a one-line refusal)
/// or accepted (exit 0).
const REGRESSIONS: &[(&str, Expect)] = &[
    ("spectrum --periods 1e8", Handled),
    ("simulate --periods 1e7 --json", Handled),
    ("bifurcation --param gamma --from 1 --to 2 --periods 1e12 --count 3", Handled),
    ("regime --x gamma:1.8:2.4:3 --y d:0:0.5:3 --periods 1e12", Handled),
    ("melnikov --set d=0 --eta 1e8:1e9:3", Handled),
    ("melnikov --set d=0 --eta 1e15:1e16:3", Handled),
    ("stability --chart rho:0:3:100000,a:-1:0.9:100000", Handled),
    ("bifurcation --param gamma --from 1 --to 2 --count 10000000", Handled),
    ("lyapunov --set gamma=1e6 --json", Handled),
    ("lyapunov --set rho=1e3 --json", Handled),
    ("lyapunov --set j22=1e6 --json", Handled),
    ("lyapunov --periods 0 --json", Handled),
    ("lyapunov --periods 1 --json", Handled),
    ("lyapunov --set beta0=1e30", Handled),
    ("lyapunov --set eta=1e300 --json", Handled),
    ("lyapunov --preset period-one --control torque --periods 20 --transient 5", Accepted),
    ("stability --set rho=1e200", Handled),
    ("simulate --every 0", Handled),
    ("spectrum --samples-per-period 0", Handled),
    (
        "control-scan --scheme torque --param T0 --from 1 --to 1",
        Handled),
    ("control-scan --scheme torque --param T0 --from 0 --to 1e308 --count 3", Handled),
    (
        "control-scan --scheme delayed --param K --from 0 --to 0.3 --count 2 --set control.tau_d=3",
        Accepted),
    ("lyapunov --set steps_per_period=3 --steps-per-period 100", Accepted),
    ("orbit --harmonics 100000", Handled),
    ("orbit --subharmonic 1000", Handled),
    ("basins --grid 50000x50000", Handled),
    ("lyapunov --set control.tau_d=1e16 --control delayed", Handled),
    ("control-scan --periods 5 --transient 2 --scheme torque --param T0 --from 0 --to 1 --count 2 --steps-per-period 1e9 --json", Handled),
    ("bench sweep --repeat 1 --count 1 --threads 100000", Handled),
    ("regime --x gamma:1.8:2.4:3 --y d:0:0.5:3 --steps-per-period 1e6 --max-memory 1G", Handled),
    // found by the 10 000-case run: the simulated guess of an orbit had no time estimate
    ("orbit --periods 20 --transient 1e12", Handled),
    ("orbit --periods 20 --switch-at-pd --steps-per-period 50 --transient 1e12", Handled),
];

/// The probe's commands whose JSON or CSV goes to standard output: with it on /dev/full they
/// exit 1 saying "cannot write to standard output".
const TO_DEV_FULL: &[&str] = &[
    "presets --json",
    "simulate --periods 5 --transient 2",
    "simulate --periods 5 --transient 2 --json",
    "poincare --periods 5 --transient 2",
    "poincare --periods 5 --transient 2 --json",
    "spectrum --periods 16 --transient 2",
    "spectrum --periods 16 --transient 2 --json",
    "lyapunov --periods 5 --transient 2 --json",
    "stability --json",
    "stability --chart rho:0:3:3,a:-1:0.9:3",
    "melnikov --set d=0 --json",
    "orbit --periods 20 --transient 20 --json",
    "control-scan --scheme torque --param T0 --from 0 --to 1 --count 2 --periods 5 --transient 2",
    "control-scan --scheme torque --param T0 --from 0 --to 1 --count 2 --periods 5 --transient 2 --json",
    "bifurcation --param gamma --from 1 --to 2 --count 2 --periods 5 --transient 2 --quiet",
    "bifurcation --param gamma --from 1 --to 2 --count 2 --periods 5 --transient 2 --json --quiet",
    "regime --x gamma:1.8:2.4:2 --y d:0:0.5:2 --periods 5 --transient 2 --json --quiet",
    "basins --grid 6x6 --periods 5 --transient 5 --json",
    "bench sweep --count 1 --threads 1 --json",
];

fn words(line: &str) -> Vec<String> {
    line.split_whitespace().map(str::to_string).collect()
}

/// The probe line's failure, if any.
fn probe(line: &str, expect: Expect) -> Option<String> {
    let args = words(line);
    let o = run(&args, Stdout::Pipe);
    let fail = |e: String| Some(format!("pendulab {line} ({:.1} s): {e}", o.seconds));
    if let Err(e) = oracle(&args, &o) {
        return fail(e);
    }
    let code = o.status.and_then(|s| s.code());
    match (expect, code) {
        (Accepted, Some(0)) | (Handled, _) => {}
        (_, c) => {
            return fail(format!(
                "expected {expect:?}, exit {c:?}: {}",
                first_line(&o.stderr)
            ))
        }
    }
    // a stabilised period-one orbit is not chaotic: λ1 < 0
    if line.contains("--preset period-one --control torque") && o.stdout.contains("chaotic") {
        return fail(format!("called chaotic:\n{}", o.stdout));
    }
    None
}

/// The failure of a probe line with standard output on /dev/full, if any.
fn probe_dev_full(line: &str) -> Option<String> {
    let args = words(line);
    let o = run(&args, Stdout::DevFull);
    let code = o.status.and_then(|s| s.code());
    let err = o.stderr.trim_end();
    let ok = code == Some(1)
        && err.lines().count() == 1
        && err.starts_with("pendulab: ")
        && err.contains("cannot write to standard output");
    (!ok).then(|| format!("pendulab {line} > /dev/full: exit {code:?}: {err:?}"))
}

#[test]
fn the_hardening_probe_passes() {
    let f: Vec<String> = REGRESSIONS
        .iter()
        .filter_map(|(line, expect)| probe(line, *expect))
        .chain(TO_DEV_FULL.iter().filter_map(|line| probe_dev_full(line)))
        .collect();
    let n = REGRESSIONS.len() + TO_DEV_FULL.len();
    assert_no_failures("hardening probe", n, f);
}

// ---------------------------------------------------------------------------------------------
// The oracle judges as documented

#[test]
fn the_oracle_flags_what_it_should() {
    let json = |s: &str| check_json(s);
    assert!(json(r#"{"a": 1, "b": [1, 2]}"#).is_ok());
    assert!(json(r#"{"a": null, "a_reason": "diverged"}"#).is_ok());
    assert!(json(r#"{"a": [1, null], "reason": "short run"}"#).is_ok());
    assert!(json(r#"{"a": null}"#).is_err());
    assert!(json(r#"{"x": {"a": [null]}}"#).is_err());
    assert!(json(r#"{"a": null, "a_reason": null}"#).is_err());
    assert!(json("not json").is_err());
    assert!(json(r#"{"a": 1e400}"#).is_err());
    assert!(check_csv("t", "tau,beta\n0,1\n").is_ok());
    assert!(check_csv("t", "tau,beta\n0,NaN\n").is_err());
    assert!(check_csv("t", "tau,beta\n0,-inf\n").is_err());
    assert!(check_csv("t", "λ1 = inf\n").is_ok());
}
