//! `pendulab merge OUT SHARD...`: join the shard files of a `--shard K/N` run (see
//! [`crate::cli::shard`] and docs/cluster.md) into exactly the outputs of the whole run: the
//! files its command line names (`--csv`, `--out`, `--png`, `--svg`) and its standard output
//! (the JSON of `--json`, the CSV or the text summary) into OUT (`-` for standard output).

use clap::{Args, Parser};

use crate::cli::output::{check_outputs, Format};
use crate::cli::shard::Shards;
use crate::cli::{basins, bifurcation, control, regime, Cli, Command};
use crate::error::{Error, Result};

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Where the run's standard output goes (its JSON with --json, else its CSV or summary);
    /// `-` for standard output.
    #[arg(value_name = "OUT")]
    pub out: String,
    /// The shard files, or directories holding them (every *.shard file inside).
    #[arg(value_name = "SHARD", required = true)]
    pub shards: Vec<String>,
}

pub fn run(a: &MergeArgs) -> Result<()> {
    let shards = Shards::read(&a.shards)?;
    let argv = std::iter::once("pendulab".to_string()).chain(shards.argv().iter().cloned());
    let cli = Cli::try_parse_from(argv).map_err(|e| {
        Error::Input(format!(
            "{}: its command line does not parse with this pendulab: {}",
            shards.files[0].path,
            e.to_string().lines().next().unwrap_or_default()
        ))
    })?;
    let stdout = (a.out != "-").then_some(a.out.as_str());
    if let Some(out) = stdout {
        if let Some(f) = shards.files.iter().find(|f| same_file(&f.path, out)) {
            return Err(Error::Input(format!(
                "OUT {out}: is the shard file {}; name another file",
                f.path
            )));
        }
        check_outputs(&[("OUT", Some(out), Format::Csv)])?;
        // what the run prints may be nothing (e.g. bifurcation --out F): OUT is then empty,
        // as `COMMAND > OUT` leaves it
        std::fs::File::create(out).map_err(|e| Error::io(format!("cannot create {out}"), e))?;
    }
    match cli.command {
        Some(Command::Regime(r)) => regime::merge(&r, &shards, stdout),
        Some(Command::Bifurcation(b)) => bifurcation::merge(&b, &shards, stdout),
        Some(Command::ControlScan(c)) => control::control_scan_merge(&c, &shards, stdout),
        Some(Command::Basins(b)) => basins::merge(&b, &shards, stdout),
        _ => Err(Error::Input(format!(
            "{}: shards of {} cannot be merged (regime, bifurcation, control-scan and basins \
             can)",
            shards.files[0].path,
            shards.command()
        ))),
    }
}

/// Whether two paths name one file.
fn same_file(a: &str, b: &str) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}
