//! The candidate refinement of the basin maps in SIMD lanes: each lane's orbit is the scalar
//! section map's to rounding (the same period and rotation, the section points within 1e-9 on
//! these regular orbits), and no lane depends on the others or on how the starts are batched.

mod basins_common;

use basins_common::*;
use pendulab::basins::attractors::{settle_orbit, settle_orbits};
use pendulab::basins::RefineSettings;

/// Starts in the basins of the preset's attractors (the oscillations, both rotations) and a
/// few in between, more than one ensemble holds.
fn starts() -> Vec<[f64; 2]> {
    let mut x = vec![
        [1.5761, -1.3421],
        [0.6445, 1.5453],
        [-0.6445, -1.5453],
        [0.0, 0.0],
        [3.0, 0.5],
    ];
    for k in 0..32 {
        let t = k as f64 / 32.0;
        x.push([-3.1 + 6.2 * t, -3.5 + 7.0 * (t * 7.0).fract()]);
    }
    x
}

#[test]
fn lane_orbits_match_the_scalar_section_map() {
    let rk = coexisting();
    let s = RefineSettings::default();
    let xs = starts();
    let lanes = settle_orbits(&rk, &xs, &s);
    assert_eq!(lanes.len(), xs.len());
    for (x, lane) in xs.iter().zip(&lanes) {
        let scalar = settle_orbit(&rk, *x, &s).ok();
        let (Some(a), Some(b)) = (&scalar, lane) else {
            assert_eq!(scalar.is_some(), lane.is_some(), "from {x:?}: divergence");
            continue;
        };
        assert_eq!(a.periodic, b.periodic, "from {x:?}: period and rotation");
        assert!(a.periodic.is_some(), "from {x:?}: a regular orbit");
        let dev = a
            .points
            .iter()
            .zip(&b.points)
            .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
            .fold(0.0, f64::max);
        assert!(dev < 1e-9, "from {x:?}: section points {dev:e} apart");
    }
}

#[test]
fn lane_orbits_do_not_depend_on_the_batching() {
    let rk = coexisting();
    let s = RefineSettings::default();
    let xs = starts();
    let all = settle_orbits(&rk, &xs, &s);
    // one start at a time, and the starts reversed: bit for bit the same orbits
    let reversed: Vec<_> = xs.iter().rev().copied().collect();
    let mut back = settle_orbits(&rk, &reversed, &s);
    back.reverse();
    assert_eq!(all, back);
    for (i, x) in xs.iter().enumerate().step_by(7) {
        assert_eq!(settle_orbits(&rk, &[*x], &s)[0], all[i], "start {i}");
    }
}
