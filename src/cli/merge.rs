//! `pendulab merge OUT SHARD...`: join the shard files of a `--shard K/N` run (see
//! [`crate::cli::shard`] and docs/cluster.md) into exactly the outputs of the whole run: the
//! files its command line names (`--csv`, `--out`, `--png`, `--svg`) and its standard output
//! (the JSON of `--json`, the CSV or the text summary) into OUT (`-` for standard output).

use clap::Args;

use crate::cli::output::{check_outputs, print_json, Format};
use crate::cli::shard::{parse_options, Shards};
use crate::cli::{basins, bifurcation, control, regime};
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
    /// When OUT is a file: print one JSON object on standard output, the merged run's
    /// provenance: version, command, preset, fields (every parameter and option the shards
    /// share), hash, shards, items, files.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &MergeArgs) -> Result<()> {
    let shards = Shards::read(&a.shards)?;
    let stdout = (a.out != "-").then_some(a.out.as_str());
    if a.json && stdout.is_none() {
        return Err(Error::Usage(
            "merge --json with OUT -: the run's own output goes to standard output; give OUT a \
             file name"
                .into(),
        ));
    }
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
    let (command, argv) = (shards.command(), shards.argv());
    match command {
        "regime" => regime::merge(&parse_options(command, argv)?, &shards, stdout),
        "bifurcation" => bifurcation::merge(&parse_options(command, argv)?, &shards, stdout),
        "control-scan" => {
            control::control_scan_merge(&parse_options(command, argv)?, &shards, stdout)
        }
        "basins" => basins::merge(&parse_options(command, argv)?, &shards, stdout),
        _ => Err(Error::Input(format!(
            "{}: shards of {command} cannot be merged (regime, bifurcation, control-scan and \
             basins can)",
            shards.files[0].path,
        ))),
    }?;
    if a.json {
        // the shards' own description of the run, and this merge's provenance beside it
        let mut v = shards.provenance();
        v["provenance"] = serde_json::json!({
            "pendulab": env!("CARGO_PKG_VERSION"),
            "command": "merge",
            "merged_command": command,
            "preset": v["preset"].clone(),
            "fields": v["fields"].clone(),
        });
        print_json(&v)?;
    }
    Ok(())
}

/// Whether two paths name one file.
fn same_file(a: &str, b: &str) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}
