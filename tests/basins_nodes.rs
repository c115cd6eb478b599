//! The node images of the interpolated cell mapping, integrated on the SIMD ensemble, against
//! the scalar section map of every node: one period of RK4, so the two agree to rounding, on a
//! full turn of the `basins-coexisting` window and on a window with nodes that run away.

use pendulab::basins::interpolated::section_map;
use pendulab::basins::{map_nodes, Grid, InterpolatedMap, Window};
use pendulab::preset::Preset;

/// (largest deviation where both maps are finite, nodes the scalar map refuses, nodes only the
/// lanes refuse: |v| beyond the step's speed limit inside the period but not at its end).
fn worst(p: &Preset, window: Window, n: usize) -> (f64, usize, usize) {
    let rk = p.rk4().unwrap();
    let nodes = InterpolatedMap::nodes(&window, &Grid { n_beta: n, n_v: n });
    let images = map_nodes(&rk, &nodes);
    assert_eq!(images.len(), nodes.len());
    let (mut dev, mut diverged, mut only_lanes) = (0.0f64, 0, 0);
    for (x, y) in nodes.iter().zip(&images) {
        match section_map(&rk, *x) {
            Ok(_) if y[0].is_nan() => only_lanes += 1,
            Ok(s) => dev = dev.max((s[0] - y[0]).abs()).max((s[1] - y[1]).abs()),
            Err(_) => {
                diverged += 1;
                assert!(
                    y[0].is_nan(),
                    "node {x:?}: the scalar map diverged, the lane gave {y:?}"
                );
            }
        }
    }
    (dev, diverged, only_lanes)
}

#[test]
fn node_images_on_the_ensemble_match_the_scalar_section_map() {
    let p = Preset::bundled("basins-coexisting").unwrap();
    // 37 × 37 nodes: batches of 32 lanes and a partial last one
    let (dev, _, only_lanes) = worst(&p, Window::full_turn(-4.0, 4.0), 37);
    assert!(
        dev < 1e-10 && only_lanes == 0,
        "deviation {dev:e}, {only_lanes}"
    );
}

#[test]
fn node_images_that_run_away_are_nan_as_on_the_scalar_map() {
    // speeds far beyond the step's limit: the scalar map refuses them, and so do the lanes
    let mut p = Preset::bundled("basins-coexisting").unwrap();
    p.run.steps_per_period = 16;
    let (dev, diverged, only_lanes) = worst(&p, Window::full_turn(-40.0, 40.0), 20);
    assert!(
        diverged > 0,
        "the window reaches speeds the step cannot follow"
    );
    // the lanes bound |v| at every step, the scalar map at the period's end: some more nodes
    assert!(only_lanes * 4 <= diverged, "{only_lanes} of {diverged}");
    assert!(dev < 1e-9, "deviation {dev:e}");
}
