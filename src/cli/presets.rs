//! `pendulab presets`: the bundled presets with their descriptions.

use clap::Args;

use crate::cli::common::IntegratorArg;
use crate::cli::output::{print_json, Out};
use crate::cli::provenance::Provenance;
use crate::error::Result;
use crate::preset::bundled_presets;

#[derive(Debug, Args)]
pub struct PresetsArgs {
    /// Print one JSON object: provenance and rows [{name, description, parameters, run,
    /// control}, …] (docs/output.md).
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &PresetsArgs) -> Result<()> {
    let presets = bundled_presets()?;
    if a.json {
        let rows: Vec<_> = presets
            .iter()
            .map(|p| {
                let mut j = Provenance::new("presets", p, p, IntegratorArg::Rk4).json();
                if let Some(run) = j["run"].as_object_mut() {
                    run.remove("integrator");
                }
                serde_json::json!({
                    "name": p.name, "description": p.description,
                    "parameters": j["parameters"], "run": j["run"], "control": j["control"],
                })
            })
            .collect();
        return print_json(&serde_json::json!({
            "provenance": Provenance::bare("presets").json(),
            "rows": rows,
        }));
    }
    let width = presets.iter().map(|p| p.name.len()).max().unwrap_or(0);
    let mut out = Out::stdout();
    for p in &presets {
        out.line(format_args!("{:width$}  {}", p.name, p.description))?;
    }
    out.finish()
}
