//! The `pendulab` binary: parse arguments, dispatch, report errors.

use clap::Parser;

fn main() {
    let cli = pendulab::cli::Cli::parse();
    if let Err(e) = pendulab::cli::run(cli) {
        eprintln!("pendulab: {e}");
        std::process::exit(2);
    }
}
