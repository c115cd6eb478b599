//! The β = ±π seam: the interpolation must be exact across it, and a basin that crosses it is
//! one basin.

mod basins_common;

use std::f64::consts::{PI, TAU};

use basins_common::*;
use pendulab::basins::{compute_basins, BasinSettings, InterpolatedMap, Window, SINK};
use pendulab::integrate::Section;
use pendulab::model::wrap_angle;

/// Bilinear interpolation reproduces an affine map exactly, so with node images of
/// P(β, v) = (β + 0.3 v + 1, 0.5 v) (β unwrapped, as integrated) the interpolated map must be
/// exact in every cell — including the last column, whose right corners are column 0 shifted
/// by 2π, and points given on another branch of β.
#[test]
fn interpolation_is_exact_across_the_seam() {
    let window = Window::full_turn(-2.0, 2.0);
    let g = grid(16, 8);
    let exact = |x: [f64; 2]| [x[0] + 0.3 * x[1] + 1.0, 0.5 * x[1]];
    let nodes = InterpolatedMap::nodes(&window, &g);
    // images of nodes wrapped arbitrarily: unwrapping must not depend on the branch stored
    let images: Vec<[f64; 2]> = nodes
        .iter()
        .enumerate()
        .map(|(k, &x)| {
            let y = exact(x);
            [y[0] + TAU * ((k % 3) as f64 - 1.0), y[1]]
        })
        .collect();
    let map = InterpolatedMap::from_images(window, g, images);
    for &beta in &[-PI, -3.1, -1.0, 0.0, 2.9, 3.0, 3.1, PI - 1e-3] {
        for &v in &[-1.9, -0.3, 0.7, 1.99] {
            for shift in [-TAU, 0.0, TAU] {
                let x = [beta + shift, v];
                let y = map.apply(x).unwrap();
                let e = exact([beta, v]);
                assert!(
                    wrap_angle(y[0] - e[0]).abs() < 1e-12,
                    "β at {x:?}: {y:?} vs {e:?}"
                );
                assert!((y[1] - e[1]).abs() < 1e-12, "v at {x:?}");
            }
        }
    }
    // a partial window does not wrap: outside its β range there is no image
    let part = Window {
        beta_min: -1.0,
        beta_max: 1.0,
        v_min: -2.0,
        v_max: 2.0,
    };
    let nodes = InterpolatedMap::nodes(&part, &g);
    let map = InterpolatedMap::from_images(part, g, nodes.iter().map(|&x| exact(x)).collect());
    assert!(map.apply([1.5, 0.0]).is_none());
    let y = map.apply([0.99 + TAU, 0.5]).unwrap();
    assert!((y[0] - exact([0.99, 0.5])[0]).abs() < 1e-12);
}

/// Two tilted equilibria whose basins both cross β = ±π (the basin boundary is the stable
/// manifold of the saddle at β = π): the full-turn map on [−π, π) and on [0, 2π) are the same
/// map with the cells shifted by half a turn, so every cell must get the same attractor in
/// both, and neither map may split a basin at its seam.
#[test]
fn basins_crossing_the_seam_are_one_basin() {
    let rk = spinning_equilibria(1.5, 3.0);
    let n = 40;
    let a = full_map(&rk, n);
    let s = BasinSettings::new(
        Window {
            beta_min: 0.0,
            beta_max: TAU,
            v_min: -4.0,
            v_max: 4.0,
        },
        grid(n, n),
    );
    let b = compute_basins(&rk, Section::Eta, &s).unwrap();
    assert_eq!(a.attractors.len(), 2);
    assert_eq!(b.attractors.len(), 2);
    // attractor identity by its equilibrium β
    let key = |m: &pendulab::basins::BasinMap, l: u32| {
        assert_ne!(l, SINK);
        m.attractors[l as usize].points[0][0] > 0.0
    };
    let mut seam_crossings = 0;
    for j in 0..n {
        for i in 0..n {
            let ib = (i + n / 2) % n; // β_a(i) = −π + i h = β_b(ib) − 2π
            assert_eq!(
                key(&a, a.label_at(i, j)),
                key(&b, b.label_at(ib, j)),
                "cell ({i},{j})"
            );
        }
        // the basin continues across the seam of map a: same attractor both sides
        if a.label_at(0, j) == a.label_at(n - 1, j) {
            seam_crossings += 1;
        }
    }
    assert!(
        seam_crossings > n / 2,
        "only {seam_crossings} rows continue across the seam"
    );
}
