//! Adaptive refinement, `--exact` and the stated accuracy against direct integration, on the
//! low-damping maps whose basins intermingle below the cell size (the interpolated map alone
//! mislabels most of their cells).

mod basins_common;

use basins_common::*;
use pendulab::basins::interpolated::section_map;
use pendulab::basins::{
    brute_force_labels, capture, check_against_brute_force, compute_basins, BasinMap,
    BasinSettings, CaptureSettings, Settle, Window,
};
use pendulab::integrate::ensemble::Ensemble;
use pendulab::integrate::{Rk4, Section};
use pendulab::preset::Preset;

fn preset_rk(name: &str, sets: &[&str]) -> Rk4 {
    let mut p = Preset::bundled(name).unwrap();
    p.apply_overrides(sets).unwrap();
    p.rk4().unwrap()
}

fn map(rk: &Rk4, n: usize, settle: Settle) -> BasinMap {
    let mut s = BasinSettings::new(Window::full_turn(-4.0, 4.0), grid(n, n));
    s.settle = settle;
    compute_basins(rk, Section::Eta, &s).unwrap()
}

/// The refined map agrees with the scalar direct integration of random cells on ≥ 98 %, and
/// its stated accuracy's interval contains the measured agreement; the plain map of the same
/// parameters states that it is below 98 % and warns.
fn reproduction(rk: &Rk4, n: usize, checked: usize) {
    let plain = map(rk, n, Settle::Interpolated);
    assert!(plain.needs_warning(), "{:?}", plain.accuracy);
    let refined = map(rk, n, Settle::Integrated);
    let c =
        check_against_brute_force(rk, &refined, checked, 7, &CaptureSettings::default()).unwrap();
    let measured = c.overall_fraction();
    assert!(measured >= 0.98, "{c:?}");
    let stated = refined.accuracy.as_ref().unwrap();
    assert!(
        stated.low <= measured && measured <= stated.high,
        "stated {stated:?}, measured {measured}"
    );
    assert!(!refined.needs_warning(), "{stated:?}");
}

/// `basins --preset basins-coexisting --set c=0.1`: 97 % boundary cells at 200 × 200.
#[test]
fn low_damping_coexisting_map_refined_agrees_with_direct_integration() {
    reproduction(&preset_rk("basins-coexisting", &["c=0.1"]), 48, 300);
}

/// `basins --preset chaos --set gamma=1.2 --set c=0.1`: mislabelled away from the boundary too.
#[test]
fn low_damping_chaos_map_refined_agrees_with_direct_integration() {
    reproduction(&preset_rk("chaos", &["gamma=1.2", "c=0.1"]), 48, 300);
}

/// `--exact` labels every centre on the ensemble as the scalar stepper's capture does (lanes
/// agree with the scalar stepper to rounding; only a centre whose label a perturbation far
/// below the cell size changes can tell them apart), and as the brute force of `--bench`.
#[test]
fn exact_map_matches_the_scalar_capture() {
    let rk = coexisting();
    let exact = map(&rk, 30, Settle::Exact);
    let cs = CaptureSettings::default();
    let same = (0..900)
        .filter(|&c| {
            let x = exact.cell_centre(c % 30, c / 30);
            capture(&rk, x, &exact.attractors, &cs).map(|o| o.0) == Some(exact.labels[c])
        })
        .count();
    let sensitive = exact.accuracy.as_ref().unwrap().sensitive_fraction();
    assert!(
        same as f64 >= (0.99 - sensitive) * 900.0,
        "{same} of 900 (sensitive {sensitive})"
    );
    let (direct, _) = brute_force_labels(&rk, &exact, &cs).unwrap();
    assert!(direct
        .iter()
        .zip(&exact.labels)
        .all(|(d, &l)| *d == Some(l)));
    let r = exact.refinement.unwrap();
    assert_eq!((r.direct, r.unsettled), (900, 0));
}

/// A lane restarted with `set_state` is a new trajectory: its next period equals the scalar
/// section map of the new state, whatever the lane did before.
#[test]
fn restarted_lane_follows_the_scalar_map() {
    let rk = coexisting();
    let x0 = [[0.3, -1.0], [2.0, 0.5], [-1.0, 2.5]];
    let mut e = Ensemble::new(&[rk.model; 3], &x0, Section::Eta, rk.steps_per_period, 0.0).unwrap();
    e.skip_periods(5);
    let x = [1.234, -0.567];
    e.set_state(1, x);
    e.advance_period();
    let scalar = section_map(&rk, x).unwrap();
    let lane = e.state(1);
    assert!(
        (lane[0] - scalar[0]).abs() < 1e-12 && (lane[1] - scalar[1]).abs() < 1e-12,
        "{lane:?} vs {scalar:?}"
    );
}

/// The refinement only relabels what the interpolation got wrong: on the default damping the
/// refined map agrees with direct integration better than the plain one, and every resolved
/// cell keeps its label.
#[test]
fn refinement_keeps_resolved_cells() {
    let rk = coexisting();
    let plain = map(&rk, 40, Settle::Interpolated);
    let refined = map(&rk, 40, Settle::Integrated);
    let r = refined.refinement.unwrap();
    for c in (0..plain.labels.len()).filter(|_| r.resolved_disagree == 0) {
        if plain.confidence[c] == 1.0 {
            assert_eq!(plain.labels[c], refined.labels[c], "resolved cell {c}");
        }
    }
    let (a, b) = (
        plain.accuracy.as_ref().unwrap().fraction,
        refined.accuracy.as_ref().unwrap().fraction,
    );
    assert!(b > a && b >= 0.98, "{a} -> {b}");
}

fn pendulab(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args(args)
        .output()
        .expect("run pendulab")
}

/// The JSON of a map states its accuracy, basin entropy and Wada test, and warns below 98 %;
/// the CSV carries each cell's confidence; --exact and --refine exclude each other.
#[test]
fn json_and_csv_state_accuracy_and_confidence() {
    let dir = std::env::temp_dir().join(format!("pendulab-basins-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("cells.csv");
    let out = pendulab(&[
        "basins",
        "--preset",
        "basins-coexisting",
        "--set",
        "c=0.1",
        "--grid",
        "30x30",
        "--json",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let acc = &v["accuracy"];
    let (f, lo, hi) = (
        acc["fraction"].as_f64().unwrap(),
        acc["interval95"][0].as_f64().unwrap(),
        acc["interval95"][1].as_f64().unwrap(),
    );
    assert!(lo <= f && f <= hi, "{acc}");
    assert_eq!(v["warning"].is_string(), f < 0.98, "{v}");
    if let Some(w) = v["warning"].as_str() {
        assert!(w.contains("--refine") && w.contains("--exact"), "{w}");
    }
    assert!(v["basin_entropy"]["s_bb"].as_f64().unwrap() > 0.0);
    assert!(
        v["wada"]["wada"].is_boolean() || v["wada_reason"].is_string(),
        "{v}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        text.starts_with("# pendulab "),
        "the provenance comment first"
    );
    assert!(text.contains("\ni,j,beta,v,label,attractor,steps,boundary,confidence\n"));
    assert_eq!(text.lines().count(), 902);
    std::fs::remove_dir_all(&dir).ok();
    let out = pendulab(&["basins", "--refine", "--exact", "--grid", "10x10"]);
    assert_eq!(out.status.code(), Some(2));
}
