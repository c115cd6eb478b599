//! The worker as the dashboard's integrator job: [`WorkerHandle`] starts its loop on the
//! integrator thread, sends it [`Command`]s over a channel of their own and reads nothing back:
//! the snapshots go into the dashboard's event channel as [`Report::Snapshot`]s.

use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, TryRecvError};
use std::time::{Duration, Instant};

use super::Worker;
use crate::tui::job::{Event, Job, JobContext, JobId, JobKind, Output, Report, Slots};
use crate::tui::protocol::Command;
use crate::tui::speed::Speed;

/// Snapshots sent and not yet on screen at most (the UI draws them every frame).
const SNAPSHOT_QUEUE: usize = 4;
/// Shortest interval between two snapshots.
const SEND_INTERVAL: Duration = Duration::from_millis(15);
/// Wall-clock work between two looks at the command queue.
const CHUNK: Duration = Duration::from_millis(10);
/// A new spectrum this often.
const SPECTRUM_REFRESH: Duration = Duration::from_secs(3);
/// At unlimited speed, the periods of each block of this many that are replayed for display
/// (the newest [`RECORD_BLOCK`] of every [`RECORD_CYCLE`]).
const RECORD_BLOCK: u64 = 10;
const RECORD_CYCLE: u64 = 320;

/// Whether period number `cycle` of an unlimited-speed run is replayed for display: the last
/// [`RECORD_BLOCK`] of every [`RECORD_CYCLE`] (contiguous, so lines and the time history hold).
pub fn records_at_unlimited(cycle: u64) -> bool {
    cycle % RECORD_CYCLE >= RECORD_CYCLE - RECORD_BLOCK
}

/// The worker running as the integrator job.
#[derive(Debug)]
pub struct WorkerHandle {
    commands: Sender<Command>,
    job: Job,
}

impl WorkerHandle {
    /// Start `worker` on the integrator thread, its snapshots going to `events`.
    pub fn spawn(worker: Worker, events: &Sender<Event>) -> std::io::Result<Self> {
        let (commands, command_rx) = mpsc::channel();
        let job = Job::spawn(JobKind::Integrator, events, move |job| {
            run_loop(worker, &command_rx, job);
            Ok(Output::Stopped)
        })?;
        Ok(WorkerHandle { commands, job })
    }

    /// The job's id (its snapshots and its end carry it).
    pub fn id(&self) -> JobId {
        self.job.id()
    }

    /// Queue a command; false when the thread has gone.
    pub fn send(&self, command: Command) -> bool {
        self.commands.send(command).is_ok()
    }

    /// Stop the thread and wait for it; Err with the panic message if it panicked.
    pub fn shutdown(self) -> std::result::Result<(), String> {
        let WorkerHandle { commands, job } = self;
        let _ = commands.send(Command::Quit);
        job.cancel();
        job.join()
    }
}

/// Wall-clock pacing of a limited speed.
struct Pace {
    since: Instant,
    base_periods: u64,
}

impl Pace {
    fn new(periods: u64) -> Self {
        Pace {
            since: Instant::now(),
            base_periods: periods,
        }
    }

    /// Periods that should have been integrated by now at `pps`.
    fn due(&self, pps: u32) -> u64 {
        self.base_periods + (self.since.elapsed().as_secs_f64() * pps as f64) as u64
    }
}

/// The integrator job: commands applied between chunks of integration, a snapshot sent at most
/// every [`SEND_INTERVAL`] while fewer than [`SNAPSHOT_QUEUE`] are not yet on screen, until `Quit` or the
/// job is cancelled.
fn run_loop(mut w: Worker, commands: &Receiver<Command>, job: &JobContext) {
    let slots = Slots::new(SNAPSHOT_QUEUE);
    let mut pace = Pace::new(0);
    let mut last_send: Option<Instant> = None;
    let mut last_spectrum = Instant::now();
    let mut cycle: u64 = 0;
    loop {
        loop {
            match commands.try_recv() {
                Ok(Command::Quit) | Err(TryRecvError::Disconnected) => return,
                Ok(c) => {
                    w.apply(c);
                    pace = Pace::new(w.periods_total);
                }
                Err(TryRecvError::Empty) => break,
            }
        }
        if job.is_cancelled() {
            return;
        }
        if last_spectrum.elapsed() >= SPECTRUM_REFRESH {
            w.request_spectrum();
            last_spectrum = Instant::now();
        }
        let mut wait = None;
        if w.is_idle() {
            wait = Some(Duration::from_millis(50));
        } else {
            let start = Instant::now();
            match w.speed {
                Speed::Unlimited => {
                    while start.elapsed() < CHUNK && !w.is_idle() {
                        w.step_period(records_at_unlimited(cycle));
                        cycle += 1;
                    }
                }
                Speed::PeriodsPerSecond(pps) => {
                    let mut due = pace.due(pps);
                    if due > w.periods_total + pps as u64 {
                        // more than a second behind (a slow machine): drop the backlog
                        pace = Pace::new(w.periods_total);
                        due = w.periods_total + 1;
                    }
                    while w.periods_total < due && start.elapsed() < CHUNK && !w.is_idle() {
                        w.step_period(true);
                    }
                    if w.periods_total >= due {
                        let next = 1.0 / pps as f64;
                        wait = Some(Duration::from_secs_f64(next.min(0.02)));
                    }
                }
            }
        }
        let send_due = last_send.is_none_or(|t| t.elapsed() >= SEND_INTERVAL);
        if w.has_news() && send_due {
            // the snapshots sent are not on screen yet: keep accumulating into the pending one
            if let Some(slot) = slots.take() {
                if !job.report(Report::Snapshot(Box::new(w.take_snapshot()), slot)) {
                    return;
                }
                last_send = Some(Instant::now());
            }
        }
        if let Some(d) = wait {
            match commands.recv_timeout(d) {
                Ok(Command::Quit) | Err(RecvTimeoutError::Disconnected) => return,
                Ok(c) => {
                    w.apply(c);
                    pace = Pace::new(w.periods_total);
                }
                Err(RecvTimeoutError::Timeout) => {}
            }
        }
    }
}
