//! Background jobs and the dashboard's one event channel.
//!
//! Everything that runs beside the UI — the live integrator, the terminal reader, the IHB orbit
//! of the phase portrait, the bifurcation sweep and its continuation, the basin maps, the
//! control tuning, an export — is a [`Job`]: a named thread
//! with a cancel flag that sends its progress ([`Report`]) and, once, its result
//! ([`JobEvent::Done`]) as [`Event`]s tagged with its [`JobId`] into one mpsc channel
//! ([`Inbox`]), the one the event loop receives from. A panic inside a job comes back as
//! [`JobError::Panicked`] instead of unwinding through the UI.
//!
//! Cancelling raises the flag (a job checks it between units of work) and dropping the `Job`
//! cancels it without waiting: the thread ends on its own, and whatever it still sends carries
//! an id nobody waits for any more, so the receiver drops it.

use std::any::Any;
use std::cell::RefCell;
use std::panic::{catch_unwind, AssertUnwindSafe, PanicHookInfo};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use ratatui::crossterm::event::{KeyEvent, MouseEvent};

use crate::analysis::bifurcation::Column;
use crate::analysis::control_scan::ScanRow;
use crate::basins::BasinMap;
use crate::periodic::skeleton::Skeleton;
use crate::periodic::OrbitOverlay;
use crate::tui::protocol::Snapshot;

/// Every job thread's name starts with this (the dashboard's panic hook recognises them).
pub const THREAD_PREFIX: &str = "pendulab-";

/// The background computations of the dashboard.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JobKind {
    /// The live integrator (runs until the dashboard closes).
    Integrator,
    /// The terminal's keys and resizes, read on a thread of their own.
    Input,
    /// A period-q IHB orbit for the phase portrait.
    Orbit,
    /// The bifurcation view's sweep.
    Sweep,
    /// A basin map or a zoom of one.
    Basins,
    /// The bifurcation view's continuation of the periodic branches.
    Branches,
    /// The short scan of a control scheme's main gain (`tui::tuning`).
    Tune,
    /// Writing the figures, tables and preset of an export (`tui::export`).
    Export,
}

impl JobKind {
    /// Name of the job's thread.
    pub fn thread_name(self) -> &'static str {
        match self {
            JobKind::Integrator => "pendulab-integrator",
            JobKind::Input => "pendulab-input",
            JobKind::Orbit => "pendulab-ihb-orbit",
            JobKind::Sweep => "pendulab-tui-sweep",
            JobKind::Basins => "pendulab-basins",
            JobKind::Branches => "pendulab-branches",
            JobKind::Tune => "pendulab-tune",
            JobKind::Export => "pendulab-export",
        }
    }
}

/// Which job a message comes from: its kind and a number no other job of the process has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct JobId {
    pub kind: JobKind,
    serial: u64,
}

/// Everything the event loop receives.
#[derive(Debug)]
pub enum Event {
    Key(KeyEvent),
    /// A mouse event (with mouse capture on: `--no-mouse` leaves it off).
    Mouse(MouseEvent),
    /// The terminal's new size (columns, rows).
    Resize(u16, u16),
    Job(JobId, JobEvent),
}

/// A message of a job.
#[derive(Debug)]
pub enum JobEvent {
    Progress(Report),
    /// The job ended (sent once, last).
    Done(Result<Output, JobError>),
}

/// Progress of a job.
#[derive(Debug)]
pub enum Report {
    /// What the integrator gathered since its previous snapshot; the slot is its place in
    /// the integrator's bounded queue, given back when dropped (the dashboard keeps it until
    /// the snapshot is on screen).
    Snapshot(Box<Snapshot>, Slot),
    /// One finished column of the sweep.
    Column(Box<Column>),
    /// Runs of the tuning scan done out of the total.
    Tuning { done: usize, total: usize },
}

/// The result of a job.
#[derive(Debug)]
pub enum Output {
    /// The job ran until it was stopped (the integrator, the terminal reader).
    Stopped,
    Orbit(Box<OrbitOverlay>),
    Basins(Box<BasinMap>),
    /// The periodic branches across the bifurcation view's range.
    Skeleton(Box<Skeleton>),
    /// The sweep ended: ran to completion (true) or was cancelled.
    Sweep {
        complete: bool,
    },
    /// The tuning scan's rows: for each value of the gain, one row per start state.
    ControlScan(Vec<Vec<ScanRow>>),
    /// The folder an export made and the files it wrote there.
    Export {
        folder: std::path::PathBuf,
        files: Vec<std::path::PathBuf>,
    },
}

/// Why a job has no result.
#[derive(Debug, Clone, PartialEq)]
pub enum JobError {
    /// The computation failed (the reason).
    Failed(String),
    /// The job's thread panicked (the panic's message).
    Panicked(String),
}

static NEXT_SERIAL: AtomicU64 = AtomicU64::new(1);

thread_local! {
    /// The panic of this job thread as the dashboard's panic hook saw it (with its location).
    static PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Is the current thread a job's (or a thread pool of one)?
pub fn is_job_thread() -> bool {
    std::thread::current()
        .name()
        .is_some_and(|n| n.starts_with(THREAD_PREFIX))
}

/// Keep a job thread's panic, location included, for its [`JobError::Panicked`] (the dashboard's
/// panic hook calls this instead of printing over the screen).
pub fn record_panic(info: &PanicHookInfo) {
    let text = info.to_string();
    PANIC.with(|p| *p.borrow_mut() = Some(text));
}

/// The text of a panic payload (`panic!` with a literal or a formatted message).
pub fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(a panic without a message)".into()
    }
}

/// What a job's work sees: its cancel flag and the channel its reports go to.
#[derive(Debug)]
pub struct JobContext {
    id: JobId,
    cancel: Arc<AtomicBool>,
    events: Sender<Event>,
}

impl JobContext {
    /// Send a progress report; false when nobody receives any more (the job should stop).
    pub fn report(&self, report: Report) -> bool {
        self.send(Event::Job(self.id, JobEvent::Progress(report)))
    }

    /// Send an event of another kind (the terminal reader's keys); false when nobody receives.
    pub fn send(&self, event: Event) -> bool {
        self.events.send(event).is_ok()
    }

    /// Has the job been cancelled?
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// The cancel flag itself (for computations that take one).
    pub fn cancel_flag(&self) -> &AtomicBool {
        &self.cancel
    }
}

/// A job running on its thread. Dropping it cancels it without waiting.
#[derive(Debug)]
pub struct Job {
    id: JobId,
    cancel: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Job {
    /// Start `work` on a new thread of `kind`; its result (or its panic) is sent to `events`
    /// when it returns.
    pub fn spawn<F>(kind: JobKind, events: &Sender<Event>, work: F) -> std::io::Result<Job>
    where
        F: FnOnce(&JobContext) -> Result<Output, String> + Send + 'static,
    {
        let id = JobId {
            kind,
            serial: NEXT_SERIAL.fetch_add(1, Ordering::Relaxed),
        };
        let cancel = Arc::new(AtomicBool::new(false));
        let context = JobContext {
            id,
            cancel: Arc::clone(&cancel),
            events: events.clone(),
        };
        let thread = std::thread::Builder::new()
            .name(kind.thread_name().into())
            .spawn(move || {
                let result = match catch_unwind(AssertUnwindSafe(|| work(&context))) {
                    Ok(Ok(output)) => Ok(output),
                    Ok(Err(reason)) => Err(JobError::Failed(reason)),
                    Err(payload) => Err(JobError::Panicked(
                        PANIC
                            .with(|p| p.borrow_mut().take())
                            .unwrap_or_else(|| panic_message(payload.as_ref())),
                    )),
                };
                // nobody listens once the dashboard has closed
                let _ = context.send(Event::Job(id, JobEvent::Done(result)));
            })?;
        Ok(Job {
            id,
            cancel,
            thread: Some(thread),
        })
    }

    pub fn id(&self) -> JobId {
        self.id
    }

    /// Raise the cancel flag (the job stops at its next check).
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// The cancel flag (for tests).
    pub fn cancel_flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.cancel)
    }

    /// Has the thread ended?
    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(JoinHandle::is_finished)
    }

    /// Wait for the thread to end; Err with the message if it panicked outside the job's work.
    pub fn join(mut self) -> std::result::Result<(), String> {
        match self.thread.take() {
            Some(t) => t.join().map_err(|p| panic_message(p.as_ref())),
            None => Ok(()),
        }
    }
}

impl Drop for Job {
    fn drop(&mut self) {
        self.cancel();
    }
}

/// A bounded number of reports in flight: the sender takes a [`Slot`] per report and sends
/// nothing while all are out; the receiver gives one back by dropping the report.
#[derive(Debug, Clone)]
pub struct Slots {
    out: Arc<AtomicUsize>,
    max: usize,
}

/// One report's place in a [`Slots`] bound.
#[derive(Debug)]
pub struct Slot(Arc<AtomicUsize>);

impl Slots {
    pub fn new(max: usize) -> Self {
        Slots {
            out: Arc::new(AtomicUsize::new(0)),
            max,
        }
    }

    /// A slot, or None while `max` reports are still unread.
    pub fn take(&self) -> Option<Slot> {
        if self.out.load(Ordering::Acquire) >= self.max {
            return None;
        }
        self.out.fetch_add(1, Ordering::AcqRel);
        Some(Slot(Arc::clone(&self.out)))
    }
}

impl Drop for Slot {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::AcqRel);
    }
}

/// The one event channel: jobs (and the terminal reader) send, the event loop receives.
#[derive(Debug)]
pub struct Inbox {
    tx: Sender<Event>,
    rx: Receiver<Event>,
}

impl Default for Inbox {
    fn default() -> Self {
        let (tx, rx) = mpsc::channel();
        Inbox { tx, rx }
    }
}

impl Inbox {
    /// Where jobs send.
    pub fn sender(&self) -> &Sender<Event> {
        &self.tx
    }

    /// The next event if one is queued (never waits). The inbox holds a sender itself, so the
    /// channel never disconnects: None means nothing is queued.
    pub fn try_recv(&self) -> Option<Event> {
        self.rx.try_recv().ok()
    }

    /// Wait up to `timeout` for the next event (None: nothing came).
    pub fn recv_timeout(&self, timeout: Duration) -> Option<Event> {
        self.rx.recv_timeout(timeout).ok()
    }
}
