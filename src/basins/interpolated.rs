//! The exact section map at the grid nodes and its interpolation — the interpolated cell
//! mapping of Tongue & Gu (1988) as modified by Ge & Lee (1997), paper §8.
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

use std::f64::consts::TAU;

use rayon::prelude::*;

use crate::basins::{cell_size, Grid, Window};
use crate::error::Result;
use crate::integrate::ensemble::{Ensemble, LANES};
use crate::integrate::{NoTorque, Rk4};

/// The exact section map P: one section period of RK4 from τ0 (the drive is Ts-periodic, so
/// every period is the same map). Err on divergence.
pub fn section_map(rk: &Rk4, x: [f64; 2]) -> Result<[f64; 2]> {
    let n = rk.steps_per_period as u64;
    let mut x = x;
    for k in 0..n {
        x = rk.step(k, x, &NoTorque);
    }
    rk.check_state(rk.tau(n), x)?;
    Ok(x)
}

/// Map every node through one section period (in parallel; each node independent, so the
/// images do not depend on the thread count). A diverged node's image is NaN.
///
/// This is the one place where the node images are integrated: [`LANES`] nodes at a time on the
/// SIMD ensemble (each lane the scalar [`section_map`] of its node to rounding, the ensemble's
/// lane-by-lane agreement with [`Rk4::step_with`](crate::integrate::Rk4::step_with)). A lane is
/// diverged, as on every ensemble, when |v| passed the step's speed limit at some step of the
/// period, not only at its end.
pub fn map_nodes(rk: &Rk4, nodes: &[[f64; 2]]) -> Vec<[f64; 2]> {
    nodes
        .par_chunks(nodes_per_task(nodes.len(), rayon::current_num_threads()))
        .flat_map_iter(|chunk| map_node_chunk(rk, chunk))
        .collect()
}

/// Nodes one parallel task maps: whole ensembles, at least [`MIN_ENSEMBLES_PER_TASK`] of them so
/// that a task amortises building its ensemble (the steppers, the drive table), at most
/// [`MAX_ENSEMBLES_PER_TASK`], and otherwise [`TASKS_PER_THREAD`] tasks per thread for the
/// balance. Every lane is independent of its neighbours, so the images do not depend on it.
fn nodes_per_task(nodes: usize, threads: usize) -> usize {
    let ensembles = nodes.div_ceil(LANES);
    let per_task = ensembles
        .div_ceil(TASKS_PER_THREAD * threads.max(1))
        .clamp(MIN_ENSEMBLES_PER_TASK, MAX_ENSEMBLES_PER_TASK);
    per_task * LANES
}

const MIN_ENSEMBLES_PER_TASK: usize = 16;
const MAX_ENSEMBLES_PER_TASK: usize = 256;
const TASKS_PER_THREAD: usize = 8;

/// The images of `nodes` by one ensemble reused batch after batch when the drive is tabulated
/// (every period is then the same map, so restarting a lane at the period boundary is a new
/// trajectory from τ0), a fresh ensemble per batch otherwise.
fn map_node_chunk(rk: &Rk4, nodes: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut out = Vec::with_capacity(nodes.len());
    let mut reused: Option<Ensemble> = None;
    for batch in nodes.chunks(LANES) {
        let fresh = || Ensemble::from_steppers(&vec![rk.clone(); batch.len()], batch);
        let e = match reused.as_mut() {
            Some(e) if rk.is_tabulated() && e.len() == batch.len() => {
                for (i, &x) in batch.iter().enumerate() {
                    e.set_state(i, x);
                }
                e
            }
            _ => match fresh() {
                Ok(e) => reused.insert(e),
                // not reached: a batch is 1 to LANES nodes on one stepper
                Err(_) => {
                    out.extend(
                        batch
                            .iter()
                            .map(|&x| section_map(rk, x).unwrap_or([f64::NAN; 2])),
                    );
                    continue;
                }
            },
        };
        e.advance_period();
        out.extend((0..batch.len()).map(|i| match e.status(i) {
            Ok(()) => e.state(i),
            Err(_) => [f64::NAN; 2],
        }));
    }
    out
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
    pub fn node_image(&self, i: usize, j: usize) -> [f64; 2] {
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
        self.apply_located(c, xi, zeta)
    }

    /// P̄ by (8.1) at the point of cell `c` with local coordinates (ξ, ζ) (as [`Self::locate`]
    /// gives them), or None when a corner image diverged.
    pub fn apply_located(&self, c: usize, xi: f64, zeta: f64) -> Option<[f64; 2]> {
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
