//! The dashboard's command line without a terminal: bare `pendulab` and `pendulab tui` refuse
//! cleanly (message, help, non-zero exit, nothing on stdout) instead of hanging or writing
//! escape sequences into a pipe.

use std::process::{Command, Stdio};

fn pendulab(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pendulab"))
        // an empty configuration, never the user's own
        .env("PENDULAB_CONFIG", "/dev/null")
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .output()
        .unwrap()
}

#[test]
fn bare_pendulab_without_a_terminal_prints_help_and_fails() {
    let out = pendulab(&[]);
    assert!(!out.status.success());
    assert!(out.stdout.is_empty(), "nothing may go to the pipe");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("standard output is not a terminal"), "{err}");
    assert!(err.contains("Usage: pendulab"), "the help follows: {err}");
    assert!(!err.contains('\x1b'), "no escape sequences");
}

#[test]
fn tui_subcommand_without_a_terminal_fails_with_a_message() {
    let out = pendulab(&["tui", "--preset", "period-doubling"]);
    assert!(!out.status.success());
    assert!(out.stdout.is_empty());
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a terminal"));
    // bad input is reported before anything else
    let out = pendulab(&["tui", "--set", "gama=2"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown key 'gama'"));
    let out = pendulab(&["tui", "--fps", "0"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--fps"));
}

#[test]
fn tui_help_has_an_example() {
    let out = pendulab(&["tui", "--help"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("Example:\n  pendulab tui"), "{text}");
    assert!(
        !text.contains("--bench"),
        "the measurement flag stays hidden"
    );
}
