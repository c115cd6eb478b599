//! The console examples of the documentation are true: every fenced block of README.md and
//! docs/*.md with lines `$ pendulab …` is run, each command followed by the output the page
//! shows, and the two are compared after filters for what differs between machines (the
//! version, durations, timings, speed ratios, memory sizes, core and thread counts, shard
//! hashes). Blocks marked `console` in README.md and every chapter of docs/ must match (a
//! failing test), in a directory holding the files they read (`bad.toml`); the `tui --bench`
//! report of docs/tui.md, which needs a terminal, is run in a pseudo-terminal and compared
//! with every number hidden; the ignored test runs the blocks of any other fence and lists
//! every one that differs.

#[cfg(unix)]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

/// One example: the page, the line of the command, the command and the output shown.
#[derive(Debug, Clone)]
struct Example {
    page: String,
    line: usize,
    command: String,
    shown: String,
    checked: bool,
}

/// The pages whose `console` blocks are checked.
const CHECKED_PAGES: &[&str] = &[
    "README.md",
    "docs/analytic.md",
    "docs/architecture.md",
    "docs/basins.md",
    "docs/cluster.md",
    "docs/control.md",
    "docs/model.md",
    "docs/output.md",
    "docs/periodic.md",
    "docs/sweep.md",
    "docs/testing.md",
    "docs/tui.md",
];

fn pages() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = vec![root.join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("docs/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    out.extend(docs);
    out
}

/// The examples of one page.
fn examples(path: &Path) -> Vec<Example> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let page = path
        .strip_prefix(root)
        .unwrap_or(path)
        .to_string_lossy()
        .into_owned();
    let text = std::fs::read_to_string(path).expect("read page");
    let mut out = Vec::new();
    let mut block: Option<(bool, Vec<(usize, String)>)> = None;
    for (i, line) in text.lines().enumerate() {
        if let Some(info) = line.trim_start().strip_prefix("```") {
            match block.take() {
                None => block = Some((info.trim() == "console", Vec::new())),
                Some((console, lines)) => {
                    let checked = console && CHECKED_PAGES.contains(&page.as_str());
                    out.extend(split(&page, checked, &lines));
                }
            }
            continue;
        }
        if let Some((_, lines)) = block.as_mut() {
            lines.push((i + 1, line.to_string()));
        }
    }
    out
}

/// The commands of a block with the output under each.
fn split(page: &str, checked: bool, lines: &[(usize, String)]) -> Vec<Example> {
    let mut out: Vec<Example> = Vec::new();
    // a block is an example when one of its commands runs pendulab; then every `$ ` line is
    // run (a `mkdir` or a loop prepares or drives the next)
    if !lines
        .iter()
        .any(|(_, l)| l.starts_with("$ ") && l.contains("pendulab "))
    {
        return out;
    }
    let mut in_example = false;
    // a command continued over lines ending in `\` is one command
    let mut joined: Vec<(usize, String)> = Vec::new();
    let mut open = false;
    for (n, l) in lines {
        match joined.last_mut() {
            Some((_, last)) if open => {
                last.pop();
                last.push_str(l.trim_start());
            }
            _ => joined.push((*n, l.clone())),
        }
        open = l.starts_with("$ ") && l.ends_with('\\') || open && l.ends_with('\\');
    }
    for (n, l) in &joined {
        if let Some(cmd) = l.strip_prefix("$ ") {
            in_example = true;
            {
                out.push(Example {
                    page: page.into(),
                    line: *n,
                    command: strip_comment(cmd),
                    shown: String::new(),
                    checked,
                });
            }
        } else if in_example {
            if let Some(e) = out.last_mut() {
                e.shown.push_str(l);
                e.shown.push('\n');
            }
        }
    }
    out
}

/// A command without its trailing `# comment` (two spaces or more before the `#`).
fn strip_comment(cmd: &str) -> String {
    match cmd.find("  #") {
        Some(i) => cmd[..i].trim_end().to_string(),
        None => cmd.trim_end().to_string(),
    }
}

/// Words that follow a number which differs between machines or runs.
const UNITS: &[&str] = &[
    "s", "ms", "µs", "min", "h", "GB", "MB", "KB", "TB", "GiB", "MiB", "cores", "core", "threads",
];

/// The units of a duration, all shown as `s` after the filter.
const TIME_UNITS: &[&str] = &["s", "ms", "µs", "min", "h"];

/// Whether a word is a speed ratio (`2.4x`, `1.9x;`), which differs between runs.
fn is_ratio(w: &str) -> bool {
    w.trim_end_matches([',', ';', ')'])
        .strip_suffix('x')
        .is_some_and(|n| n.parse::<f64>().is_ok())
}

/// Whether a word is a hash of 8 or 16 hex digits with a letter among them (a shard file's,
/// which changes with the version).
fn is_hash(w: &str) -> bool {
    (w.len() == 8 || w.len() == 16)
        && w.chars().all(|c| c.is_ascii_hexdigit())
        && w.chars().any(|c| c.is_ascii_alphabetic())
}

/// The text with the version, durations, sizes, core counts and hashes replaced by
/// placeholders, trailing spaces and blank lines at the end removed.
fn filter(text: &str) -> String {
    let version = env!("CARGO_PKG_VERSION");
    let mut lines: Vec<String> = text
        .replace(version, "[VERSION]")
        .lines()
        .map(|l| {
            let l = l
                .split('-')
                .map(|w| if is_hash(w) { "[HASH]" } else { w })
                .collect::<Vec<_>>()
                .join("-");
            // a line of timings (`time: 12.2 s (node images 10.6, sorting 0.04, …)`) differs
            // in every number
            let timings = l.starts_with("time: ");
            let words: Vec<&str> = l.split(' ').collect();
            let mut out: Vec<String> = Vec::with_capacity(words.len());
            for (i, w) in words.iter().enumerate() {
                let next = words
                    .get(i + 1)
                    .map(|n| n.trim_end_matches([',', ')', ';', '.', ':']));
                let number = w.trim_start_matches(['(', '~']).parse::<f64>().is_ok();
                let core = w.trim_start_matches('(').trim_end_matches([',', ')']);
                if timings && core.parse::<f64>().is_ok() {
                    out.push(w.replacen(core, "[N]", 1));
                } else if is_ratio(w) {
                    out.push(w.replacen(core.trim_end_matches([';', 'x']), "[N]", 1));
                } else if number && next.is_some_and(|n| UNITS.contains(&n)) {
                    out.push("[N]".into());
                } else if i > 0
                    && out.last().is_some_and(|l| l == "[N]")
                    && TIME_UNITS.contains(&w.trim_end_matches([',', ')', ';', '.', ':']))
                {
                    // a duration's unit follows its size (1.5 min on one machine, 50 s on
                    // another): every one reads `s`
                    let unit = w.trim_end_matches([',', ')', ';', '.', ':']);
                    out.push(w.replacen(unit, "s", 1));
                } else {
                    out.push((*w).to_string());
                }
            }
            out.join(" ").trim_end().to_string()
        })
        .collect();
    while lines.last().is_some_and(String::is_empty) {
        lines.pop();
    }
    lines.join("\n")
}

/// Run an example's command in `dir` (its standard error merged into its output) and return
/// what it printed.
fn run(example: &Example, dir: &Path) -> String {
    let bin = Path::new(env!("CARGO_BIN_EXE_pendulab"));
    let path = format!(
        "{}:{}",
        bin.parent().expect("bin dir").display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!("{{ {} ; }} 2>&1", example.command))
        .env("PATH", path)
        .current_dir(dir)
        .output()
        .expect("run sh");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pendulab-docs-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch");
    dir
}

/// Run `examples` and describe each one whose output differs.
fn differences(examples: &[Example], dir: &Path) -> Vec<String> {
    let mut bad = Vec::new();
    for e in examples {
        let got = filter(&run(e, dir));
        let want = filter(&e.shown);
        if got != want {
            bad.push(format!(
                "{}:{}: $ {}\n--- the page shows\n{want}\n--- the command prints\n{got}\n",
                e.page, e.line, e.command
            ));
        }
    }
    bad
}

#[test]
fn the_checked_console_examples_print_what_the_pages_show() {
    let all: Vec<Example> = pages().iter().flat_map(|p| examples(p)).collect();
    let checked: Vec<Example> = all.into_iter().filter(|e| e.checked).collect();
    assert!(
        checked.len() >= 10,
        "only {} checked examples",
        checked.len()
    );
    let dir = scratch("checked");
    prepare(&dir);
    let bad = differences(&checked, &dir);
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// The files the examples read, written into the directory they run in: `bad.toml` of
/// docs/control.md, the `control-delayed` preset without its `start` line and with K = nan
/// (on line 18, as the page says).
fn prepare(dir: &Path) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let preset = std::fs::read_to_string(root.join("presets/control-delayed.toml"))
        .expect("the control-delayed preset");
    let bad: Vec<String> = preset
        .lines()
        .filter(|l| !l.starts_with("start = "))
        .map(|l| {
            if l.starts_with("K = ") {
                "K = nan".to_string()
            } else {
                l.to_string()
            }
        })
        .collect();
    assert_eq!(
        bad.iter().position(|l| l == "K = nan"),
        Some(17),
        "K on line 18"
    );
    std::fs::write(dir.join("bad.toml"), bad.join("\n") + "\n").expect("write bad.toml");
}

/// Every number of a timing report replaced by `[N]` (`29022 periods/s (5.80M steps/s) over
/// 8.2 s` reads `[N] periods/s ([N]M steps/s) over [N] s`): what is left is the report's form.
fn timing_filter(text: &str) -> String {
    let mut out = String::new();
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if c.is_ascii_digit() {
            while chars
                .peek()
                .is_some_and(|d| d.is_ascii_digit() || *d == '.')
            {
                chars.next();
            }
            out.push_str("[N]");
        } else {
            out.push(c);
        }
    }
    out.lines()
        .map(str::trim_end)
        .collect::<Vec<_>>()
        .join("\n")
        .trim_end()
        .to_string()
}

/// The `tui --bench` report of docs/tui.md is what the dashboard prints: each of the page's runs
/// is the same command, run here once in a pseudo-terminal (the dashboard needs one) for one
/// second instead of eight (the report's form does not depend on it; its figures are timings,
/// hidden by [`timing_filter`]).
#[cfg(unix)]
#[test]
fn the_tui_bench_report_of_the_page_is_what_the_dashboard_prints() {
    use common::pty::{rfind, stderr_of, wait_exit, Pty, LEAVE_ALTERNATE};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let runs: Vec<Example> = examples(&root.join("docs/tui.md"))
        .into_iter()
        .filter(|e| e.command.starts_with("pendulab tui --bench"))
        .collect();
    assert!(!runs.is_empty(), "no tui --bench example in docs/tui.md");
    let command = &runs[0].command;
    assert!(runs.iter().all(|e| &e.command == command), "{runs:?}");
    let shown = timing_filter(&runs[0].shown);
    for e in &runs[1..] {
        assert_eq!(timing_filter(&e.shown), shown, "docs/tui.md:{}", e.line);
    }
    let line = command
        .strip_prefix("pendulab ")
        .expect("a pendulab command")
        .replace("--bench-seconds 8", "--bench-seconds 1");
    let args: Vec<&str> = line.split(' ').collect();
    let pty = Pty::open();
    let mut child = pty.spawn(&args, "xterm-256color");
    let mut out = Vec::new();
    let status = wait_exit(&pty, &mut child, &mut out).expect("tui --bench did not end");
    assert!(status.success(), "{}", stderr_of(&mut child));
    // the report follows the dashboard's screen
    let after = rfind(&out, LEAVE_ALTERNATE).expect("the dashboard ran") + LEAVE_ALTERNATE.len();
    let text = String::from_utf8_lossy(&out[after..])
        .replace("\x1b[?25h", "")
        .replace('\r', "");
    assert_eq!(timing_filter(&text), shown);
}

#[test]
#[ignore = "runs every console example of every chapter (several minutes); lists the blocks that differ"]
fn every_console_example_elsewhere() {
    let others: Vec<Example> = pages()
        .iter()
        .flat_map(|p| examples(p))
        .filter(|e| !e.checked)
        .collect();
    let bad = differences(&others, &scratch("others"));
    for b in &bad {
        eprintln!("{b}");
    }
    eprintln!("{} of {} examples differ", bad.len(), others.len());
    assert!(bad.is_empty());
}

#[test]
fn the_timing_filter_keeps_the_words_of_a_report() {
    assert_eq!(
        timing_filter("integrator in the TUI  29022 periods/s (5.80M steps/s) over 8.2 s\n"),
        "integrator in the TUI  [N] periods/s ([N]M steps/s) over [N] s"
    );
}

#[test]
fn the_filter_hides_only_what_differs_between_machines() {
    assert_eq!(
        filter("took 0.21 s on 2 cores, limit 12 GB (about 8 min)\n\n"),
        "took [N] s on [N] cores, limit [N] GB (about [N] s)"
    );
    assert_eq!(filter("λ1 = +0.216538 ± 1.2e-2"), "λ1 = +0.216538 ± 1.2e-2");
    assert_eq!(
        filter("bench (2 threads): ratio 1.9x; CPU ratio 2.3x"),
        "bench [N] threads): ratio [N]x; CPU ratio [N]x"
    );
    assert_eq!(
        filter("time: 3.167 s (node images 2.806, sorting 0.002)"),
        "time: [N] s (node images [N], sorting [N])"
    );
    assert_eq!(
        filter("wrote shards/regime-0123456789abcdef-0-of-4.shard"),
        "wrote shards/regime-[HASH]-0-of-4.shard"
    );
    assert_eq!(
        filter(&format!(
            "# pendulab {} command=x",
            env!("CARGO_PKG_VERSION")
        )),
        "# pendulab [VERSION] command=x"
    );
}
