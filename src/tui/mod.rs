//! The live dashboard (`pendulab`, `pendulab tui`): phase portrait, Poincaré map, power
//! spectrum, running Lyapunov exponents, parameters and status, driven by a background
//! integrator.
//!
//! - [`app`]: the dashboard as a whole, terminal-free: its components and what connects them;
//! - the components, each with its state, its key table ([`keys`]) and its drawing:
//!   [`dashboard`] (with the [`orbit`] overlay and the [`analysis_popup`]), [`editor`] (the
//!   parameters), [`basins_view`], [`bifurcation`], [`help`], [`picker`]; [`live`] and
//!   [`traces`] hold what the integrator reported;
//! - [`job`]: the background jobs and the one event channel they report into; [`worker`] is
//!   the integrator ([`protocol`] what it is told and what it sends);
//! - [`panes`]: the drawing helpers and the dashboard's plots;
//! - this module: the terminal's lifecycle (a [`TerminalGuard`] restores it on every exit path:
//!   `q`, Ctrl-C, an error, a panic, and SIGTERM, SIGHUP, SIGQUIT and SIGINT), the terminal
//!   reader, the event loop and the hidden `--bench` measurement.

pub mod analysis_popup;
pub mod app;
pub mod basins_map;
pub mod basins_view;
pub mod bifurcation;
pub mod config;
pub mod control_run;
pub mod dashboard;
pub mod editor;
pub mod export;
pub mod fullscreen;
pub mod glyphs;
pub mod help;
pub mod job;
pub mod keys;
pub mod launch;
pub mod live;
pub mod message;
pub mod multi;
pub mod orbit;
pub mod panes;
pub mod picker;
pub mod protocol;
pub mod ring;
pub mod speed;
pub mod traces;
pub mod tuning;
pub mod undo;
pub mod worker;

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ratatui::crossterm::event::{
    self as terminal_event, DisableMouseCapture, EnableMouseCapture, Event as TerminalEvent,
};
use ratatui::crossterm::{cursor, execute};
use ratatui::DefaultTerminal;
use signal_hook::consts::signal::{SIGHUP, SIGINT, SIGQUIT, SIGTERM};
use signal_hook::SigId;

use crate::analysis::Benettin;
use crate::error::{Error, Result};
use crate::preset::Preset;
use app::{App, AppOptions};
use job::{Event, Job, JobError, JobEvent, JobKind, Output};
use live::{Rates, RunState};
use protocol::Command;
use speed::Speed;
use worker::thread::WorkerHandle;
use worker::{Worker, WorkerConfig};

/// How the dashboard is started.
#[derive(Debug, Clone)]
pub struct TuiOptions {
    pub preset: Preset,
    /// Most frames per second.
    pub fps: u32,
    pub ascii: bool,
    /// Capture the mouse: a left click on the phase portrait or the Poincaré pane starts a
    /// trajectory there.
    pub mouse: bool,
    /// Measure instead of waiting for `q`: run this long at unlimited speed, then report.
    pub bench: Option<Duration>,
    /// The speed the integrator starts at.
    pub speed: Speed,
    /// What the App is started with besides ASCII mode (colours, export, user presets).
    pub app: AppOptions,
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

/// After `ratatui::try_init` (whose hook restores the terminal before printing): panics of the
/// job threads are kept for their jobs, which report them (the dashboard shows them, the
/// command reports the integrator's on exit) instead of printing over the screen; any other
/// panic goes to ratatui's hook.
fn install_panic_hook() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if job::is_job_thread() {
            job::record_panic(info);
        } else {
            previous(info);
        }
    }));
}

/// The terminal in the dashboard's state (raw mode, alternate screen, cursor hidden) until
/// [`TerminalGuard::restore`] or the guard's drop, whichever comes first: the terminal is given
/// back on every way out of [`run`], an error return or an unwinding panic included (ratatui's
/// panic hook restores it too, before the message is printed).
struct TerminalGuard {
    restored: bool,
}

impl TerminalGuard {
    /// Leave the alternate screen, disable raw mode and show the cursor (once).
    fn restore(&mut self) {
        if !self.restored {
            self.restored = true;
            let _ = execute!(std::io::stdout(), DisableMouseCapture);
            ratatui::restore();
            let _ = execute!(std::io::stdout(), cursor::Show);
        }
    }
}

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        self.restore();
    }
}

/// The signals that end the dashboard cleanly: a kill, a closed terminal or SSH session, a
/// quit, an interrupt sent from outside (in raw mode Ctrl-C is a key, not SIGINT).
const STOP_SIGNALS: [(i32, &str); 4] = [
    (SIGTERM, "SIGTERM"),
    (SIGHUP, "SIGHUP"),
    (SIGQUIT, "SIGQUIT"),
    (SIGINT, "SIGINT"),
];

/// The stop signals while the dashboard runs: the first one is noted for the event loop, which
/// quits and restores the terminal; a second one, while quitting, exits at once with status 1
/// (the terminal is restored as soon as the event loop ends, before the threads are joined).
struct StopSignals {
    /// The number of the signal received, 0 for none.
    received: Arc<AtomicUsize>,
    ids: Vec<SigId>,
}

impl StopSignals {
    fn register() -> std::io::Result<Self> {
        let received = Arc::new(AtomicUsize::new(0));
        let stopping = Arc::new(AtomicBool::new(false));
        let mut ids = Vec::new();
        for (signo, _) in STOP_SIGNALS {
            // the order matters: the exit looks at the flag before this signal sets it
            ids.push(signal_hook::flag::register_conditional_shutdown(
                signo,
                1,
                Arc::clone(&stopping),
            )?);
            ids.push(signal_hook::flag::register(signo, Arc::clone(&stopping))?);
            ids.push(signal_hook::flag::register_usize(
                signo,
                Arc::clone(&received),
                signo as usize,
            )?);
        }
        Ok(StopSignals { received, ids })
    }

    /// The name of the signal received, if one was.
    fn received(&self) -> Option<&'static str> {
        let signo = self.received.load(Ordering::SeqCst) as i32;
        STOP_SIGNALS
            .iter()
            .find(|(s, _)| *s == signo)
            .map(|(_, name)| *name)
    }
}

impl Drop for StopSignals {
    fn drop(&mut self) {
        for id in self.ids.drain(..) {
            signal_hook::low_level::unregister(id);
        }
    }
}

/// How long the terminal reader waits for input before it looks at its cancel flag.
const INPUT_POLL: Duration = Duration::from_millis(50);

/// The terminal reader: keys, mouse events and resizes into the event channel until cancelled.
fn spawn_input(events: &Sender<Event>) -> std::io::Result<Job> {
    Job::spawn(JobKind::Input, events, |job| {
        while !job.is_cancelled() {
            if terminal_event::poll(INPUT_POLL).map_err(|e| e.to_string())? {
                let delivered = match terminal_event::read().map_err(|e| e.to_string())? {
                    TerminalEvent::Key(k) => job.send(Event::Key(k)),
                    TerminalEvent::Resize(w, h) => job.send(Event::Resize(w, h)),
                    TerminalEvent::Mouse(m) => job.send(Event::Mouse(m)),
                    _ => true,
                };
                if !delivered {
                    break;
                }
            }
        }
        Ok(Output::Stopped)
    })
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
            ..opts.app.clone()
        },
    );
    let speed = if opts.bench.is_some() {
        Speed::Unlimited
    } else {
        opts.speed
    };
    if speed != speed::DEFAULT_SPEED {
        worker.apply(Command::SetSpeed(speed));
        app.started_at_speed(speed);
    }
    let signals =
        StopSignals::register().map_err(|e| Error::io("cannot install the signal handlers", e))?;
    let mut guard = TerminalGuard { restored: false };
    let mut terminal =
        ratatui::try_init().map_err(|e| Error::io("cannot set up the terminal", e))?;
    install_panic_hook();
    if opts.mouse && opts.bench.is_none() {
        execute!(std::io::stdout(), EnableMouseCapture)
            .map_err(|e| Error::io("cannot capture the mouse (--no-mouse leaves it)", e))?;
    }
    if let Ok(size) = terminal.size() {
        app.resize(size.width, size.height);
    }
    let outcome = WorkerHandle::spawn(worker, app.inbox().sender())
        .map_err(|e| Error::io("cannot start the integrator thread", e))
        .and_then(|handle| {
            let r = spawn_input(app.inbox().sender())
                .map_err(|e| Error::io("cannot start the terminal reader", e))
                .and_then(|input| {
                    let r = event_loop(&mut terminal, &mut app, &handle, &opts, &signals);
                    // the terminal first: joining may wait for the integrator's period
                    guard.restore();
                    input.cancel();
                    // the reader looks at its flag every INPUT_POLL
                    let _ = input.join();
                    r
                });
            let joined = handle.shutdown();
            r.map(|stats| (stats, joined))
        });
    guard.restore();
    if let Some(name) = signals.received() {
        return Err(Error::Input(format!("stopped by {name}")));
    }
    let (stats, joined) = outcome?;
    if let Err(payload) = joined {
        return Err(Error::Panicked {
            thread: "integrator",
            message: payload,
        });
    }
    // a panic of the integrator the loop had not taken in yet
    app.pump();
    if let RunState::Panicked(msg) = app.live().run_state() {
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

/// Take in one event; the terminal reader's failure ends the dashboard.
fn take_in(app: &mut App, event: Event) -> Result<()> {
    match event {
        Event::Job(id, JobEvent::Done(Err(JobError::Failed(e)))) if id.kind == JobKind::Input => {
            Err(Error::Job {
                context: "reading the terminal failed".into(),
                cause: e,
            })
        }
        Event::Job(id, JobEvent::Done(Err(JobError::Panicked(e)))) if id.kind == JobKind::Input => {
            Err(Error::Panicked {
                thread: "terminal reader",
                message: e,
            })
        }
        e => {
            app.handle_event(e);
            Ok(())
        }
    }
}

fn event_loop(
    terminal: &mut DefaultTerminal,
    app: &mut App,
    worker: &WorkerHandle,
    opts: &TuiOptions,
    signals: &StopSignals,
) -> Result<Option<BenchReport>> {
    let min_interval = Duration::from_secs_f64(1.0 / opts.fps.max(1) as f64);
    let mut frame_interval = min_interval;
    let mut last_draw: Option<Instant> = None;
    let mut meter = Meter::new();
    let loop_start = Instant::now();
    let mut first_frame = None;
    let mut first_data_frame = None;
    let (mut frames, mut draw_total, mut draw_max) = (0u64, Duration::ZERO, Duration::ZERO);
    let mut bench_base: Option<(Instant, u64, u64)> = None;
    loop {
        // everything that arrived: snapshots, keys, the jobs' columns and results
        while let Some(e) = app.inbox().try_recv() {
            take_in(app, e)?;
        }
        for c in app.take_commands() {
            worker.send(c);
        }
        app.tick();
        let (periods, steps) = (app.live().periods_total(), app.live().steps_total());
        if let Some((rates, fps)) = meter.tick(periods, steps) {
            app.set_measurements(Some(rates), Some(fps));
        }
        let due = last_draw.is_none_or(|t| t.elapsed() >= frame_interval);
        if app.is_dirty() && due {
            let t = Instant::now();
            terminal
                .draw(|f| f.render_widget(&*app, f.area()))
                .map_err(|e| Error::io("drawing failed", e))?;
            let dt = t.elapsed();
            // At unlimited speed the integrator wants every cycle: drawing gets at most a
            // tenth of the time (on a busy machine the two threads share one CPU budget).
            frame_interval = if app.speed() == Speed::Unlimited && first_data_frame.is_some() {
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
            if first_data_frame.is_none() && !app.live().traces().phase.is_empty() {
                first_data_frame = Some(opts.started.elapsed());
            }
            frames += 1;
            draw_total += dt;
            draw_max = draw_max.max(dt);
        }
        if app.should_quit() || signals.received().is_some() {
            break;
        }
        if let Some(d) = opts.bench {
            // measure from the first snapshot so thread start-up is not counted
            if bench_base.is_none() && periods > 0 {
                bench_base = Some((Instant::now(), periods, steps));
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
        if let Some(e) = app.inbox().recv_timeout(wait) {
            take_in(app, e)?;
        }
    }
    let (periods, steps) = (app.live().periods_total(), app.live().steps_total());
    Ok(opts.bench.map(|_| {
        let (t0, p0, s0) = bench_base.unwrap_or((loop_start, 0, 0));
        let secs = t0.elapsed().as_secs_f64().max(1e-9);
        BenchReport {
            first_frame: first_frame.unwrap_or_default(),
            first_data_frame: first_data_frame.unwrap_or_default(),
            seconds: secs,
            tui_periods_per_second: (periods - p0) as f64 / secs,
            tui_steps_per_second: (steps - s0) as f64 / secs,
            frames,
            mean_draw: draw_total / frames.max(1) as u32,
            max_draw: draw_max,
            headless_before: f64::NAN,
            headless_after: f64::NAN,
        }
    }))
}
