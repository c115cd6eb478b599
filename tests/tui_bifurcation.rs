//! The dashboard's Bifurcation view (`B`): keys on `App` alone, a snapshot of a finished sweep
//! fed synchronously from `run_sweep` (deterministic: no thread, no clock), and the sweep
//! thread stopping when the view is left or the parameters change.

mod common;

use std::sync::atomic::Ordering;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use common::{insta_settings, screen};
use pendulab::analysis::bifurcation::{run_sweep, Column};
use pendulab::tui::app::{App, AppOptions, Mode};
use pendulab::tui::bifurcation::{SweepStatus, SWEEP_COLUMNS};
use pendulab::tui::job::{Event, JobEvent, JobId, Output, Report};
use pendulab::tui::protocol::Command;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

fn manual() -> AppOptions {
    AppOptions {
        background_sweeps: false,
        ..AppOptions::default()
    }
}

fn press(app: &mut App, code: KeyCode) {
    app.handle_key(KeyEvent::new(code, KeyModifiers::NONE));
}

/// Run the view's sweep here, synchronously, and feed every column to the App.
fn feed_sweep(app: &mut App) -> Vec<Column> {
    let spec = app.bifurcation().unwrap().spec().cloned().unwrap();
    let got = Mutex::new(Vec::new());
    let d = run_sweep(&spec, |c| got.lock().unwrap().push(c.clone()), None).unwrap();
    assert!(d.complete);
    let view = app.bifurcation_mut().unwrap();
    for c in got.into_inner().unwrap() {
        view.accept(&c);
    }
    view.finish(true, None);
    d.columns
}

#[test]
fn d_opens_the_view_around_the_selected_value_and_d_or_esc_close_it() {
    let mut a = App::new(common::preset("chaos", &[]), manual());
    press(&mut a, KeyCode::Char('D'));
    assert_eq!(a.mode(), Mode::Bifurcation);
    let v = a.bifurcation().unwrap();
    assert_eq!(v.param(), "gamma");
    assert_eq!(v.values().len(), SWEEP_COLUMNS);
    // ±10 % around γ = 2.1, the live value under the cursor
    let (from, to) = v.range().unwrap();
    assert!((from - 1.89).abs() < 1e-12 && (to - 2.31).abs() < 1e-12);
    assert!((v.cursor_value().unwrap() - 2.1).abs() <= 0.5 * (to - from) / 199.0 + 1e-12);
    // dashboard keys do not leak in: → moves the cursor, it does not change γ
    press(&mut a, KeyCode::Right);
    assert_eq!(a.params().gamma, 2.1);
    assert!(a.take_commands().is_empty());
    press(&mut a, KeyCode::Esc);
    assert_eq!(a.mode(), Mode::Dashboard);
    press(&mut a, KeyCode::Char('D'));
    assert_eq!(a.mode(), Mode::Bifurcation);
    press(&mut a, KeyCode::Char('D'));
    assert_eq!(a.mode(), Mode::Dashboard);
    // another parameter: the one selected is swept
    press(&mut a, KeyCode::Down);
    press(&mut a, KeyCode::Char('D'));
    assert_eq!(a.bifurcation().unwrap().param(), "eta");
    // the status bar shows the view's keys, and only keys that work there (B does not)
    let s = screen(&a, 120, 40);
    assert!(s.contains("Esc back"), "{s}");
    assert!(!s.contains("B/Esc"), "{s}");
}

#[test]
fn cursor_moves_and_clamps_and_the_range_keys_restart() {
    let mut a = App::new(common::preset("chaos", &[]), manual());
    press(&mut a, KeyCode::Char('D'));
    let start = a.bifurcation().unwrap().cursor();
    press(&mut a, KeyCode::Left);
    press(&mut a, KeyCode::Char('h'));
    assert_eq!(a.bifurcation().unwrap().cursor(), start - 2);
    press(&mut a, KeyCode::Char('L'));
    assert_eq!(a.bifurcation().unwrap().cursor(), start + 8);
    for _ in 0..30 {
        a.handle_key(KeyEvent::new(KeyCode::Right, KeyModifiers::SHIFT));
    }
    assert_eq!(a.bifurcation().unwrap().cursor(), SWEEP_COLUMNS - 1);
    for _ in 0..30 {
        press(&mut a, KeyCode::Char('H'));
    }
    assert_eq!(a.bifurcation().unwrap().cursor(), 0);
    // + zooms in (halves the range around the same live value), − zooms out (doubles it)
    press(&mut a, KeyCode::Char('+'));
    let (f, t) = a.bifurcation().unwrap().range().unwrap();
    assert!((f - 1.995).abs() < 1e-12 && (t - 2.205).abs() < 1e-12);
    press(&mut a, KeyCode::Char('-'));
    press(&mut a, KeyCode::Char('-'));
    let (f, t) = a.bifurcation().unwrap().range().unwrap();
    assert!((f - 1.68).abs() < 1e-12 && (t - 2.52).abs() < 1e-12);
    assert_eq!(a.mode(), Mode::Bifurcation);
}

#[test]
fn a_range_leaving_the_valid_model_is_cut_to_its_valid_side() {
    // d must stay below 1: ±10 % around 0.95 crosses it, so the view sweeps 0.855 … 0.95
    let mut a = App::new(common::preset("chaos", &["d=0.95"]), manual());
    for _ in 0..4 {
        press(&mut a, KeyCode::Down);
    }
    assert_eq!(a.selected_name(), "d");
    press(&mut a, KeyCode::Char('D'));
    let v = a.bifurcation().unwrap();
    assert_eq!(v.status(), &SweepStatus::Running);
    let (f, t) = v.range().unwrap();
    assert!((f - 0.855).abs() < 1e-12 && (t - 0.95).abs() < 1e-12);
}

#[test]
fn enter_jumps_the_live_panes_to_the_cursor_value() {
    let mut a = App::new(common::preset("period-doubling", &[]), manual());
    press(&mut a, KeyCode::Char('D'));
    for _ in 0..20 {
        press(&mut a, KeyCode::Left);
    }
    let target = a.bifurcation().unwrap().cursor_value().unwrap();
    assert!(target < 2.02);
    a.take_commands();
    press(&mut a, KeyCode::Enter);
    assert_eq!(a.mode(), Mode::Dashboard);
    assert_eq!(a.params().gamma, target);
    // through the same command as a parameter edit
    let cmds = a.take_commands();
    assert!(
        matches!(cmds.as_slice(), [Command::SetParams(p)] if p.gamma == target),
        "{cmds:?}"
    );
    assert!(a.message().unwrap().text.starts_with("gamma = "));
}

#[test]
fn snapshot_of_a_finished_sweep_through_the_cascade() {
    // γ 1.93, range narrowed to ±5 %: 1.8335 … 2.0265, below the onset of chaos near 2.03
    let mut a = App::new(common::preset("period-doubling", &["gamma=1.93"]), manual());
    press(&mut a, KeyCode::Char('D'));
    press(&mut a, KeyCode::Char('+'));
    let columns = feed_sweep(&mut a);
    // the diagram is the cascade: the first period-2, period-4 and period-8 values in order
    let first = |p: usize| {
        columns
            .iter()
            .find(|c| c.period() == Some(p))
            .map(|c| c.value)
    };
    let (p2, p4, p8) = (first(2).unwrap(), first(4).unwrap(), first(8).unwrap());
    assert!(p2 < p4 && p4 < p8, "{p2} {p4} {p8}");
    // MODEL: γ 1.9 period-2, 1.98 period-4, 2.02 period-8
    assert!(
        p2 <= 1.9 && p4 <= 1.98 + 0.005 && p8 <= 2.02 + 0.005,
        "{p2} {p4} {p8}"
    );
    let v = a.bifurcation().unwrap();
    assert_eq!(v.received(), SWEEP_COLUMNS);
    // the cursor reads the column under it
    let cursor = v.cursor_column().unwrap().describe();
    assert!(cursor.contains("100 points"), "{cursor}");
    insta_settings().bind(|| {
        insta::assert_snapshot!("bifurcation_120x40", screen(&a, 120, 40));
    });
    press(&mut a, KeyCode::Char('o'));
    assert_eq!(
        a.bifurcation().unwrap().observable(),
        pendulab::analysis::Observable::V
    );
    a.set_ascii(true);
    let s = screen(&a, 80, 24);
    assert!(s.is_ascii(), "non-ASCII glyph in --ascii mode:\n{s}");
    insta_settings().bind(|| insta::assert_snapshot!("bifurcation_v_ascii_80x24", s));
}

/// What sweep job `id` sent up to its end, read straight from the App's event channel (the App
/// does not take it in here): the columns, and whether it completed (None if it did not end
/// within a minute).
fn sent_until_done(a: &App, id: JobId) -> (usize, Option<bool>) {
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut columns = 0;
    while let Some(e) = a
        .inbox()
        .recv_timeout(deadline.saturating_duration_since(Instant::now()))
    {
        match e {
            Event::Job(i, JobEvent::Progress(Report::Column(_))) if i == id => columns += 1,
            Event::Job(i, JobEvent::Done(r)) if i == id => {
                return (
                    columns,
                    Some(matches!(r, Ok(Output::Sweep { complete: true }))),
                )
            }
            _ => {}
        }
    }
    (columns, None)
}

#[test]
fn leaving_the_view_or_changing_a_parameter_cancels_the_sweep_thread() {
    let mut a = App::new(common::preset("chaos", &[]), AppOptions::default());
    press(&mut a, KeyCode::Char('D'));
    let job = a
        .bifurcation()
        .unwrap()
        .job()
        .expect("the sweep runs as a job");
    let (flag, id) = (job.cancel_flag(), job.id());
    assert!(!flag.load(Ordering::Relaxed));
    press(&mut a, KeyCode::Esc);
    assert!(flag.load(Ordering::Relaxed), "leaving did not cancel");
    assert_eq!(a.bifurcation().unwrap().status(), &SweepStatus::Cancelled);
    let (columns, complete) = sent_until_done(&a, id);
    // the thread ended early, saying so, after at most the batches it had started
    assert_eq!(complete, Some(false));
    assert!(columns < SWEEP_COLUMNS, "{columns} columns");

    // a parameter change (here from outside the view) stops the sweep of the old parameters
    press(&mut a, KeyCode::Char('D'));
    let job = a.bifurcation().unwrap().job().unwrap();
    let (flag, id) = (job.cancel_flag(), job.id());
    a.set_param("eta", 2.05);
    assert!(
        flag.load(Ordering::Relaxed),
        "a parameter change did not cancel"
    );
    let (_, complete) = sent_until_done(&a, id);
    assert_eq!(complete, Some(false));
}

#[test]
fn a_background_sweep_delivers_every_column() {
    // the path the event loop takes: the job's columns arrive through the App's event channel
    // (the deadline only guards against a hang; nothing is timed)
    let mut a = App::new(common::preset("chaos", &[]), AppOptions::default());
    press(&mut a, KeyCode::Char('D'));
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while a.bifurcation().unwrap().status() == &SweepStatus::Running {
        assert!(
            std::time::Instant::now() < deadline,
            "the sweep never ended"
        );
        a.pump();
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let v = a.bifurcation().unwrap();
    assert!(
        matches!(v.status(), SweepStatus::Complete { .. }),
        "{:?}",
        v.status()
    );
    assert_eq!(v.received(), SWEEP_COLUMNS);
    assert!(v.columns().iter().all(Option::is_some));
}

#[test]
fn non_finite_points_are_filtered_and_an_invalid_range_says_why() {
    use pendulab::analysis::bifurcation::Direction;
    use pendulab::tui::bifurcation::{BifurcationView, ViewColumn};
    let c = Column {
        index: 0,
        value: 2.0,
        direction: Direction::Up,
        points: vec![[f64::NAN, 1.0], [7.0, 0.25], [1.0, f64::NEG_INFINITY]],
        lambda1: None,
        attractor: None,
        diverged: None,
    };
    let v = ViewColumn::from_column(&c);
    assert_eq!(v.v, vec![0.25]);
    assert!(
        (v.beta[0] - (7.0 - std::f64::consts::TAU)).abs() < 1e-12,
        "β wrapped"
    );
    // d = 0.2 ± 5: neither side stays in 0 ≤ d < 1
    let p = common::preset("chaos", &[]);
    let view = BifurcationView::start(
        &p,
        &p.params,
        "d",
        5.0,
        pendulab::analysis::Observable::Beta,
        false,
        None,
    );
    match view.status() {
        SweepStatus::Failed(e) => assert!(e.contains("d cannot be swept around 0.2"), "{e}"),
        s => panic!("{s:?}"),
    }
    assert!(view.values().is_empty() && view.cursor_value().is_none());
}

#[test]
fn the_sweep_starts_from_the_live_state_once_there_is_one() {
    // before any snapshot: the preset's initial state
    let mut a = App::new(common::preset("chaos", &["gamma=1.9"]), manual());
    press(&mut a, KeyCode::Char('D'));
    let v = a.bifurcation().unwrap();
    assert_eq!(v.spec().unwrap().base.x0, a.preset().x0);
    assert!(!v.from_live_state());
    // after the worker ran: the state it reported, on the attractor the dashboard shows
    let mut a = common::app_after("chaos", &["gamma=1.9"], 50, manual());
    assert!(a.live().state().iter().all(|x| x.is_finite()) && a.live().state() != a.preset().x0);
    press(&mut a, KeyCode::Char('D'));
    let v = a.bifurcation().unwrap();
    assert_eq!(v.spec().unwrap().base.x0, a.live().state());
    assert!(v.from_live_state());
}
