//! The `pendulab` binary: parse arguments, dispatch, report errors.
//!
//! Exit status: 0 on success, 1 for bad input or a failed run, 2 for a usage error (clap's own
//! for the command lines it rejects, [`pendulab::Error::exit_code`] for the rest).

use clap::{CommandFactory, Parser};
use pendulab::cli::{tui::TuiArgs, Cli, Command};
use pendulab::tui::launch::{self, LaunchArgs};

fn main() {
    // Behave like other Unix filters when the reader of our output goes away (`| head`):
    // end quietly instead of failing to print.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    if !(std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")) {
        eprintln!(
            "pendulab: this build uses AVX2 and FMA (target-cpu=x86-64-v3, set in \
             .cargo/config.toml) but this CPU lacks them; rebuild with\n  \
             RUSTFLAGS=\"-C target-cpu=x86-64\" cargo build --release"
        );
        std::process::exit(1);
    }
    let cli = Cli::parse();
    pendulab::cli::budget::set_max_memory(cli.max_memory);
    pendulab::cli::budget::set_max_time(cli.max_time);
    if let Err(e) = pendulab::cli::set_threads(cli.threads) {
        eprintln!("pendulab: {e}");
        std::process::exit(e.exit_code());
    }
    let result = match cli.command {
        // bare `pendulab`: the dashboard on the chaos preset, or the help without a terminal
        None => launch::run_default(|| Cli::command().render_help().to_string()),
        Some(Command::Tui(a)) => launch::run(&launch_args(a)),
        Some(command) => pendulab::cli::run(command),
    };
    if let Err(e) = result {
        eprintln!("pendulab: {e}");
        std::process::exit(e.exit_code());
    }
}

/// The dashboard's settings from the `pendulab tui` flags (the binary joins the two front ends).
fn launch_args(a: TuiArgs) -> LaunchArgs {
    LaunchArgs {
        preset: a.preset,
        sets: a.sets,
        fps: a.fps,
        ascii: a.ascii,
        mouse: !a.no_mouse,
        config: a.config,
        bench: a.bench.then_some(a.bench_seconds),
        json: a.json,
    }
}
