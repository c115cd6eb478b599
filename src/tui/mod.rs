//! The live dashboard (`pendulab`, `pendulab tui`): phase portrait, Poincaré map, power
//! spectrum, running Lyapunov exponents, parameters and status, driven by a background
//! integrator.
//!
//! - [`worker`]: the integrator thread (a `Benettin` estimator) and its channels;
//! - [`app`]: the state and the key handling, terminal-free;
//! - [`keys`]: the one keymap table behind the handler, the help overlay and the hints;
//! - [`panes`]: `impl Widget for &App`, one file per pane;
//! - this module: the terminal's lifecycle (`ratatui::try_init` / `ratatui::restore`, restored
//!   on exit, Ctrl-C and panics), the event loop and the hidden `--bench` measurement.

pub mod app;
pub mod basins_view;
pub mod bifurcation;
pub mod control_run;
pub mod glyphs;
pub mod keys;
pub mod launch;
pub mod overlays;
pub mod panes;
pub mod ring;
pub mod worker;

use std::sync::Mutex;
use std::time::{Duration, Instant};

use ratatui::crossterm::event::{self, Event};
use ratatui::DefaultTerminal;

use crate::analysis::Benettin;
use crate::error::{Error, Result};
use crate::preset::Preset;
use app::{App, AppOptions, Rates};
use worker::{Command, Speed, Worker, WorkerConfig, WorkerHandle, WORKER_THREAD_NAME};

/// How the dashboard is started.
#[derive(Debug, Clone)]
pub struct TuiOptions {
    pub preset: Preset,
    /// Most frames per second.
    pub fps: u32,
    pub ascii: bool,
    /// Measure instead of waiting for `q`: run this long at unlimited speed, then report.
    pub bench: Option<Duration>,
    /// When the command started (for the first-frame time).
    pub started: Instant,
}

/// What the `--bench` run measured.
#[derive(Debug, Clone, Copy)]
pub struct BenchReport {
    /// From the start of the command to the first frame flushed to the terminal.
    pub first_frame: Duration,
    /// … to the first frame showing integrated data.
    pub first_data_frame: Duration,
    pub seconds: f64,
    pub tui_periods_per_second: f64,
    pub tui_steps_per_second: f64,
    pub frames: u64,
    pub mean_draw: Duration,
    pub max_draw: Duration,
    /// Headless Benettin on the same preset, measured for half the time just before and just
    /// after the dashboard run (the mean of the two is the reference: a shared machine's load
    /// drifts).
    pub headless_before: f64,
    pub headless_after: f64,
}

impl BenchReport {
    /// The headless reference: mean of the runs before and after.
    pub fn headless_periods_per_second(&self) -> f64 {
        0.5 * (self.headless_before + self.headless_after)
    }
}

/// The worker thread's panic, recorded by the panic hook (the dashboard shows it, the command
/// reports it on exit).
static WORKER_PANIC: Mutex<Option<String>> = Mutex::new(None);

/// After `ratatui::try_init` (whose hook restores the terminal before printing): panics of the
/// integrator thread are recorded for the dashboard instead of being printed over it; any
/// other panic goes to ratatui's hook.
fn install_panic_hook() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if std::thread::current().name() == Some(WORKER_THREAD_NAME) {
            if let Ok(mut slot) = WORKER_PANIC.lock() {
                *slot = Some(info.to_string());
            }
        } else if std::thread::current().name() == Some(overlays::ORBIT_THREAD_NAME) {
            // caught in the thread and shown in the status bar
        } else {
            previous(info);
        }
    }));
}

/// Throughput and frame rate over one-second windows.
struct Meter {
    since: Instant,
    periods: u64,
    steps: u64,
    frames: u64,
}

impl Meter {
    fn new() -> Self {
        Meter {
            since: Instant::now(),
            periods: 0,
            steps: 0,
            frames: 0,
        }
    }

    /// New measurements once a second.
    fn tick(&mut self, periods: u64, steps: u64) -> Option<(Rates, f64)> {
        let dt = self.since.elapsed().as_secs_f64();
        if dt < 1.0 {
            return None;
        }
        let rates = Rates {
            periods_per_second: periods.saturating_sub(self.periods) as f64 / dt,
            steps_per_second: steps.saturating_sub(self.steps) as f64 / dt,
        };
        let fps = self.frames as f64 / dt;
        *self = Meter {
            since: Instant::now(),
            periods,
            steps,
            frames: 0,
        };
        Some((rates, fps))
    }
}

/// Open the dashboard on the terminal and run it until `q` / Ctrl-C (or the bench time).
pub fn run(opts: TuiOptions) -> Result<Option<BenchReport>> {
    let headless_before = match opts.bench {
        Some(d) => headless_rate(&opts.preset, d / 2)?,
        None => f64::NAN,
    };
    let started = if opts.bench.is_some() {
        Instant::now()
    } else {
        opts.started
    };
    let opts = TuiOptions { started, ..opts };
    let mut worker = Worker::new(opts.preset.clone(), WorkerConfig::default())?;
    let mut app = App::new(
        opts.preset.clone(),
        AppOptions {
            ascii: opts.ascii,
            ..AppOptions::default()
        },
    );
    if opts.bench.is_some() {
        worker.apply(Command::SetSpeed(Speed::Unlimited));
        app.speed = Speed::Unlimited;
    }
    let mut terminal = match ratatui::try_init() {
        Ok(t) => t,
        Err(e) => {
            ratatui::restore();
            return Err(Error::io("cannot set up the terminal", e));
        }
    };
    install_panic_hook();
    let outcome = WorkerHandle::spawn(worker)
        .map_err(|e| Error::io("cannot start the integrator thread", e))
        .and_then(|handle| {
            let r = event_loop(&mut terminal, &mut app, &handle, &opts);
            let joined = handle.shutdown();
            r.map(|stats| (stats, joined))
        });
    ratatui::restore();
    let (stats, joined) = outcome?;
    if let Err(payload) = joined {
        let msg = WORKER_PANIC
            .lock()
            .ok()
            .and_then(|mut s| s.take())
            .unwrap_or(payload);
        return Err(Error::Panicked {
            thread: "integrator",
            message: msg,
        });
    }
    if let crate::tui::app::RunState::Panicked(msg) = &app.run_state {
        return Err(Error::Panicked {
            thread: "integrator",
            message: msg.clone(),
        });
    }
    match (opts.bench, stats) {
        (Some(d), Some(mut report)) => {
            report.headless_before = headless_before;
            report.headless_after = headless_rate(&opts.preset, d / 2)?;
            Ok(Some(report))
        }
        _ => Ok(None),
    }
}

/// Benettin on the same preset with nothing else running, for `d`.
fn headless_rate(preset: &Preset, d: Duration) -> Result<f64> {
    let mut b = Benettin::new(preset.trajectory()?);
    let start = Instant::now();
    let mut periods = 0u64;
    while start.elapsed() < d {
        for _ in 0..64 {
            b.advance_period()?;
        }
        periods += 64;
    }
    Ok(periods as f64 / start.elapsed().as_secs_f64())
}

/// At unlimited speed a frame is followed by at least this many times its draw time.
const DRAW_SHARE_DIVISOR: u32 = 9;

fn event_loop(
    terminal: &mut DefaultTerminal,
    app: &mut App,
    worker: &WorkerHandle,
    opts: &TuiOptions,
) -> Result<Option<BenchReport>> {
    let min_interval = Duration::from_secs_f64(1.0 / opts.fps.max(1) as f64);
    let mut frame_interval = min_interval;
    let mut last_draw: Option<Instant> = None;
    let mut meter = Meter::new();
    let mut alive = true;
    let loop_start = Instant::now();
    let mut first_frame = None;
    let mut first_data_frame = None;
    let (mut frames, mut draw_total, mut draw_max) = (0u64, Duration::ZERO, Duration::ZERO);
    let mut bench_base: Option<(Instant, u64, u64)> = None;
    loop {
        while alive {
            match worker.try_recv() {
                Ok(s) => app.apply(s),
                Err(std::sync::mpsc::TryRecvError::Empty) => break,
                Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    alive = false;
                    let msg = WORKER_PANIC
                        .lock()
                        .ok()
                        .and_then(|s| s.clone())
                        .unwrap_or_else(|| "the integrator thread stopped unexpectedly".into());
                    app.worker_panicked(msg);
                }
            }
        }
        app.poll_basins();
        app.poll_background();
        app.poll_sweep();
        if let Some((rates, fps)) = meter.tick(app.periods_total, app.steps_total) {
            app.set_measurements(Some(rates), Some(fps));
        }
        let due = last_draw.is_none_or(|t| t.elapsed() >= frame_interval);
        if app.is_dirty() && due {
            let t = Instant::now();
            terminal
                .draw(|f| panes::render(app, f))
                .map_err(|e| Error::io("drawing failed", e))?;
            let dt = t.elapsed();
            // At unlimited speed the integrator wants every cycle: drawing gets at most a
            // tenth of the time (on a busy machine the two threads share one CPU budget).
            frame_interval = if app.speed == Speed::Unlimited && first_data_frame.is_some() {
                min_interval.max(dt * DRAW_SHARE_DIVISOR)
            } else {
                min_interval
            };
            app.mark_drawn();
            meter.frames += 1;
            last_draw = Some(Instant::now());
            if first_frame.is_none() {
                first_frame = Some(opts.started.elapsed());
            }
            if first_data_frame.is_none() && !app.phase.is_empty() {
                first_data_frame = Some(opts.started.elapsed());
            }
            frames += 1;
            draw_total += dt;
            draw_max = draw_max.max(dt);
        }
        if app.quit {
            break;
        }
        if let Some(d) = opts.bench {
            // measure from the first snapshot so thread start-up is not counted
            if bench_base.is_none() && app.periods_total > 0 {
                bench_base = Some((Instant::now(), app.periods_total, app.steps_total));
            }
            if loop_start.elapsed() >= d + Duration::from_millis(200) {
                break;
            }
        }
        let wait = last_draw
            .map_or(Duration::ZERO, |t| {
                frame_interval.saturating_sub(t.elapsed())
            })
            .max(Duration::from_millis(1));
        let ev = |e: std::io::Error| Error::io("reading the terminal failed", e);
        if event::poll(wait).map_err(ev)? {
            loop {
                match event::read().map_err(ev)? {
                    Event::Key(k) => app.handle_key(k),
                    Event::Resize(..) => app.mark_dirty(),
                    _ => {}
                }
                if !event::poll(Duration::ZERO).map_err(ev)? {
                    break;
                }
            }
            for c in app.take_commands() {
                worker.send(c);
            }
        }
    }
    Ok(opts.bench.map(|_| {
        let (t0, p0, s0) = bench_base.unwrap_or((loop_start, 0, 0));
        let secs = t0.elapsed().as_secs_f64().max(1e-9);
        BenchReport {
            first_frame: first_frame.unwrap_or_default(),
            first_data_frame: first_data_frame.unwrap_or_default(),
            seconds: secs,
            tui_periods_per_second: (app.periods_total - p0) as f64 / secs,
            tui_steps_per_second: (app.steps_total - s0) as f64 / secs,
            frames,
            mean_draw: draw_total / frames.max(1) as u32,
            max_draw: draw_max,
            headless_before: f64::NAN,
            headless_after: f64::NAN,
        }
    }))
}
