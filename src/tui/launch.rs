//! Starting the dashboard from its command-line settings (`pendulab tui`, bare `pendulab`):
//! the configuration file ([`Config`]) under the flags, the preset with its overrides (a name
//! that is no bundled preset may be one of the user's presets), the terminal checks (a
//! terminal, not `TERM=dumb`), the ASCII fallback for non-UTF-8 locales, and the `--bench`
//! report.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use crate::error::{Error, Result};
use crate::preset::Preset;
use crate::tui::app::AppOptions;
use crate::tui::config::Config;
use crate::tui::speed::{Speed, DEFAULT_SPEED};
use crate::tui::{self, TuiOptions};

/// What `pendulab tui` was asked for (the command line's flags, parsed).
#[derive(Debug, Clone)]
pub struct LaunchArgs {
    /// A bundled preset name or a path to a preset TOML file.
    pub preset: String,
    /// `KEY=VALUE` overrides.
    pub sets: Vec<String>,
    /// Most frames drawn per second (None: the configuration's, else 30).
    pub fps: Option<u32>,
    /// ASCII only (false: as the configuration says).
    pub ascii: bool,
    /// Capture the mouse unless the configuration says not to (false: `--no-mouse`).
    pub mouse: bool,
    /// The configuration file (`--config`; None: `PENDULAB_CONFIG` or the platform's).
    pub config: Option<PathBuf>,
    /// Measure for this many seconds instead of running interactively.
    pub bench: Option<f64>,
    /// With a measurement: print it as one JSON object.
    pub json: bool,
}

/// True when the locale variables name a locale without UTF-8 (unset counts as capable).
fn locale_lacks_utf8() -> bool {
    let locale = ["LC_ALL", "LC_CTYPE", "LANG"]
        .iter()
        .filter_map(|k| std::env::var(k).ok())
        .find(|v| !v.is_empty());
    match locale {
        Some(l) => {
            let l = l.to_ascii_lowercase();
            !(l.contains("utf-8") || l.contains("utf8"))
        }
        None => false,
    }
}

/// The dashboard's settings: each from its flag, else the configuration file, else built in.
#[derive(Debug, Clone)]
pub struct Settings {
    pub fps: u32,
    pub ascii: bool,
    pub mouse: bool,
    pub speed: Speed,
    /// The App's options (colours, export directory and format, user presets).
    pub app: AppOptions,
}

/// The frame rate without a flag or a configuration.
pub const DEFAULT_FPS: u32 = 30;

/// Resolve the settings of `a` over the configuration `c`; `no_color` is the `NO_COLOR`
/// convention (set and not empty: no colours, whatever the file says).
pub fn settings(a: &LaunchArgs, c: &Config, no_color: bool) -> Settings {
    Settings {
        fps: a.fps.or(c.fps).unwrap_or(DEFAULT_FPS),
        ascii: a.ascii || c.ascii.unwrap_or(false),
        mouse: a.mouse && c.mouse.unwrap_or(true),
        speed: c.speed.unwrap_or(DEFAULT_SPEED),
        app: AppOptions {
            colours: !no_color && c.colours.unwrap_or(true),
            export_dir: c.export_dir.clone(),
            export_format: c.export_format.unwrap_or_default(),
            user_presets: c.user_presets(),
            ..AppOptions::default()
        },
    }
}

/// `NO_COLOR` is set and not empty.
fn no_color() -> bool {
    std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty())
}

/// Load `name_or_path` as [`Preset::load`] does, finding a name that is no bundled preset
/// among the user's presets of `c`.
pub fn load_preset(name_or_path: &str, c: &Config) -> Result<Preset> {
    let dir = c.presets_folder();
    Preset::load_or_user(name_or_path, dir.as_deref())
}

/// The message when standard output is not a terminal.
pub const NOT_A_TERMINAL: &str = "standard output is not a terminal, so the dashboard cannot \
    start. Run pendulab in a terminal, or use a subcommand that prints results (pendulab --help).";

/// The message when `TERM=dumb`.
pub const DUMB_TERMINAL: &str = "TERM=dumb: this terminal cannot move the cursor or show an \
    alternate screen, so the dashboard cannot start. Run pendulab in a full terminal, or use a \
    subcommand that prints results (pendulab --help).";

/// Refuse a terminal that cannot show the dashboard (`TERM=dumb`).
fn check_capable_terminal() -> Result<()> {
    match std::env::var("TERM") {
        Ok(t) if t.trim() == "dumb" => Err(Error::Input(DUMB_TERMINAL.into())),
        _ => Ok(()),
    }
}

/// Bare `pendulab`: the dashboard on the chaos preset, or the program's help (`help` renders
/// it) when there is no terminal.
pub fn run_default(help: impl FnOnce() -> String) -> Result<()> {
    if !std::io::stdout().is_terminal() {
        eprintln!("pendulab: {NOT_A_TERMINAL}\n");
        eprintln!("{}", help());
        return Err(Error::Input(
            "no terminal for the dashboard (see the help above)".into(),
        ));
    }
    let started = Instant::now();
    let config = Config::load(None)?;
    check_capable_terminal()?;
    let args = LaunchArgs {
        preset: "chaos".into(),
        sets: Vec::new(),
        fps: None,
        ascii: false,
        mouse: true,
        config: None,
        bench: None,
        json: false,
    };
    launch(
        Preset::load("chaos")?,
        settings(&args, &config, no_color()),
        None,
        started,
    )
    .map(|_| ())
}

/// The dashboard on `preset` with the settings `s`.
fn launch(
    preset: Preset,
    s: Settings,
    bench: Option<Duration>,
    started: Instant,
) -> Result<Option<tui::BenchReport>> {
    tui::run(TuiOptions {
        preset,
        fps: s.fps,
        ascii: s.ascii || locale_lacks_utf8(),
        mouse: s.mouse,
        bench,
        speed: s.speed,
        app: s.app,
        started,
    })
}

/// `pendulab tui`: the dashboard on the preset, or the `--bench` measurement.
pub fn run(a: &LaunchArgs) -> Result<()> {
    let started = Instant::now();
    let config = Config::load(a.config.as_deref())?;
    let mut preset = load_preset(&a.preset, &config)?;
    preset.apply_overrides(&a.sets)?;
    preset.check_step()?;
    if !std::io::stdout().is_terminal() {
        return Err(Error::Input(NOT_A_TERMINAL.into()));
    }
    check_capable_terminal()?;
    let bench = match a.bench {
        Some(s) if !(s.is_finite() && s > 0.0) => {
            return Err(Error::Input(format!(
                "--bench-seconds must be > 0, got {s}"
            )));
        }
        Some(s) => Some(Duration::from_secs_f64(s)),
        None => None,
    };
    let s = settings(a, &config, no_color());
    let Some(r) = launch(preset.clone(), s, bench, started)? else {
        return Ok(());
    };
    let ratio = r.tui_periods_per_second / r.headless_periods_per_second();
    if a.json {
        // non-finite figures are null
        let num = |x: f64| x.is_finite().then_some(x);
        println!(
            "{}",
            serde_json::json!({
                "preset": preset.name,
                "first_frame_ms": num(r.first_frame.as_secs_f64() * 1e3),
                "first_data_frame_ms": num(r.first_data_frame.as_secs_f64() * 1e3),
                "seconds": num(r.seconds),
                "tui_periods_per_second": num(r.tui_periods_per_second),
                "tui_steps_per_second": num(r.tui_steps_per_second),
                "headless_periods_per_second": num(r.headless_periods_per_second()),
                "headless_before": num(r.headless_before),
                "headless_after": num(r.headless_after),
                "tui_over_headless": num(ratio),
                "frames": r.frames,
                "mean_draw_ms": num(r.mean_draw.as_secs_f64() * 1e3),
                "max_draw_ms": num(r.max_draw.as_secs_f64() * 1e3),
            })
        );
        return Ok(());
    }
    println!("preset                 {}", preset.name);
    println!(
        "first frame            {:.1} ms after the dashboard started",
        r.first_frame.as_secs_f64() * 1e3
    );
    println!(
        "first frame with data  {:.1} ms after the dashboard started",
        r.first_data_frame.as_secs_f64() * 1e3
    );
    println!(
        "integrator in the TUI  {:.0} periods/s ({:.2}M steps/s) over {:.1} s at unlimited speed",
        r.tui_periods_per_second,
        r.tui_steps_per_second / 1e6,
        r.seconds
    );
    println!(
        "headless Benettin      {:.0} periods/s (same preset; mean of {:.0} before and {:.0} after)",
        r.headless_periods_per_second(),
        r.headless_before,
        r.headless_after
    );
    println!("TUI / headless         {:.1} %", 100.0 * ratio);
    println!(
        "frames                 {} drawn, {:.2} ms mean, {:.2} ms max per draw (render + flush)",
        r.frames,
        r.mean_draw.as_secs_f64() * 1e3,
        r.max_draw.as_secs_f64() * 1e3
    );
    Ok(())
}
