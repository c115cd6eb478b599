//! `pendulab tui` (and bare `pendulab`): the command-line flags of the live dashboard. The
//! binary hands them to the dashboard (`tui::launch`); the front ends do not import each other.

use clap::Args;

#[derive(Debug, Args)]
pub struct TuiArgs {
    /// A bundled preset name or a path to a preset TOML file.
    #[arg(long, default_value = "chaos")]
    pub preset: String,
    /// Override a parameter by its name in docs/model.md, e.g. --set gamma=2.02 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Most frames drawn per second (1–240, default 30 or the configuration's `fps`); frames
    /// are drawn only when something changed.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=240))]
    pub fps: Option<u32>,
    /// ASCII only: dot markers instead of braille, no box-drawing or Greek glyphs (also chosen
    /// automatically when LC_ALL / LC_CTYPE / LANG name a non-UTF-8 locale).
    #[arg(long)]
    pub ascii: bool,
    /// Leave the mouse to the terminal (no click to start a trajectory), for terminals or
    /// multiplexers that misbehave with mouse capture.
    #[arg(long)]
    pub no_mouse: bool,
    /// The configuration file (defaults for fps, ascii, colours, mouse, speed, the export, and
    /// the user presets folder), e.g. --config ./pendulab.toml; without it PENDULAB_CONFIG or
    /// the platform's configuration directory (docs/tui.md "Configuration").
    #[arg(long, value_name = "PATH")]
    pub config: Option<std::path::PathBuf>,
    /// Measure: headless Benettin for half of --bench-seconds, the dashboard at unlimited speed
    /// for --bench-seconds, headless again for half; then print the first-frame times (counted
    /// from the start of the dashboard), both throughputs and the draw times.
    #[arg(long, hide = true)]
    pub bench: bool,
    #[arg(long, hide = true, default_value_t = 5.0)]
    pub bench_seconds: f64,
    /// With --bench: print the measurements as one JSON object.
    #[arg(long, hide = true)]
    pub json: bool,
}
