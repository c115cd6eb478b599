//! Starting the dashboard from its command-line settings (`pendulab tui`, bare `pendulab`):
//! the preset with its overrides, the terminal checks (a terminal, not `TERM=dumb`), the ASCII fallback for non-UTF-8 locales,
//! and the `--bench` report.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use crate::error::{Error, Result};
use crate::preset::Preset;
use crate::tui::{self, TuiOptions};

/// What `pendulab tui` was asked for (the command line's flags, parsed).
#[derive(Debug, Clone)]
pub struct LaunchArgs {
    /// A bundled preset name or a path to a preset TOML file.
    pub preset: String,
    /// `KEY=VALUE` overrides.
    pub sets: Vec<String>,
    /// Most frames drawn per second.
    pub fps: u32,
    /// ASCII only.
    pub ascii: bool,
    /// Capture the mouse (a click on the phase portrait or the section starts a trajectory).
    pub mouse: bool,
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
    check_capable_terminal()?;
    let started = Instant::now();
    launch(Preset::load("chaos")?, 30, (false, true), None, started).map(|_| ())
}

/// The dashboard on `preset`; `(ascii, mouse)` as the flags ask.
fn launch(
    preset: Preset,
    fps: u32,
    (ascii, mouse): (bool, bool),
    bench: Option<Duration>,
    started: Instant,
) -> Result<Option<tui::BenchReport>> {
    tui::run(TuiOptions {
        preset,
        fps,
        ascii: ascii || locale_lacks_utf8(),
        mouse,
        bench,
        started,
    })
}

/// `pendulab tui`: the dashboard on the preset, or the `--bench` measurement.
pub fn run(a: &LaunchArgs) -> Result<()> {
    let started = Instant::now();
    let mut preset = Preset::load(&a.preset)?;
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
    let Some(r) = launch(preset.clone(), a.fps, (a.ascii, a.mouse), bench, started)? else {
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
