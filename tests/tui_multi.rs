//! The many-trajectories mode: its lanes (one SIMD ensemble) against the scalar stepper, its
//! λ1 (two nearby trajectories in the ensemble) against the scalar two-trajectory method, and
//! coexisting attractors told apart by their classifications.

mod common;

use std::f64::consts::TAU;

use pendulab::analysis::lyapunov::largest_lyapunov_two_trajectory;
use pendulab::analysis::Attractor;
use pendulab::integrate::{Rk4, Trajectory};
use pendulab::model::{wrap_angle, Model};
use pendulab::tui::app::{App, AppOptions};
use pendulab::tui::protocol::{Command, MultiSnapshot};
use pendulab::tui::worker::Worker;
use ratatui::crossterm::event::{
    KeyCode, KeyEvent, KeyModifiers, MouseButton, MouseEvent, MouseEventKind,
};

use common::{insta_settings, screen};

fn multi_of(w: &mut Worker) -> MultiSnapshot {
    w.take_snapshot().multi.expect("the mode is on")
}

/// Distance of two angles on the circle.
fn angle_gap(a: f64, b: f64) -> f64 {
    wrap_angle(a - b).abs()
}

#[test]
fn lanes_repeat_the_scalar_stepper() {
    let p = common::preset("basins-coexisting", &[]);
    let mut w = Worker::new(p.clone(), common::config()).unwrap();
    w.step_periods(3);
    w.apply(Command::SetMulti(true));
    let starts = [[0.5, 0.3], [-2.0, 1.5], [3.0, -2.0], [1.0, 2.5]];
    for x in starts {
        w.apply(Command::MultiAdd(x));
    }
    w.step_periods(7);
    // one more, added later on the same grid
    w.apply(Command::MultiAdd([-0.7, -0.4]));
    let n = 150;
    w.step_periods(n);
    let m = multi_of(&mut w);
    assert_eq!(m.lanes.len(), 6, "the current state and five starts");
    let model = Model::new(p.params).unwrap();
    for lane in &m.lanes {
        let rk = Rk4::new(model, p.run.section, p.run.steps_per_period, lane.start_tau);
        let mut t = Trajectory::new(rk, lane.start);
        let periods = ((m.tau - lane.start_tau) / t.rk.period).round() as usize;
        t.skip_periods(periods).unwrap();
        assert!((t.tau() - m.tau).abs() < 1e-9);
        // β unwrapped is the same to rounding (whole turns put back by the lane), v too
        let db = (lane.state[0] - t.x[0]).abs();
        let dv = (lane.state[1] - t.x[1]).abs();
        assert!(
            db < 1e-8 * (1.0 + t.x[0].abs()) && dv < 1e-8,
            "lane {} from {:?}: {:?} against the scalar {:?}",
            lane.id,
            lane.start,
            lane.state,
            t.x
        );
        assert!(angle_gap(lane.state[0], t.x[0]) < 1e-8);
    }
}

#[test]
fn lane_lambda1_agrees_with_the_scalar_two_trajectory_method() {
    let p = common::preset("chaos", &[]);
    let mut w = Worker::new(p.clone(), common::config()).unwrap();
    w.apply(Command::SetMulti(true));
    let periods = 3000;
    w.step_periods(periods + 20);
    let m = multi_of(&mut w);
    let lane = &m.lanes[0];
    let est = lane.lambda1.as_ref().expect("λ1 after 3000 periods");
    assert_eq!(est.periods, periods);
    // the same chaotic attractor by the scalar method, from the same start
    let rk = Rk4::new(
        Model::new(p.params).unwrap(),
        p.run.section,
        p.run.steps_per_period,
        lane.start_tau,
    );
    let scalar = largest_lyapunov_two_trajectory(rk, lane.start, 20, periods).unwrap();
    let (a, b) = (est.exponents[0], scalar.exponents[0]);
    let tol = 3.0 * (est.error[0] + scalar.error[0]) + 0.01;
    assert!(a > 0.0 && b > 0.0, "chaos has λ1 > 0: {a}, {b}");
    assert!(
        (a - b).abs() < tol,
        "lanes λ1 {a} against scalar {b} (tol {tol})"
    );
}

#[test]
fn coexisting_attractors_are_told_apart() {
    let p = common::preset("basins-coexisting", &[]);
    let mut w = Worker::new(p.clone(), common::config()).unwrap();
    let mut app = App::new(p.clone(), AppOptions::default());
    w.apply(Command::SetMulti(true));
    // starts spread over the box: several of the five attractors are reached
    for k in 0..7 {
        let b = -3.0 + 0.9 * k as f64;
        let v = if k % 2 == 0 { 2.2 } else { -2.2 };
        w.apply(Command::MultiAdd([b, v]));
    }
    for _ in 0..4 {
        w.step_periods(150);
        app.apply(w.take_snapshot());
    }
    let lanes = &app.live().traces().multi.lanes;
    assert_eq!(lanes.len(), 8);
    let classes: Vec<(usize, i64)> = lanes
        .iter()
        .map(|l| match l.attractor {
            Some(Attractor::Periodic { period, rotation }) => {
                (period, (rotation * 2.0).round() as i64)
            }
            ref other => panic!("lane {} not periodic: {other:?}", l.id),
        })
        .collect();
    let mut distinct = classes.clone();
    distinct.sort();
    distinct.dedup();
    assert!(distinct.len() >= 2, "one class for all starts: {classes:?}");
    // a rotation's section points advance by whole turns, an oscillation's do not
    for l in lanes {
        if let Some(Attractor::Periodic { rotation, .. }) = l.attractor {
            let turns = (l.state[0] - l.start[0]) / TAU;
            if rotation.abs() < 1e-9 {
                assert!(
                    turns.abs() < 2.0,
                    "oscillation of lane {} turned {turns}",
                    l.id
                );
            }
        }
    }
}

/// An App in the many-trajectories mode on the coexisting attractors, fed like the thread.
fn multi_app(starts: &[[f64; 2]], periods: usize, options: AppOptions) -> App {
    let p = common::preset("basins-coexisting", &[]);
    let mut w = Worker::new(p.clone(), common::config()).unwrap();
    let mut app = App::new(p, options);
    app.handle_key(KeyEvent::new(KeyCode::Char('m'), KeyModifiers::NONE));
    for c in app.take_commands() {
        w.apply(c);
    }
    for &x in starts {
        w.apply(Command::MultiAdd(x));
    }
    for _ in 0..5 {
        w.step_periods(periods / 5);
        app.apply(w.take_snapshot());
    }
    app
}

const STARTS: [[f64; 2]; 4] = [[-3.0, 2.2], [-2.1, -2.2], [0.6, 2.2], [2.4, -2.2]];

#[test]
fn multi_mode_snapshot_and_marks_without_colour() {
    let app = multi_app(&STARTS, 400, AppOptions::default());
    let lanes = &app.live().traces().multi.lanes;
    assert_eq!(lanes.len(), 5);
    let s = screen(&app, 120, 40);
    // every trajectory's mark is on the screen, and its line in the legend
    for l in lanes {
        assert!(s.contains(l.marker()), "mark {} missing", l.marker());
        assert!(s.contains(&format!("{} {}", l.marker(), l.id + 1)));
    }
    // the single run is held while the lanes run: the status bar, the spectrum and the
    // exponents say so
    assert!(s.contains("5 trajectories · single run held"), "{s}");
    assert!(s.matches("held").count() >= 3, "{s}");
    insta_settings().bind(|| insta::assert_snapshot!("multi_120x40", s));
    let ascii = multi_app(
        &STARTS,
        400,
        AppOptions {
            ascii: true,
            ..AppOptions::default()
        },
    );
    let s = screen(&ascii, 120, 40);
    assert!(s.is_ascii());
    for c in ['*', '+', 'x', 'o', '#'] {
        assert!(s.contains(c), "ASCII mark {c} missing");
    }
}

#[test]
fn a_click_adds_a_trajectory_in_multi_mode() {
    let mut app = multi_app(&[], 10, AppOptions::default());
    app.resize(120, 40);
    let click = MouseEvent {
        kind: MouseEventKind::Down(MouseButton::Left),
        column: 20,
        row: 10,
        modifiers: KeyModifiers::NONE,
    };
    app.handle_mouse(click);
    let cmds = app.take_commands();
    assert!(
        matches!(cmds.as_slice(), [Command::MultiAdd(_)]),
        "{cmds:?}"
    );
    app.handle_key(KeyEvent::new(KeyCode::Char('M'), KeyModifiers::NONE));
    let Some(Command::MultiAdd([b, v])) = app.take_commands().pop() else {
        panic!("M adds a trajectory");
    };
    assert!(b.abs() <= std::f64::consts::PI && v.is_finite());
}
