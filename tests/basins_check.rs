//! MICM against brute force, zooms, and bad input.

mod basins_common;

use basins_common::*;
use pendulab::basins::{
    box_counting_dimension, check_against_brute_force, compute_basins, uncertainty_dimension, zoom,
    BasinMap, BasinSettings, CaptureSettings, Grid, Settle, Window, SINK,
};
use pendulab::integrate::{Rk4, Section};
use pendulab::model::Model;
use pendulab::preset::Preset;
use pendulab::Error;

/// On the five-attractor preset the MICM labels of a small grid agree with direct integration
/// of the cell centres away from the (fractal) boundaries.
#[test]
fn micm_agrees_with_brute_force_on_a_small_grid() {
    let rk = coexisting();
    let map = full_map(&rk, 100);
    let c = check_against_brute_force(&rk, &map, 400, 3, &CaptureSettings::default()).unwrap();
    assert_eq!(c.unsettled, 0, "{c:?}");
    assert!(c.away_total > 50, "{c:?}");
    assert!(c.away_fraction() >= 0.97, "away from boundaries: {c:?}");
    assert!(c.overall_fraction() >= 0.70, "overall: {c:?}");
    // the five basins are intermingled: their boundary is fractal by both estimates
    let boxes = box_counting_dimension(&map.labels, map.grid, true);
    let uncertainty = uncertainty_dimension(&map.labels, map.grid, true);
    assert!(boxes.dimension > 1.3 && boxes.dimension < 2.0, "{boxes:?}");
    assert!(
        (uncertainty.dimension - boxes.dimension).abs() < 0.2,
        "{uncertainty:?} vs {boxes:?}"
    );
}

/// Integrating the boundary cells (`--refine`) can only bring the labels closer to direct
/// integration; the sorting alone is the least accurate.
#[test]
fn settling_and_refinement_improve_agreement() {
    let rk = coexisting();
    let run = |settle: Settle| {
        let mut s = BasinSettings::new(Window::full_turn(-4.0, 4.0), grid(60, 60));
        s.settle = settle;
        let map = compute_basins(&rk, Section::Eta, &s).unwrap();
        check_against_brute_force(&rk, &map, 600, 11, &CaptureSettings::default())
            .unwrap()
            .overall_fraction()
    };
    let (sorting, settled, refined) = (
        run(Settle::SortingOnly),
        run(Settle::Interpolated),
        run(Settle::Integrated),
    );
    assert!(settled > sorting, "{sorting} -> {settled}");
    assert!(
        refined > settled && refined > 0.95,
        "{settled} -> {refined}"
    );
}

/// A zoom continues the paths that leave it on the full map; its labels must still agree with
/// direct integration.
#[test]
fn zoom_agrees_with_brute_force() {
    let rk = coexisting();
    let full = full_map(&rk, 80);
    let window = Window {
        beta_min: -1.0,
        beta_max: 0.5,
        v_min: -1.0,
        v_max: 1.0,
    };
    let mut s = BasinSettings::new(window, grid(60, 60));
    s.context_v = (-4.0, 4.0);
    let z = zoom(&rk, Section::Eta, &full, window, grid(60, 60), &s).unwrap();
    assert_eq!(
        z.attractors.len(),
        full.attractors.len(),
        "no new attractor in the zoom"
    );
    let c = check_against_brute_force(&rk, &z, 300, 5, &CaptureSettings::default()).unwrap();
    assert!(c.away_fraction() >= 0.95, "{c:?}");
    // the same window computed from scratch (with its own context map) agrees with the zoom
    let own = compute_basins(&rk, Section::Eta, &s).unwrap();
    let same = own
        .labels
        .iter()
        .zip(&z.labels)
        .filter(|(a, b)| identity(&own, **a) == identity(&z, **b))
        .count();
    assert!(same as f64 >= 0.85 * z.labels.len() as f64, "{same}");
}

/// An attractor told apart by its section points (names repeat: two period-1 orbits).
fn identity(map: &BasinMap, label: u32) -> Vec<[i64; 2]> {
    if label == SINK {
        return Vec::new();
    }
    let mut k: Vec<[i64; 2]> = map.attractors[label as usize]
        .points
        .iter()
        .map(|x| [(x[0] * 1e4).round() as i64, (x[1] * 1e4).round() as i64])
        .collect();
    k.sort();
    k
}

fn message(e: Error) -> String {
    e.to_string()
}

#[test]
fn bad_input_gets_a_clear_error() {
    let e = message(Window::parse("1:1:-2:2").unwrap_err());
    assert!(e.contains("beta_max") && e.contains("empty"), "{e}");
    let e = message(Window::parse("-pi:pi:3:-3").unwrap_err());
    assert!(e.contains("v_max") && e.contains("v_min"), "{e}");
    let e = message(Window::parse("-pi:pi:2:2").unwrap_err());
    assert!(e.contains("v_max"), "{e}");
    let e = message(Window::parse("0:7:-1:1").unwrap_err());
    assert!(e.contains("2π"), "{e}");
    let e = message(Window::parse("a:1:0:1").unwrap_err());
    assert!(e.contains("'a'"), "{e}");
    let e = message(Grid::parse("0x100").unwrap_err());
    assert!(e.contains("n_beta"), "{e}");
    let e = message(Grid::parse("100x0").unwrap_err());
    assert!(e.contains("n_v"), "{e}");
    let e = message(Grid::parse("100").unwrap_err());
    assert!(e.contains("N1xN2"), "{e}");
    // an empty window built directly is refused by the computation too
    let rk = coexisting();
    let mut s = BasinSettings::new(Window::full_turn(-2.0, 2.0), grid(10, 10));
    s.window.v_min = 2.0;
    let e = message(compute_basins(&rk, Section::Eta, &s).unwrap_err());
    assert!(e.contains("v_max"), "{e}");
    s.window = Window::full_turn(-2.0, 2.0);
    s.grid = Grid { n_beta: 0, n_v: 10 };
    let e = message(compute_basins(&rk, Section::Eta, &s).unwrap_err());
    assert!(e.contains("n_beta"), "{e}");
    // a section map that changes from period to period has no basins
    let mut p = Preset::bundled("chaos").unwrap();
    p.apply_overrides(&["eta_s=1.3"]).unwrap();
    let rk = Rk4::new(Model::new(p.params).unwrap(), Section::Eta, 50, 0.0);
    let s = BasinSettings::new(Window::full_turn(-2.0, 2.0), grid(10, 10));
    let e = message(compute_basins(&rk, Section::Eta, &s).unwrap_err());
    assert!(e.contains("eta_s"), "{e}");
    let map = full_map(&coexisting(), 10);
    let e = message(
        check_against_brute_force(&coexisting(), &map, 0, 1, &CaptureSettings::default())
            .unwrap_err(),
    );
    assert!(e.contains("check"), "{e}");
}
