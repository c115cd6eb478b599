//! The `pendulab` binary: parse arguments, dispatch, report errors.

use clap::Parser;

fn main() {
    // Behave like other Unix filters when the reader of our output goes away (`| head`):
    // end quietly instead of failing to print.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = pendulab::cli::Cli::parse();
    if let Err(e) = pendulab::cli::run(cli) {
        eprintln!("pendulab: {e}");
        std::process::exit(2);
    }
}
