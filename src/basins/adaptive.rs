//! Adaptive refinement of a basin map (`--refine`) and per-cell confidence.
//!
//! 1. Resolved cells: a cell is resolved when the exact images of its four corners (the node
//!    images MICM integrated) all land in resolved cells of its own label — the largest such
//!    set, found by removing offending cells until none is left ([`resolved_cells`]). Its image
//!    does not straddle labels: the interpolation that labelled it cannot have crossed a basin
//!    boundary.
//!    A random sample of the resolved cells is labelled directly first; if any of them
//!    disagrees, no cell is trusted as resolved (the corner images of a grid too coarse for
//!    intermingled basins can agree by chance).
//! 2. Subdivision: an unresolved cell is cut into 2 × 2 sub-cells whose corners are mapped
//!    exactly through one period on the SIMD ensemble; a sub-cell is resolved when its corner
//!    images all land in resolved cells of one label, and a cell whose sub-cells are all
//!    resolved with one label takes it. Cells with some resolved sub-cells are cut once more
//!    (4 × 4), up to [`AdaptiveSettings::levels`] — the subdivision step of the set-oriented
//!    methods of Dellnitz & Hohmann (GAIO, Numer. Math. 75 (1997) 293), applied to the cells
//!    whose image straddles labels. A cell none of whose sub-cells resolves is not cut further:
//!    its basins intermingle below the sub-cell size.
//! 3. Direct labelling: the centre of every cell still unresolved is integrated on the ensemble
//!    ([`crate::basins::direct`]) until an attractor captures it — within [`EARLY_RADIUS`] of a
//!    periodic orbit's point for the capture's consecutive periods — or it has stayed a few
//!    consecutive periods in resolved cells of one label (the recurrence labelling of
//!    Datseris & Wagemakers 2022).
//!
//! The confidence of a cell is the fraction of its area known to share its label: 1 for a
//! resolved cell, the resolved sub-cells of its label for a subdivided one, 0 when nothing
//! finer than the cell's centre is known.

use rayon::prelude::*;

use crate::basins::check::{random_cells, CaptureSettings};
use crate::basins::direct::{label_points, DirectSettings, Trusted};
use crate::basins::interpolated::InterpolatedMap;
use crate::basins::{cell_centre, cell_size, BasinAttractor, RefineSettings, SINK};
use crate::error::Result;
use crate::integrate::ensemble::{Ensemble, LANES};
use crate::integrate::{Rk4, Section};

/// Corner images of a cell that leave the window or diverged.
const NOWHERE: usize = usize::MAX;

/// Capture radius of the refinement's direct labelling near a periodic orbit's point (the
/// reference's is 1e-3): inside the orbit's immediate basin, so only the last periods of the
/// approach are saved.
const EARLY_RADIUS: f64 = 0.02;

/// Resolved cells checked by direct integration before they are trusted.
const RESOLVED_CHECK: usize = 200;

/// How far the subdivision goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct AdaptiveSettings {
    /// Subdivision levels (1: 2 × 2 sub-cells, 2: 4 × 4, …).
    pub levels: u32,
}

impl Default for AdaptiveSettings {
    fn default() -> Self {
        AdaptiveSettings { levels: 1 }
    }
}

/// What the refinement did.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct RefineReport {
    /// Cells resolved by their corner images alone.
    pub resolved: usize,
    /// Resolved cells checked by direct integration, and those that disagreed (then no cell
    /// is trusted as resolved).
    pub resolved_checked: usize,
    pub resolved_disagree: usize,
    /// Cells subdivided, and those the subdivision resolved.
    pub subdivided: usize,
    pub resolved_by_subdivision: usize,
    /// Cells whose centre was integrated directly, and those no attractor captured.
    pub direct: usize,
    pub unsettled: usize,
    /// Points mapped one period for the subdivision, and periods of the direct labelling.
    pub subdivision_points: usize,
    pub direct_periods: u64,
}

/// The cell of each corner image of every cell ([`NOWHERE`] when it leaves the window).
fn corner_cells(map: &InterpolatedMap) -> Vec<[usize; 4]> {
    let g = map.grid;
    (0..g.cells())
        .into_par_iter()
        .with_min_len(1024)
        .map(|c| {
            let (i, j) = (c % g.n_beta, c / g.n_beta);
            [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)].map(|(a, b)| {
                let y = map.node_image(a, b);
                map.cell_of(y).unwrap_or(NOWHERE)
            })
        })
        .collect()
}

/// The resolved cells of `labels` on `map` (see the module's header): the largest set of cells
/// whose four corner images all land in cells of the set with the cell's own label.
pub fn resolved_cells(map: &InterpolatedMap, labels: &[u32]) -> Vec<bool> {
    let corners = corner_cells(map);
    let mut r: Vec<bool> = (0..labels.len())
        .map(|c| {
            labels[c] != SINK
                && corners[c]
                    .iter()
                    .all(|&d| d != NOWHERE && labels[d] == labels[c])
        })
        .collect();
    loop {
        let drop: Vec<usize> = (0..labels.len())
            .filter(|&c| r[c] && corners[c].iter().any(|&d| !r[d]))
            .collect();
        if drop.is_empty() {
            return r;
        }
        for c in drop {
            r[c] = false;
        }
    }
}

/// Map `points` one period on the ensemble (in parallel, one ensemble per chunk whose lanes take
/// the next points after each period); NaN for a diverged point.
fn map_points(rk: &Rk4, section: Section, points: &[[f64; 2]]) -> Result<Vec<[f64; 2]>> {
    let chunks: Vec<Vec<[f64; 2]>> = points
        .par_chunks(64 * LANES)
        .map(|xs| {
            let n = xs.len().min(LANES);
            let mut e = Ensemble::new(
                &vec![rk.model; n],
                &xs[..n],
                section,
                rk.steps_per_period,
                rk.tau0,
            )?;
            let mut out = Vec::with_capacity(xs.len());
            for batch in xs.chunks(n) {
                for (i, &x) in batch.iter().enumerate() {
                    e.set_state(i, x);
                }
                e.advance_period();
                out.extend((0..batch.len()).map(|i| match e.status(i) {
                    Ok(()) => e.state(i),
                    Err(_) => [f64::NAN; 2],
                }));
            }
            Ok(out)
        })
        .collect::<Result<_>>()?;
    Ok(chunks.concat())
}

/// A cell being subdivided: its lattice of (2^level + 1)² points, their images, and the label
/// of each sub-cell (None: not resolved).
struct Lattice {
    cell: usize,
    images: Vec<[f64; 2]>,
    sub: Vec<Option<u32>>,
}

/// The lattice point (a, b) of cell `c` at `n` + 1 points per side.
fn lattice_point(map: &InterpolatedMap, c: usize, n: usize, a: usize, b: usize) -> [f64; 2] {
    let g = map.grid;
    let h = cell_size(&map.window, &g);
    let (i, j) = (c % g.n_beta, c / g.n_beta);
    [
        map.window.beta_min + (i as f64 + a as f64 / n as f64) * h[0],
        map.window.v_min + (j as f64 + b as f64 / n as f64) * h[1],
    ]
}

/// Refine `labels` on `map` in place (see the module's header) and return the per-cell
/// confidence with a report; `attractors` grows by any attractor the direct labelling finds.
#[allow(clippy::too_many_arguments)]
pub fn refine(
    rk: &Rk4,
    section: Section,
    map: &InterpolatedMap,
    labels: &mut [u32],
    steps: &mut [u32],
    attractors: &mut Vec<BasinAttractor>,
    refine: &RefineSettings,
    direct: &DirectSettings,
    adaptive: &AdaptiveSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(Vec<f32>, RefineReport)> {
    let g = map.grid;
    let mut resolved = resolved_cells(map, labels);
    let mut report = RefineReport {
        resolved: resolved.iter().filter(|&&r| r).count(),
        ..RefineReport::default()
    };
    // the resolved set is itself checked: a sample of its cells labelled directly; one
    // disagreement and no cell is trusted (on a grid too coarse for intermingled basins the
    // corner images can agree by chance)
    let members: Vec<usize> = (0..g.cells()).filter(|&c| resolved[c]).collect();
    if !members.is_empty() {
        let picks = random_cells(members.len(), RESOLVED_CHECK.min(members.len()), 0x7e57);
        let cells: Vec<usize> = picks.iter().map(|&k| members[k]).collect();
        let centres: Vec<[f64; 2]> = cells
            .iter()
            .map(|&c| cell_centre(&map.window, &g, c % g.n_beta, c / g.n_beta))
            .collect();
        let out = label_points(
            rk,
            section,
            &centres,
            attractors,
            refine,
            direct,
            None,
            &|_| {},
        )?;
        report.resolved_checked = cells.len();
        report.resolved_disagree = cells
            .iter()
            .zip(&out)
            .filter(|(&c, d)| d.label != Some(labels[c]))
            .count();
        if report.resolved_disagree > 0 {
            resolved.iter_mut().for_each(|r| *r = false);
        }
    }
    let mut confidence: Vec<f32> = resolved.iter().map(|&r| f32::from(u8::from(r))).collect();
    let base = labels.to_vec();
    let trusted_label = |y: [f64; 2]| -> Option<u32> {
        let d = map.cell_of(y)?;
        resolved[d].then_some(base[d])
    };
    // subdivision, level by level
    let mut cells: Vec<Lattice> = (0..g.cells())
        .filter(|&c| !resolved[c])
        .map(|c| {
            let (i, j) = (c % g.n_beta, c / g.n_beta);
            Lattice {
                cell: c,
                images: vec![
                    map.node_image(i, j),
                    map.node_image(i + 1, j),
                    map.node_image(i, j + 1),
                    map.node_image(i + 1, j + 1),
                ],
                sub: vec![None],
            }
        })
        .collect();
    report.subdivided = if adaptive.levels > 0 { cells.len() } else { 0 };
    let mut finest: Vec<Lattice> = Vec::new();
    for level in 1..=adaptive.levels {
        let (n, m) = (1usize << level, 1usize << (level - 1));
        // new lattice points: those not on the coarser lattice
        let mut points = Vec::new();
        for l in &cells {
            for b in 0..=n {
                for a in 0..=n {
                    if a % 2 == 1 || b % 2 == 1 {
                        points.push(lattice_point(map, l.cell, n, a, b));
                    }
                }
            }
        }
        report.subdivision_points += points.len();
        let images = map_points(rk, section, &points)?;
        let mut next = images.into_iter();
        let mut still = Vec::new();
        for mut l in cells {
            let mut fine = Vec::with_capacity((n + 1) * (n + 1));
            for b in 0..=n {
                for a in 0..=n {
                    fine.push(if a % 2 == 1 || b % 2 == 1 {
                        next.next().unwrap_or([f64::NAN; 2])
                    } else {
                        l.images[(b / 2) * (m + 1) + a / 2]
                    });
                }
            }
            l.images = fine;
            l.sub = (0..n * n)
                .map(|s| {
                    let (a, b) = (s % n, s / n);
                    let at = |da: usize, db: usize| l.images[(b + db) * (n + 1) + a + da];
                    let ls = [at(0, 0), at(1, 0), at(0, 1), at(1, 1)].map(trusted_label);
                    let first = ls[0]?;
                    ls.iter().all(|&x| x == Some(first)).then_some(first)
                })
                .collect();
            let first = l.sub[0];
            if first.is_some() && l.sub.iter().all(|&s| s == first) {
                labels[l.cell] = first.unwrap_or(SINK);
                confidence[l.cell] = 1.0;
                report.resolved_by_subdivision += 1;
            } else if l.sub.iter().any(Option::is_some) && level < adaptive.levels {
                still.push(l);
            } else {
                finest.push(l);
            }
        }
        cells = still;
    }
    finest.extend(cells);
    // direct labelling of the centres left, trusting the resolved cells
    let trusted = Trusted {
        window: map.window,
        grid: g,
        labels: (0..g.cells())
            .map(|c| {
                if resolved[c] {
                    base[c]
                } else {
                    Trusted::UNKNOWN
                }
            })
            .collect(),
    };
    let todo: Vec<usize> = if adaptive.levels == 0 {
        (0..g.cells()).filter(|&c| !resolved[c]).collect()
    } else {
        finest.iter().map(|l| l.cell).collect()
    };
    let centres: Vec<[f64; 2]> = todo
        .iter()
        .map(|&c| cell_centre(&map.window, &g, c % g.n_beta, c / g.n_beta))
        .collect();
    // captured early: within EARLY_RADIUS of a periodic orbit's point for its confirmations
    let early = DirectSettings {
        capture: CaptureSettings {
            periodic_radius: direct.capture.periodic_radius.max(EARLY_RADIUS),
            ..direct.capture
        },
        ..*direct
    };
    let out = label_points(
        rk,
        section,
        &centres,
        attractors,
        refine,
        &early,
        Some(&trusted),
        progress,
    )?;
    report.direct = todo.len();
    for (&c, d) in todo.iter().zip(&out) {
        report.direct_periods += u64::from(d.periods);
        match d.label {
            Some(l) => {
                labels[c] = l;
                steps[c] = d.periods;
            }
            None => report.unsettled += 1,
        }
    }
    for l in &finest {
        let share = l.sub.iter().filter(|&&s| s == Some(labels[l.cell])).count();
        confidence[l.cell] = share as f32 / l.sub.len().max(1) as f32;
    }
    Ok((confidence, report))
}

/// Label every cell's centre by direct integration (`--exact`); the confidence is that of the
/// resolved cells of the result (1 for a resolved cell, 0 otherwise).
#[allow(clippy::too_many_arguments)]
pub fn exact(
    rk: &Rk4,
    section: Section,
    map: &InterpolatedMap,
    labels: &mut [u32],
    steps: &mut [u32],
    attractors: &mut Vec<BasinAttractor>,
    refine: &RefineSettings,
    direct: &DirectSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(Vec<f32>, RefineReport)> {
    let g = map.grid;
    let centres: Vec<[f64; 2]> = (0..g.cells())
        .map(|c| cell_centre(&map.window, &g, c % g.n_beta, c / g.n_beta))
        .collect();
    let out = label_points(
        rk, section, &centres, attractors, refine, direct, None, progress,
    )?;
    let mut report = RefineReport {
        direct: g.cells(),
        ..RefineReport::default()
    };
    for (c, d) in out.iter().enumerate() {
        report.direct_periods += u64::from(d.periods);
        match d.label {
            Some(l) => {
                labels[c] = l;
                steps[c] = d.periods;
            }
            None => report.unsettled += 1,
        }
    }
    let resolved = resolved_cells(map, labels);
    report.resolved = resolved.iter().filter(|&&r| r).count();
    Ok((
        resolved.iter().map(|&r| f32::from(u8::from(r))).collect(),
        report,
    ))
}
