//! The interpolated section map and Hsu's cell sorting on it — the modified interpolated cell
//! mapping of Ge & Lee (1997), paper §8, building on the interpolated cell mapping of Tongue &
//! Gu (1988) and the cell-to-cell sorting of Hsu (1980).
//!
//! The grid nodes are the cell corners. Each node is mapped exactly through one section period
//! ([`map_nodes`], the only integrations). The map at any point of a cell is the bilinear
//! interpolation (8.1) of its four corner images,
//!
//! ```text
//! P̄(β_i + ξ h1, v_j + ζ h2) = (1−ξ)(1−ζ) P(i,j) + ξ(1−ζ) P(i+1,j) + (1−ξ)ζ P(i,j+1) + ξζ P(i+1,j+1)
//! ```
//!
//! with the β of the four images unwrapped relative to the (i, j) corner so the interpolation
//! is correct across the 2π seam. On a full turn the node column n_β is column 0 shifted by 2π.
//!
//! The cell sorting iterates the interpolated map as a point (not cell centre to cell centre):
//! from each unprocessed cell's centre the path is followed until it enters a processed cell
//! (the whole path inherits that cell's label), leaves the v range (the "sink"), or re-enters a
//! cell of its own path (the cells from that one on form a periodic group: a candidate
//! attractor, refined by [`crate::basins::attractors`]).

use std::f64::consts::TAU;
use std::time::Instant;

use rayon::prelude::*;

use crate::basins::attractors::resolve_candidates;
use crate::basins::boundary::boundary_cells;
use crate::basins::check::capture;
use crate::basins::settle::{Settler, MAX_SETTLE_STEPS};
use crate::basins::{
    cell_centre, cell_size, seconds, BasinMap, BasinSettings, Grid, Settle, Timing, Window, SINK,
};
use crate::error::Result;
use crate::integrate::{check_finite, NoTorque, Rk4};

/// The exact section map P: one section period of RK4 from τ0 (the drive is Ts-periodic, so
/// every period is the same map). Err on divergence.
pub fn section_map(rk: &Rk4, x: [f64; 2]) -> Result<[f64; 2]> {
    let n = rk.steps_per_period as u64;
    let mut x = x;
    for k in 0..n {
        x = rk.step(k, x, &NoTorque);
    }
    check_finite(rk.tau(n), x)?;
    Ok(x)
}

/// Map every node through one section period (in parallel; each node independent, so the
/// images do not depend on the thread count). A diverged node's image is NaN.
///
/// This is the one place where the node images are integrated: an ensemble (SIMD) integrator
/// can replace the body without touching the rest of the method.
pub fn map_nodes(rk: &Rk4, nodes: &[[f64; 2]]) -> Vec<[f64; 2]> {
    nodes
        .par_iter()
        .with_min_len(64)
        .map(|&x| section_map(rk, x).unwrap_or([f64::NAN; 2]))
        .collect()
}

/// Where one step of the interpolated map lands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Image {
    /// In the window, in this cell.
    Cell(usize, [f64; 2]),
    /// Outside the window (beyond the v range, or the β range of a partial window).
    Outside([f64; 2]),
    /// A corner image diverged.
    Diverged,
}

/// The bilinear interpolation (8.1) of the exact node images over a window.
#[derive(Debug, Clone)]
pub struct InterpolatedMap {
    pub window: Window,
    pub grid: Grid,
    full_turn: bool,
    /// Node columns stored: n_β on a full turn (column n_β is column 0), n_β + 1 otherwise.
    node_cols: usize,
    h: [f64; 2],
    /// Image of node (i, j) at `j * node_cols + i`; β unwrapped as integrated.
    images: Vec<[f64; 2]>,
}

impl InterpolatedMap {
    /// The node coordinates of a window and grid, in storage order.
    pub fn nodes(window: &Window, grid: &Grid) -> Vec<[f64; 2]> {
        let h = cell_size(window, grid);
        let cols = Self::cols(window, grid);
        (0..=grid.n_v)
            .flat_map(|j| {
                (0..cols).map(move |i| {
                    [
                        window.beta_min + i as f64 * h[0],
                        window.v_min + j as f64 * h[1],
                    ]
                })
            })
            .collect()
    }

    fn cols(window: &Window, grid: &Grid) -> usize {
        if window.is_full_turn() {
            grid.n_beta
        } else {
            grid.n_beta + 1
        }
    }

    /// Map the nodes of `window` × `grid` exactly ([`map_nodes`]) and build the interpolation.
    pub fn new(rk: &Rk4, window: Window, grid: Grid) -> Self {
        let images = map_nodes(rk, &Self::nodes(&window, &grid));
        Self::from_images(window, grid, images)
    }

    /// Build from node images given in the order of [`InterpolatedMap::nodes`].
    pub fn from_images(window: Window, grid: Grid, images: Vec<[f64; 2]>) -> Self {
        let node_cols = Self::cols(&window, &grid);
        assert_eq!(
            images.len(),
            node_cols * (grid.n_v + 1),
            "one image per node"
        );
        InterpolatedMap {
            full_turn: window.is_full_turn(),
            node_cols,
            h: cell_size(&window, &grid),
            window,
            grid,
            images,
        }
    }

    /// Cell index and local coordinates (ξ, ζ) ∈ [0, 1]² of a point, if it lies in the window.
    pub fn locate(&self, x: [f64; 2]) -> Option<(usize, f64, f64)> {
        let w = &self.window;
        if !(x[1] >= w.v_min && x[1] <= w.v_max && x[0].is_finite()) {
            return None;
        }
        let b = (x[0] - w.beta_min).rem_euclid(TAU);
        if !self.full_turn && b >= w.beta_max - w.beta_min {
            return None;
        }
        let s = b / self.h[0];
        let t = (x[1] - w.v_min) / self.h[1];
        let i = (s.floor() as usize).min(self.grid.n_beta - 1);
        let j = (t.floor() as usize).min(self.grid.n_v - 1);
        Some((j * self.grid.n_beta + i, s - i as f64, t - j as f64))
    }

    /// The cell containing `x`, if it lies in the window.
    pub fn cell_of(&self, x: [f64; 2]) -> Option<usize> {
        self.locate(x).map(|(c, _, _)| c)
    }

    /// The exact image of node (i, j) (i ≤ n_β; on a full turn i = n_β is node 0 shifted).
    fn node_image(&self, i: usize, j: usize) -> [f64; 2] {
        if self.full_turn && i == self.grid.n_beta {
            let y = self.images[j * self.node_cols];
            [y[0] + TAU, y[1]]
        } else {
            self.images[j * self.node_cols + i]
        }
    }

    /// P̄(x) by (8.1), or None when x is outside the window or a corner image diverged.
    pub fn apply(&self, x: [f64; 2]) -> Option<[f64; 2]> {
        let (c, xi, zeta) = self.locate(x)?;
        let (i, j) = (c % self.grid.n_beta, c / self.grid.n_beta);
        let p00 = self.node_image(i, j);
        let p10 = self.node_image(i + 1, j);
        let p01 = self.node_image(i, j + 1);
        let p11 = self.node_image(i + 1, j + 1);
        if !(p00[0].is_finite() && p10[0].is_finite() && p01[0].is_finite() && p11[0].is_finite()) {
            return None;
        }
        // unwrap the β of the images to the branch nearest the (i, j) corner's image
        let near = |b: f64| b - TAU * ((b - p00[0]) / TAU).round();
        let (b10, b01, b11) = (near(p10[0]), near(p01[0]), near(p11[0]));
        let w00 = (1.0 - xi) * (1.0 - zeta);
        let w10 = xi * (1.0 - zeta);
        let w01 = (1.0 - xi) * zeta;
        let w11 = xi * zeta;
        Some([
            w00 * p00[0] + w10 * b10 + w01 * b01 + w11 * b11,
            w00 * p00[1] + w10 * p10[1] + w01 * p01[1] + w11 * p11[1],
        ])
    }

    /// One step of the interpolated map from a point of the window.
    pub fn step(&self, x: [f64; 2]) -> Image {
        match self.apply(x) {
            None => Image::Diverged,
            Some(y) => match self.cell_of(y) {
                Some(c) => Image::Cell(c, y),
                None => Image::Outside(y),
            },
        }
    }
}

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
        let mut x = cell_centre(&map.window, &grid, i0, j0);
        let mut cell = start;
        // (tag of the whole path, steps left after the path's last cell, group start)
        let (tag, tail, group) = loop {
            on_path[cell] = path_id;
            position[cell] = path.len() as u32;
            path.push(cell);
            match map.step(x) {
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
                    x = y;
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
/// keep their sorting label), then with `Integrated` integrate the centres of the boundary
/// cells with the true equation until an attractor captures them. Cells are processed in
/// parallel, each from its own centre, so the result does not depend on the thread count.
/// Returns the number of cells whose label changed.
fn settle_cells(
    rk: &Rk4,
    settler: &Settler,
    labels: &mut [u32],
    steps: &mut [u32],
    attractors: &[crate::basins::BasinAttractor],
    settings: &BasinSettings,
) -> usize {
    let map = settler.map;
    let grid = map.grid;
    let centre = |c: usize| cell_centre(&map.window, &grid, c % grid.n_beta, c / grid.n_beta);
    let before = labels.to_vec();
    if settings.settle == Settle::SortingOnly {
        return 0;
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
    if settings.settle == Settle::Integrated {
        let boundary = boundary_cells(labels, grid, map.window.is_full_turn());
        let cells: Vec<usize> = (0..grid.cells()).filter(|&c| boundary[c]).collect();
        let direct: Vec<Option<(u32, usize)>> = cells
            .par_iter()
            .map(|&c| capture(rk, centre(c), attractors, &settings.capture))
            .collect();
        for (&c, d) in cells.iter().zip(direct) {
            if let Some((label, periods)) = d {
                labels[c] = label;
                steps[c] = periods as u32;
            }
        }
    }
    labels.iter().zip(&before).filter(|(a, b)| a != b).count()
}

/// The whole MICM on `settings.window`, continuing leaving paths on `context` if given.
pub(crate) fn run(
    rk: &Rk4,
    settings: &BasinSettings,
    context: Option<&BasinMap>,
) -> Result<BasinMap> {
    let t_start = Instant::now();
    let mut timing = Timing::default();
    let map = match settings.node_steps_per_period {
        Some(n) if n != rk.steps_per_period => {
            let node_rk = Rk4::new(rk.model, settings.section, n, rk.tau0);
            InterpolatedMap::new(&node_rk, settings.window, settings.grid)
        }
        _ => InterpolatedMap::new(rk, settings.window, settings.grid),
    };
    timing.node_images = seconds(t_start);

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
    let settler = Settler::new(&map, &attractors, settings.settling, None, parent.as_ref());
    let relabelled = settle_cells(rk, &settler, &mut labels, &mut steps, &attractors, settings);
    timing.boundary = seconds(t);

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
    })
}
