//! Merging of duplicate candidates: the same orbit entered at a different phase, or on another
//! branch of β, is one attractor; mirror-image orbits are two.

mod basins_common;

use std::f64::consts::TAU;

use basins_common::*;
use pendulab::basins::attractors::{resolve_candidates, settle_orbit};
use pendulab::basins::RefineSettings;

#[test]
fn same_orbit_at_another_phase_merges() {
    let rk = coexisting();
    let s = RefineSettings::default();
    // the period-2 oscillation and the +1 rotation of the preset, found from the preset's x0
    let p2 = settle_orbit(&rk, [1.5761, -1.3421], &s).unwrap();
    assert_eq!(p2.periodic.map(|p| p.0), Some(2), "{:?}", p2.periodic);
    let n = p2.points.len();
    let (a, b) = (p2.points[n - 1], p2.points[n - 2]);
    let rot = settle_orbit(&rk, [0.6445, 1.5453], &s).unwrap();
    assert_eq!(rot.periodic, Some((1, 1.0)));
    let r = *rot.points.last().unwrap();
    let candidates = [
        a,                   // period-2 at one phase
        b,                   // the same orbit at the other phase
        [a[0] + TAU, a[1]],  // the same point on another branch of β
        [a[0] + 1e-3, a[1]], // a nearby point converging to it
        r,                   // the rotation
        [r[0] - 2.0 * TAU, r[1]],
        [-a[0], -a[1]], // the mirror image of the period-2 point: on the same orbit
        [-r[0], -r[1]], // the mirror image of the rotation: the −1 rotation
    ];
    let mut attractors = Vec::new();
    let labels = resolve_candidates(&rk, &candidates, &mut attractors, &s).unwrap();
    assert_eq!(labels, vec![0, 0, 0, 0, 1, 1, 0, 2], "{attractors:#?}");
    assert_eq!(attractors.len(), 3);
    assert_eq!(attractors[0].candidates, 5);
    assert_eq!(attractors[0].points.len(), 2);
    assert_eq!(attractors[2].period(), Some(1));
    assert!((attractors[2].rotation + 1.0).abs() < 1e-12);
}

/// On the full map every candidate group found by the sorting reaches one of a few
/// attractors: the preset's five, each found once.
#[test]
fn candidates_merge_into_the_five_attractors() {
    let rk = coexisting();
    let map = full_map(&rk, 60);
    assert!(
        map.candidates > map.attractors.len(),
        "{} candidates",
        map.candidates
    );
    let mut names: Vec<String> = map.attractors.iter().map(|a| a.name()).collect();
    names.sort();
    assert_eq!(
        names,
        [
            "period-1",
            "period-1",
            "period-1 rotating +1",
            "period-1 rotating -1",
            "period-2"
        ],
        "{:#?}",
        map.attractors
    );
    let total: usize = map.attractors.iter().map(|a| a.candidates).sum();
    assert_eq!(total, map.candidates);
}
