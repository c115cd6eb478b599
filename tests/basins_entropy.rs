//! Basin entropy and the Wada test on maps whose answer is known by construction.

use pendulab::basins::{basin_entropy, wada_test, Grid};

fn grid(n: usize) -> Grid {
    Grid { n_beta: n, n_v: n }
}

/// Two half-planes split by the vertical line through the middle of a column of boxes: every
/// boundary box is cut in two equal halves, so S_bb = ln 2 exactly, and S_b (one column of
/// boxes in N/n) halves each time the grid doubles at a fixed box size.
#[test]
fn half_planes_have_s_bb_log_2_and_s_b_vanishing_with_the_grid() {
    let n = 6; // even box side: the line at half a box splits it 3 | 3
    let mut s_b = Vec::new();
    for cells in [60, 120, 240] {
        let g = grid(cells);
        let split = cells / 2 + n / 2; // a box edge at cells/2, the line half a box further
        let labels: Vec<u32> = (0..g.cells())
            .map(|c| u32::from(c % cells >= split))
            .collect();
        let e = basin_entropy(&labels, g, n);
        assert_eq!(e.boundary_boxes, cells / n, "one column of boxes: {e:?}");
        assert!((e.s_bb - std::f64::consts::LN_2).abs() < 1e-12, "{e:?}");
        assert!(!e.fractal, "a straight line is not fractal: {e:?}");
        s_b.push(e.s_b);
    }
    assert!((s_b[0] / s_b[1] - 2.0).abs() < 1e-9 && (s_b[1] / s_b[2] - 2.0).abs() < 1e-9);
}

/// A smooth (circular) boundary keeps S_bb below ln 2; basins intermingled below the box size
/// (three labels drawn per cell by a hash) exceed it: the log-2 criterion tells them apart.
#[test]
fn smooth_boundary_is_below_log_2_intermingled_basins_above() {
    let n = 200;
    let g = grid(n);
    let disc: Vec<u32> = (0..g.cells())
        .map(|c| {
            let (x, y) = ((c % n) as f64 - 97.3, (c / n) as f64 - 101.9);
            u32::from(x * x + y * y < 60.0 * 60.0)
        })
        .collect();
    let smooth = basin_entropy(&disc, g, 5);
    assert!(
        smooth.s_bb <= std::f64::consts::LN_2 && !smooth.fractal,
        "{smooth:?}"
    );
    let mixed: Vec<u32> = (0..g.cells() as u64)
        .map(|c| {
            let mut z = c.wrapping_mul(0x9E37_79B9_7F4A_7C15);
            z = (z ^ (z >> 31)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            ((z ^ (z >> 29)) % 3) as u32
        })
        .collect();
    let fractal = basin_entropy(&mixed, g, 5);
    assert!(fractal.fractal && fractal.s_bb > 1.0, "{fractal:?}");
    // and a finer grid does not make the intermingled map's S_b vanish as the disc's does
    assert!(fractal.s_b > 5.0 * smooth.s_b, "{fractal:?} {smooth:?}");
}

/// Three basins in stripes one cell wide (0 1 2 0 1 2 …): every boundary cell's 3 × 3 square
/// holds all three, as on a Wada boundary, so the test passes.
#[test]
fn wada_test_passes_when_every_boundary_point_touches_all_basins() {
    let n = 60;
    let g = grid(n);
    let labels: Vec<u32> = (0..g.cells()).map(|c| ((c % n) % 3) as u32).collect();
    let w = wada_test(&labels, g, true, 3).expect("three basins");
    assert_eq!(w.basins, 3);
    assert!(w.wada, "{w:?}");
    assert!((w.w[0][2] - 1.0).abs() < 1e-12, "{w:?}");
}

/// Three sectors meeting at one point: only the boundary cells near the triple point see all
/// three basins, so the test fails; two basins have no Wada test at all.
#[test]
fn wada_test_fails_on_three_sectors_and_needs_three_basins() {
    let n = 120;
    let g = grid(n);
    let labels: Vec<u32> = (0..g.cells())
        .map(|c| {
            let (x, y) = ((c % n) as f64 - 60.5, (c / n) as f64 - 60.5);
            let a = y.atan2(x) + std::f64::consts::PI;
            ((a / (std::f64::consts::TAU / 3.0)) as u32).min(2)
        })
        .collect();
    let w = wada_test(&labels, g, false, 3).expect("three basins");
    assert!(!w.wada, "{w:?}");
    let all = w.w.last().unwrap()[2];
    assert!(
        all < 0.2,
        "only the triple point's neighbourhood sees all three: {w:?}"
    );
    let two: Vec<u32> = labels.iter().map(|&l| l.min(1)).collect();
    assert!(wada_test(&two, g, false, 3).is_none());
}
