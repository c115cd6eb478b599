//! The worker on its thread: commands are applied in the order sent, and snapshots keep coming
//! while the UI is busy (the worker never waits for the UI). No timing is asserted.

mod common;

use std::sync::mpsc::{self, Receiver};
use std::time::Duration;

use pendulab::tui::job::{Event, JobEvent, Report};
use pendulab::tui::protocol::{Command, Snapshot};
use pendulab::tui::speed::Speed;
use pendulab::tui::worker::thread::WorkerHandle;
use pendulab::tui::worker::Worker;

const PATIENCE: Duration = Duration::from_secs(20);

/// The snapshot of an event from the worker (taking it gives its place in the queue back).
fn snapshot_of(e: Event) -> Option<Snapshot> {
    match e {
        Event::Job(_, JobEvent::Progress(Report::Snapshot(s, _slot))) => Some(*s),
        _ => None,
    }
}

/// The next snapshot within `timeout`.
fn recv_snapshot(events: &Receiver<Event>, timeout: Duration) -> Option<Snapshot> {
    let deadline = std::time::Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        if let Some(s) = snapshot_of(events.recv_timeout(left).ok()?) {
            return Some(s);
        }
    }
}

#[test]
fn commands_in_order_and_snapshots_while_busy() {
    let p = common::preset("chaos", &[]);
    let mut worker = Worker::new(p.clone(), common::config()).unwrap();
    worker.apply(Command::SetSpeed(Speed::Unlimited));
    let (tx, events) = mpsc::channel();
    let handle = WorkerHandle::spawn(worker, &tx).unwrap();
    let gammas: Vec<f64> = (0..10).map(|i| 1.9 + 0.01 * i as f64).collect();
    for g in &gammas {
        let mut q = p.params;
        q.gamma = *g;
        assert!(handle.send(Command::SetParams(q)));
    }
    // every snapshot's parameters are those of the last command it has applied
    let mut seen_applied = 0;
    loop {
        let s = recv_snapshot(&events, PATIENCE).expect("a snapshot");
        assert!(
            s.commands_applied >= seen_applied,
            "applied count went back"
        );
        seen_applied = s.commands_applied;
        // command 1 was SetSpeed (applied before spawning); then the ten SetParams
        if s.commands_applied >= 2 {
            let k = (s.commands_applied - 2) as usize;
            assert_eq!(s.params.gamma, gammas[k]);
        }
        if s.commands_applied == 11 {
            break;
        }
    }
    // the UI is busy: nothing is read for a while; the worker keeps integrating
    std::thread::sleep(Duration::from_millis(300));
    let mut queued = Vec::new();
    while let Ok(e) = events.try_recv() {
        queued.extend(snapshot_of(e));
    }
    assert!(
        !queued.is_empty(),
        "snapshots were queued while the UI was busy"
    );
    let before = queued.last().unwrap().periods_total;
    let later = recv_snapshot(&events, PATIENCE).expect("snapshots keep coming");
    assert!(later.periods_total > before);
    // the data held back while the queue was full arrives with the later snapshots
    assert!(queued.iter().chain([&later]).any(|s| !s.section.is_empty()));
    handle.send(Command::SetPaused(true));
    handle.shutdown().unwrap();
}

#[test]
fn synchronous_step_function_accumulates_after_the_transient() {
    let p = common::preset("chaos", &["gamma=1.9"]);
    let mut w = Worker::new(p.clone(), common::config()).unwrap();
    w.step_periods(50);
    let s = w.take_snapshot();
    // 20 settling periods, then 30 section points and running exponents
    assert_eq!(s.section.len(), 30);
    assert_eq!(s.lyapunov.len(), 30);
    assert_eq!(s.periods_total, 50);
    assert_eq!(s.steps_total, 50 * p.run.steps_per_period as u64);
    // a parameter change keeps the state and restarts the accumulation after the transient
    let state = s.state;
    let mut q = p.params;
    q.gamma = 1.95;
    w.apply(Command::SetParams(q));
    let s2 = w.take_snapshot();
    assert_eq!(s2.state, state);
    assert_eq!(s2.epoch, s.epoch + 1);
    assert_eq!(s2.settling, 20);
    w.step_periods(25);
    let s3 = w.take_snapshot();
    assert_eq!(s3.section.len(), 5);
    assert_eq!(s3.lyapunov.first().map(|l| l.0), Some(1));
    // the running exponents sum to -c (divergence of the flow), well inside the error bar
    let e = s3.estimate.unwrap();
    assert!((e.exponents[0] + e.exponents[1] + p.params.c).abs() < 1e-6);
}

#[test]
fn a_worker_panic_is_reported_with_its_message() {
    use pendulab::tui::job::panic_message;
    let literal = std::panic::catch_unwind(|| panic!("boom")).unwrap_err();
    assert_eq!(panic_message(literal.as_ref()), "boom");
    let formatted = std::panic::catch_unwind(|| panic!("step {} failed", 7)).unwrap_err();
    assert_eq!(panic_message(formatted.as_ref()), "step 7 failed");
    // the dashboard shows it in the panes and the status bar
    let mut app = pendulab::tui::app::App::new(common::preset("chaos", &[]), Default::default());
    app.worker_panicked("panicked at src/x.rs:1:1: boom".into());
    let s = common::screen(&app, 120, 40);
    assert!(s.contains("integrator thread panicked"));
    assert!(s.contains("integrator panicked"));
}
