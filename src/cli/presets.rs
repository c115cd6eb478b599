//! `pendulab presets`: the bundled presets with their descriptions.

use clap::Args;

use crate::cli::output::{print_json, Out};
use crate::error::Result;
use crate::preset::bundled_presets;

#[derive(Debug, Args)]
pub struct PresetsArgs {
    /// Print a JSON array of {name, description, parameters}.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &PresetsArgs) -> Result<()> {
    let presets = bundled_presets()?;
    if a.json {
        let list: Vec<_> = presets
            .iter()
            .map(|p| {
                serde_json::json!({
                    "name": p.name, "description": p.description,
                    "params": p.params, "beta0": p.x0[0], "v0": p.x0[1],
                })
            })
            .collect();
        return print_json(&serde_json::Value::Array(list));
    }
    let width = presets.iter().map(|p| p.name.len()).max().unwrap_or(0);
    let mut out = Out::stdout();
    for p in &presets {
        out.line(format_args!("{:width$}  {}", p.name, p.description))?;
    }
    out.finish()
}
