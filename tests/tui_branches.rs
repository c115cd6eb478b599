//! The bifurcation view's continuation overlay (`c`): the periodic branches found by harmonic
//! balance and continuation against the simulated columns of the same view (two independent
//! methods), the located doubling against the cascade's Hill-function value, and a snapshot.

mod common;

use std::sync::Mutex;
use std::time::Duration;

use common::{insta_settings, screen};
use pendulab::analysis::bifurcation::run_sweep;
use pendulab::analysis::Attractor;
use pendulab::periodic::cascade::{cascade, CascadeConfig};
use pendulab::periodic::ihb_overlay;
use pendulab::periodic::EventKind;
use pendulab::tui::app::{App, AppOptions};
use pendulab::tui::bifurcation::branches::{BranchState, Branches};
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

fn press(app: &mut App, code: KeyCode) {
    app.handle_key(KeyEvent::new(code, KeyModifiers::NONE));
}

/// `period-doubling` at γ = 1.8 (a period-2 rotation): the view sweeps γ over 1.62 … 1.98,
/// which holds the doubling 2 → 4 near 1.950; the sweep is fed synchronously, then `c`
/// continues the orbit under the cursor in a real job.
fn app_with_branches() -> (App, Branches) {
    let p = common::preset("period-doubling", &["gamma=1.8"]);
    let mut a = App::new(
        p,
        AppOptions {
            background_sweeps: false,
            ..AppOptions::default()
        },
    );
    press(&mut a, KeyCode::Char('D'));
    let spec = a.bifurcation().unwrap().spec().cloned().unwrap();
    let got = Mutex::new(Vec::new());
    run_sweep(&spec, |c| got.lock().unwrap().push(c.clone()), None).unwrap();
    let view = a.bifurcation_mut().unwrap();
    for c in got.into_inner().unwrap() {
        view.accept(&c);
    }
    view.finish(true, None);
    press(&mut a, KeyCode::Char('c'));
    assert!(matches!(
        a.bifurcation().unwrap().branches(),
        BranchState::Computing { .. }
    ));
    assert!(a.wait_background(Duration::from_secs(300)));
    let b = match a.bifurcation().unwrap().branches() {
        BranchState::Shown(b) => b.clone(),
        other => panic!("no branches: {other:?}"),
    };
    (a, b)
}

/// The period of the simulated column nearest `value`.
fn column_period(a: &App, value: f64) -> Option<usize> {
    let v = a.bifurcation().unwrap();
    let i = v.nearest_index(value);
    match v.columns()[i].as_ref()?.attractor {
        Some(Attractor::Periodic { period, .. }) => Some(period),
        _ => None,
    }
}

#[test]
fn the_branches_double_where_the_simulated_columns_do_and_where_the_cascade_says() {
    let (a, b) = app_with_branches();
    assert_eq!(b.seed.1, 2, "the cursor's column is the period-2 rotation");
    let pd: Vec<_> = b
        .marks
        .iter()
        .filter(|m| m.kind == EventKind::PeriodDoubling)
        .collect();
    assert_eq!(pd.len(), 1, "{:?}", b.marks);
    let (gamma_pd, period) = (pd[0].value, pd[0].period);
    assert_eq!(period, 2);
    // the simulated columns: period 2 below the doubling, period 4 above it
    assert_eq!(column_period(&a, gamma_pd - 0.01), Some(2));
    assert_eq!(column_period(&a, gamma_pd + 0.01), Some(4));
    // the cascade's value of the same doubling (Newton on Hill's test function, started from
    // a period-2 orbit at γ = 1.8): the overlay's comes from the RK4 monodromy's multiplier
    let p = common::preset("period-doubling", &["gamma=1.8"]);
    let o = ihb_overlay(&p.params, p.x0, 2, 0, 2).unwrap();
    let c = cascade(&o.orbit, &CascadeConfig::new("gamma", 1.8, 1.98), |_| {}).unwrap();
    assert!(
        (c.doublings[0].param - gamma_pd).abs() < 1e-6,
        "cascade {} vs overlay {gamma_pd}",
        c.doublings[0].param
    );
    // the period-2 branch is stable below the doubling and unstable above it; the period-4
    // branch is drawn and stable just past the doubling
    let two: Vec<_> = b
        .branches
        .iter()
        .filter(|br| br.period == 2)
        .flat_map(|br| br.points.iter())
        .collect();
    assert!(two.iter().any(|p| p.value < gamma_pd - 1e-3));
    for p in &two {
        if p.value < gamma_pd - 1e-3 {
            assert!(p.stable, "period-2 at {} should be stable", p.value);
        } else if p.value > gamma_pd + 1e-3 {
            assert!(!p.stable, "period-2 at {} should be unstable", p.value);
        }
        assert_eq!(p.section.len(), 2);
    }
    let four: Vec<_> = b
        .branches
        .iter()
        .filter(|br| br.period == 4)
        .flat_map(|br| br.points.iter())
        .collect();
    assert!(four
        .iter()
        .any(|p| p.stable && p.value > gamma_pd && p.value < gamma_pd + 0.02));
}

#[test]
fn the_overlay_is_drawn_with_its_legend_and_marks() {
    let (a, b) = app_with_branches();
    let s = screen(&a, 120, 40);
    assert!(s.contains("━ stable"), "{s}");
    assert!(s.contains(&format!("{:.6} (2→4)", b.marks[0].value)), "{s}");
    insta_settings().bind(|| insta::assert_snapshot!("tui_bifurcation_branches", s));
}

#[test]
fn c_without_a_periodic_column_says_so_and_starts_nothing() {
    let mut a = App::new(
        common::preset("chaos", &[]),
        AppOptions {
            background_sweeps: false,
            ..AppOptions::default()
        },
    );
    press(&mut a, KeyCode::Char('D'));
    press(&mut a, KeyCode::Char('c'));
    assert!(matches!(
        a.bifurcation().unwrap().branches(),
        BranchState::Off
    ));
    let s = screen(&a, 120, 40);
    assert!(s.contains("no periodic column yet"), "{s}");
}
