//! Hsu's cell sorting on the interpolated map ([`crate::basins::interpolated`]) and the whole
//! modified interpolated cell mapping of Ge & Lee (1997), paper §8, building on the interpolated
//! cell mapping of Tongue & Gu (1988) and the cell-to-cell sorting of Hsu (1980).
//!
//! The cell sorting iterates the interpolated map as a point (not cell centre to cell centre):
//! from each unprocessed cell's centre the path is followed until it enters a processed cell
//! (the whole path inherits that cell's label), leaves the v range (the "sink"), or re-enters a
//! cell of its own path (the cells from that one on form a periodic group: a candidate
//! attractor, refined by [`crate::basins::attractors`]).

use std::time::Instant;

use rayon::prelude::*;

use crate::basins::accuracy::sampled_accuracy;
use crate::basins::adaptive::{self, resolved_cells};
use crate::basins::attractors::resolve_candidates;
use crate::basins::interpolated::{Image, InterpolatedMap};
use crate::basins::settle::{Settler, MAX_SETTLE_STEPS};
use crate::basins::{
    basin_entropy, cell_centre, seconds, BasinMap, BasinSettings, Settle, Timing,
    DEFAULT_ENTROPY_BOX, SINK,
};
use crate::error::Result;
use crate::integrate::Rk4;

/// The state of a cell during the sorting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tag {
    Unprocessed,
    /// In the basin of candidate (periodic group) k.
    Candidate(u32),
    /// Label known already (an attractor of the context map, or [`SINK`]).
    Final(u32),
}

/// Result of the cell sorting before refinement.
struct Sorted {
    tags: Vec<Tag>,
    steps: Vec<u32>,
    /// A point of each periodic group (where its path closed).
    representatives: Vec<[f64; 2]>,
}

/// Hsu's sorting of all cells on the interpolated map (sequential: each path depends on the
/// cells processed before it).
fn sort_cells(map: &InterpolatedMap, context: Option<&Settler>) -> Sorted {
    let grid = map.grid;
    let n = grid.cells();
    let mut tags = vec![Tag::Unprocessed; n];
    let mut steps = vec![0u32; n];
    let mut on_path = vec![u32::MAX; n];
    let mut position = vec![0u32; n];
    let mut path: Vec<usize> = Vec::new();
    let mut representatives = Vec::new();
    for start in 0..n {
        if tags[start] != Tag::Unprocessed {
            continue;
        }
        path.clear();
        let path_id = start as u32;
        let (i0, j0) = (start % grid.n_beta, start / grid.n_beta);
        let x0 = cell_centre(&map.window, &grid, i0, j0);
        // the current point's cell and local coordinates: each point is located once
        let Some(mut at) = map.locate(x0) else {
            // not reached: a cell centre lies in its window
            tags[start] = Tag::Final(SINK);
            steps[start] = 1;
            continue;
        };
        let mut cell = start;
        // (tag of the whole path, steps left after the path's last cell, group start)
        let (tag, tail, group) = loop {
            on_path[cell] = path_id;
            position[cell] = path.len() as u32;
            path.push(cell);
            let image = match map.apply_located(at.0, at.1, at.2) {
                None => Image::Diverged,
                Some(y) => match map.locate(y) {
                    Some(l) => {
                        at = l;
                        Image::Cell(l.0, y)
                    }
                    None => Image::Outside(y),
                },
            };
            match image {
                Image::Diverged => break (Tag::Final(SINK), 1, None),
                Image::Outside(y) => match context {
                    Some(ctx) => {
                        let (label, s) = ctx.settle(y).unwrap_or((SINK, MAX_SETTLE_STEPS));
                        break (Tag::Final(label), s + 1, None);
                    }
                    None => break (Tag::Final(SINK), 1, None),
                },
                Image::Cell(c, y) => {
                    if tags[c] != Tag::Unprocessed {
                        break (tags[c], steps[c].saturating_add(1), None);
                    }
                    if on_path[c] == path_id {
                        let id = representatives.len() as u32;
                        representatives.push(y);
                        break (Tag::Candidate(id), 0, Some(position[c] as usize));
                    }
                    cell = c;
                }
            }
        };
        let len = path.len();
        for (k, &c) in path.iter().enumerate() {
            tags[c] = tag;
            steps[c] = match group {
                Some(g) => g.saturating_sub(k) as u32,
                None => tail.saturating_add((len - 1 - k) as u32),
            };
        }
    }
    Sorted {
        tags,
        steps,
        representatives,
    }
}

/// Settle every cell from its centre on the interpolated map ([`Settler`]; cells not captured
/// keep their sorting label). Cells are processed in parallel, each from its own centre, so the
/// result does not depend on the thread count.
fn settle_cells(
    settler: &Settler,
    labels: &mut [u32],
    steps: &mut [u32],
    settings: &BasinSettings,
) {
    let map = settler.map;
    let grid = map.grid;
    let centre = |c: usize| cell_centre(&map.window, &grid, c % grid.n_beta, c / grid.n_beta);
    if settings.settle == Settle::SortingOnly {
        return;
    }
    let settled: Vec<Option<(u32, u32)>> = (0..grid.cells())
        .into_par_iter()
        .with_min_len(256)
        .map(|c| settler.settle(centre(c)))
        .collect();
    for (c, s) in settled.into_iter().enumerate() {
        if let Some((label, n)) = s {
            labels[c] = label;
            steps[c] = n;
        }
    }
}

/// The whole MICM on `settings.window`, continuing leaving paths on `context` if given.
pub(crate) fn run(
    rk: &Rk4,
    settings: &BasinSettings,
    context: Option<&BasinMap>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<BasinMap> {
    let t_start = Instant::now();
    let map = InterpolatedMap::new(&node_stepper(rk, settings), settings.window, settings.grid);
    run_on(rk, settings, context, map, t_start, progress)
}

/// The stepper of the node images: `rk`, or with `settings.node_steps_per_period` steps.
pub(crate) fn node_stepper(rk: &Rk4, settings: &BasinSettings) -> Rk4 {
    match settings.node_steps_per_period {
        Some(n) if n != rk.steps_per_period => Rk4::new(rk.model, settings.section, n, rk.tau0),
        _ => rk.clone(),
    }
}

/// The MICM after the node images (`map`, integrated since `t_start`): the cell sorting, the
/// attractor merging, the settling, the refinement the settings ask for and the accuracy
/// sample; `progress` is told the cells labelled directly so far.
pub(crate) fn run_on(
    rk: &Rk4,
    settings: &BasinSettings,
    context: Option<&BasinMap>,
    map: InterpolatedMap,
    t_start: Instant,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<BasinMap> {
    let mut timing = Timing {
        node_images: seconds(t_start),
        ..Timing::default()
    };

    let t = Instant::now();
    let parent = context.map(|c| {
        Settler::new(
            &c.map,
            &c.attractors,
            settings.settling,
            Some(&c.labels),
            None,
        )
    });
    let sorted = sort_cells(&map, parent.as_ref());
    timing.sorting = seconds(t);

    let t = Instant::now();
    let mut attractors: Vec<_> = context.map_or_else(Vec::new, |c| c.attractors.clone());
    for a in &mut attractors {
        a.cells = 0;
        a.basin_fraction = 0.0;
        a.candidates = 0;
    }
    let candidate_labels = resolve_candidates(
        rk,
        &sorted.representatives,
        &mut attractors,
        &settings.refine,
    )?;
    let mut labels: Vec<u32> = sorted
        .tags
        .iter()
        .map(|t| match *t {
            Tag::Candidate(k) => candidate_labels[k as usize],
            Tag::Final(l) => l,
            Tag::Unprocessed => unreachable!("the sorting processes every cell"),
        })
        .collect();
    let mut steps = sorted.steps;
    timing.refinement = seconds(t);

    let t = Instant::now();
    let sorted_labels = labels.clone();
    let settler = Settler::new(&map, &attractors, settings.settling, None, parent.as_ref());
    settle_cells(&settler, &mut labels, &mut steps, settings);
    timing.boundary = seconds(t);

    let t = Instant::now();
    let section = settings.section;
    let (confidence, refinement) = match settings.settle {
        Settle::Integrated => {
            let (c, r) = adaptive::refine(
                rk,
                section,
                &map,
                &mut labels,
                &mut steps,
                &mut attractors,
                &settings.refine,
                &settings.direct,
                &settings.adaptive,
                progress,
            )?;
            (c, Some(r))
        }
        Settle::Exact => {
            let (c, r) = adaptive::exact(
                rk,
                section,
                &map,
                &mut labels,
                &mut steps,
                &mut attractors,
                &settings.refine,
                &settings.direct,
                progress,
            )?;
            (c, Some(r))
        }
        Settle::SortingOnly | Settle::Interpolated => (
            resolved_cells(&map, &labels)
                .iter()
                .map(|&r| f32::from(u8::from(r)))
                .collect(),
            None,
        ),
    };
    timing.direct = seconds(t);
    let relabelled = labels
        .iter()
        .zip(&sorted_labels)
        .filter(|(a, b)| a != b)
        .count();

    let t = Instant::now();
    let accuracy = if settings.sample > 0 {
        Some(sampled_accuracy(
            rk,
            section,
            &settings.window,
            settings.grid,
            &labels,
            &mut attractors,
            &settings.refine,
            &settings.direct,
            settings.sample,
            settings.sample_seed,
        )?)
    } else {
        None
    };
    timing.sample = seconds(t);

    let n = labels.len();
    let mut sink = 0;
    for &l in &labels {
        if l == SINK {
            sink += 1;
        } else {
            attractors[l as usize].cells += 1;
        }
    }
    for a in &mut attractors {
        a.basin_fraction = a.cells as f64 / n as f64;
    }
    timing.total = seconds(t_start);
    let entropy = basin_entropy(&labels, settings.grid, DEFAULT_ENTROPY_BOX);
    Ok(BasinMap {
        window: settings.window,
        grid: settings.grid,
        labels,
        steps,
        attractors,
        candidates: sorted.representatives.len(),
        sink_fraction: sink as f64 / n as f64,
        relabelled,
        timing,
        map,
        entropy,
        confidence,
        refinement,
        accuracy,
    })
}
