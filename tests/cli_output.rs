//! Where the command line writes: a full disk or a closed pipe on standard output, output paths
//! and formats checked before the work, error messages that stay on one line.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn pendulab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args(args)
        .output()
        .expect("run pendulab")
}

/// Wait for `child` at most `limit`; a run still going then is killed and the test fails.
fn wait_within(mut child: Child, limit: Duration, what: &str) -> Output {
    let start = Instant::now();
    while child.try_wait().expect("poll pendulab").is_none() {
        if start.elapsed() > limit {
            child.kill().expect("kill pendulab");
            panic!("{what}: still running after {limit:?}: the check did not come first");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("collect pendulab")
}

/// A fresh directory for this test's files.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir =
        std::env::temp_dir().join(format!("pendulab-cli-output-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create a scratch directory");
    dir
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Every subcommand that prints, on small workloads.
#[cfg(target_os = "linux")]
const PRINTING: &[&str] = &[
    "presets",
    "lyapunov --periods 5 --transient 5",
    "bifurcation --param gamma --from 1.8 --to 1.9 --count 3 --periods 3 --transient 3 --json",
    "regime --x gamma:1.8:2:2 --y d:0:0.1:2 --periods 3 --transient 3",
    "basins --grid 10x10",
    "orbit --transient 20",
    "melnikov --set d=0 --eta 0.5:1:3",
    "stability",
    "spectrum --periods 8 --transient 2 --json",
    "simulate --periods 1 --transient 0 --json",
    "simulate --periods 1 --transient 0",
];

#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_on_standard_output_is_one_line_and_exit_1() {
    for command in PRINTING {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .expect("open /dev/full");
        let out = Command::new(env!("CARGO_BIN_EXE_pendulab"))
            .args(command.split(' '))
            .stdout(full)
            .output()
            .expect("run pendulab");
        assert_eq!(
            stderr(&out),
            "pendulab: cannot write to standard output: No space left on device (os error 28)\n",
            "{command}"
        );
        assert_eq!(out.status.code(), Some(1), "{command}");
    }
}

#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_the_run_quietly() {
    use std::os::unix::process::ExitStatusExt;
    let mut child = Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args([
            "simulate",
            "--periods",
            "2000",
            "--transient",
            "0",
            "--no-header",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start pendulab");
    let mut first = String::new();
    BufReader::new(child.stdout.take().expect("stdout"))
        .read_line(&mut first)
        .expect("read the header");
    assert_eq!(first, "tau,beta,v\n");
    // the reader is dropped here: the pipe is closed with most of the output unwritten
    let out = wait_within(child, Duration::from_secs(120), "simulate | head -1");
    assert_eq!(stderr(&out), "", "a closed pipe prints nothing");
    let quiet = out.status.signal() == Some(libc::SIGPIPE) || out.status.code() == Some(0);
    assert!(quiet, "{:?}", out.status);
}

#[test]
fn image_names_must_match_their_format() {
    let dir = scratch("ext");
    let png = dir.join("bif.png").to_string_lossy().into_owned();
    let txt = dir.join("bif.txt").to_string_lossy().into_owned();
    let sweep: Vec<&str> = "bifurcation --param gamma --from 1.8 --to 1.9 --count 3"
        .split(' ')
        .collect();
    let out = pendulab(&[&sweep[..], &["--svg", &png]].concat());
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        stderr(&out),
        format!("pendulab: --svg {png}: an SVG image's name must end in .svg\n")
    );
    let out = pendulab(&[&sweep[..], &["--png", &txt]].concat());
    assert_eq!(
        stderr(&out),
        format!("pendulab: --png {txt}: a PNG image's name must end in .png\n")
    );
    let out = pendulab(&[
        "stability",
        "--chart",
        "rho:0:3:4,a:-1:0.9:4",
        "--png",
        &txt,
    ]);
    assert_eq!(
        stderr(&out),
        format!("pendulab: --png {txt}: a PNG image's name must end in .png\n")
    );
    let out = pendulab(&[
        "regime",
        "--x",
        "gamma:1.8:2:2",
        "--y",
        "d:0:0.1:2",
        "--png",
        &txt,
    ]);
    assert_eq!(
        stderr(&out),
        format!("pendulab: --png {txt}: an image's name must end in .png (or .svg for SVG)\n")
    );
    assert!(!std::path::Path::new(&png).exists() && !std::path::Path::new(&txt).exists());
}

#[test]
fn output_paths_are_checked_before_a_long_run() {
    // each run would take many minutes; a bad output path must stop it at once
    let runs = [
        (
            "bifurcation --param gamma --from 1.8 --to 2.2 --count 100000 --periods 100000",
            "--png",
            "out.png",
        ),
        (
            "regime --x gamma:1.8:2.4:1000 --y d:0:0.5:1000 --periods 100000",
            "--csv",
            "out.csv",
        ),
        ("basins --grid 4000x4000", "--png", "out.png"),
        (
            "melnikov --set d=0 --compare --compare-eta 0.5:4:400 --periods 100000",
            "--compare-csv",
            "out.csv",
        ),
        ("simulate --periods 100000000", "--out", "out.csv"),
        (
            "orbit --continue gamma:1.9:1.4 --max-points 100000",
            "--png",
            "out.svg",
        ),
    ];
    for (command, flag, file) in runs {
        let path = format!("/nonexistent-dir/{file}");
        let mut args: Vec<&str> = command.split(' ').collect();
        args.extend([flag, path.as_str()]);
        let message =
            format!("cannot create {path} ({flag}): the directory /nonexistent-dir does not exist");
        let child = Command::new(env!("CARGO_BIN_EXE_pendulab"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start pendulab");
        let out = wait_within(child, Duration::from_secs(30), &args.join(" "));
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        assert_eq!(stderr(&out), format!("pendulab: {message}\n"), "{args:?}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}

#[test]
fn a_directory_or_a_repeated_file_is_refused() {
    let dir = scratch("dirs");
    let d = dir.to_string_lossy().into_owned();
    let out = pendulab(&["simulate", "--periods", "1", "--out", &d]);
    assert_eq!(
        stderr(&out),
        format!("pendulab: --out {d}: is a directory\n")
    );
    let same = dir.join("m.csv").to_string_lossy().into_owned();
    let out = pendulab(&[
        "melnikov",
        "--set",
        "d=0",
        "--csv",
        &same,
        "--compare-csv",
        &same,
    ]);
    assert_eq!(
        stderr(&out),
        format!("pendulab: --compare-csv {same}: the same file is already given to --csv\n")
    );
}

#[test]
fn the_check_neither_creates_nor_truncates_a_file() {
    let dir = scratch("keep");
    let kept = dir.join("kept.csv");
    std::fs::write(&kept, "old\n").expect("write");
    let new = dir.join("new.csv");
    // the run fails after the check: the old file is intact, no new file is left behind
    for path in [&kept, &new] {
        let out = pendulab(&[
            "simulate",
            "--set",
            "gamma=-1",
            "--out",
            &path.to_string_lossy(),
        ]);
        assert_eq!(out.status.code(), Some(1));
        assert_eq!(stderr(&out), "pendulab: gamma must be >= 0, got -1\n");
    }
    assert_eq!(std::fs::read_to_string(&kept).expect("read"), "old\n");
    assert!(!new.exists());
    // a run that succeeds writes the file and says so
    let out = pendulab(&[
        "simulate",
        "--periods",
        "1",
        "--transient",
        "0",
        "--every",
        "100",
        "--no-header",
        "--out",
        &new.to_string_lossy(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(stderr(&out), format!("wrote {}\n", new.display()));
    let text = std::fs::read_to_string(&new).expect("read");
    assert!(text.starts_with("tau,beta,v\n"), "{text}");
    assert_eq!(text.lines().count(), 4, "{text}");
}

#[test]
fn a_newline_in_a_value_stays_on_the_message_line() {
    let out = pendulab(&["lyapunov", "--set", "gamma=1\n2"]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        stderr(&out),
        "pendulab: --set gamma=1\\n2: '1\\n2' is not a number\n"
    );
    let out = pendulab(&["lyapunov", "--preset", "no\nsuch.toml"]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(err.contains("no\\nsuch.toml"), "{err}");
    assert_eq!(err.matches('\n').count(), 1, "{err}");
    let out = pendulab(&["simulate", "--out", "/nonexistent-dir/a\nb.csv"]);
    let err = stderr(&out);
    assert!(err.contains("a\\nb.csv"), "{err}");
    assert_eq!(err.matches('\n').count(), 1, "{err}");
}

#[test]
fn tiny_and_huge_numbers_in_messages_are_short() {
    for (value, shown) in [("-1e300", "-1e300"), ("-1e-300", "-1e-300"), ("-1", "-1")] {
        let out = pendulab(&["lyapunov", "--set", &format!("gamma={value}")]);
        assert_eq!(out.status.code(), Some(1));
        assert_eq!(
            stderr(&out),
            format!("pendulab: gamma must be >= 0, got {shown}\n")
        );
    }
    let out = pendulab(&["orbit", "--continue", "gamma:1.9:1.4", "--step=-1e300"]);
    assert_eq!(stderr(&out), "pendulab: --step must be > 0, got -1e300\n");
}

#[test]
fn completions_and_the_manual_page_list_the_subcommands() {
    let out = pendulab(&["completions", "bash"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    for word in [
        "pendulab",
        "simulate",
        "control-scan",
        "--no-header",
        "--caption",
    ] {
        assert!(text.contains(word), "bash completion without {word}");
    }
    let out = pendulab(&["completions", "tcsh"]);
    assert_eq!(out.status.code(), Some(2));
    let out = pendulab(&["man"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.starts_with(".ie") || text.contains(".TH pendulab"),
        "{text}"
    );
    assert!(text.contains("lyapunov"));
}
