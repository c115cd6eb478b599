//! The geometry of the basin view: what a map depends on ([`MapKey`]), the MICM settings the
//! view computes with, the grid that fits a pane, the mapping between cells and display pixels,
//! the layout of the view, and the renumbering that keeps a basin's colour when zooming.

use ratatui::layout::{Constraint, Layout, Rect};

use crate::basins::{default_v_range, BasinMap, BasinSettings, Grid, Window};
use crate::error::Result;
use crate::integrate::{Rk4, Section};
use crate::model::{Model, Params};
use crate::preset::Preset;

/// Most cells of a map computed for the screen (node images dominate the time: about
/// 1 µs × steps per period per cell and core).
pub const MAX_CELLS: usize = 100_000;

/// Largest number of grid cells per display pixel along each axis.
pub const MAX_OVERSAMPLE: usize = 4;

/// RK4 steps per period of the node images (the refinement of the attractors uses the
/// preset's): docs/basins.md measured the same agreement with brute force at 50 as at 200.
pub const NODE_STEPS: usize = 50;

/// What a basin map depends on besides its window and grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapKey {
    pub params: Params,
    pub section: Section,
    pub steps_per_period: usize,
    pub tau0: f64,
}

impl MapKey {
    /// The current parameters with the preset's run settings.
    pub fn new(preset: &Preset, params: Params) -> Self {
        MapKey {
            params,
            section: preset.run.section,
            steps_per_period: preset.run.steps_per_period,
            tau0: preset.run.tau0,
        }
    }

    /// The stepper of the section map.
    pub fn rk4(&self) -> Result<Rk4> {
        let model = Model::new(self.params)?;
        Ok(Rk4::new(
            model,
            self.section,
            self.steps_per_period,
            self.tau0,
        ))
    }

    /// β over a full turn, v in ±(1.5 η + 1) (`pendulab basins`' default window).
    pub fn full_window(&self) -> Window {
        let (v0, v1) = default_v_range(&self.params);
        Window::full_turn(v0, v1)
    }
}

/// The MICM settings the view computes with on `window` (full turn `full`) at `grid`.
pub fn settings(
    full: Window,
    window: Window,
    grid: Grid,
    steps_per_period: usize,
) -> BasinSettings {
    let mut s = BasinSettings::new(window, grid);
    s.context_v = (full.v_min, full.v_max);
    s.node_steps_per_period = Some(NODE_STEPS.min(steps_per_period.max(4)));
    s
}

/// Grid cells per display pixel along each axis for a map of `pixels` display pixels.
pub fn oversample(pixels: usize) -> usize {
    (1..=MAX_OVERSAMPLE)
        .rev()
        .find(|s| pixels * s * s <= MAX_CELLS)
        .unwrap_or(1)
}

/// The grid for a map pane of `width` × `height` characters (two pixels per character
/// vertically), or None when the pane is too small to hold a map.
pub fn grid_for_pane(width: u16, height: u16) -> Option<Grid> {
    let (w, h) = (width as usize, 2 * height as usize);
    if w < 2 || h < 2 {
        return None;
    }
    let pixels = w * h;
    let s = oversample(pixels);
    let shrink = if pixels > MAX_CELLS {
        (MAX_CELLS as f64 / pixels as f64).sqrt()
    } else {
        1.0
    };
    let n = |p: usize| (((p * s) as f64 * shrink) as usize).max(2);
    Some(Grid {
        n_beta: n(w),
        n_v: n(h),
    })
}

/// Width of the legend column (shown from [`LEGEND_FROM`] columns on).
pub const LEGEND_WIDTH: u16 = 30;
pub const LEGEND_FROM: u16 = 80;
/// Width of the v labels left of the map.
const V_LABEL_WIDTH: u16 = 7;

/// Where the parts of the view go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BasinsLayout {
    /// The bordered block around the map and its axes.
    pub block: Rect,
    /// The map itself (one character = one display pixel wide, two high).
    pub map: Rect,
    /// The v labels (left of the map) and the β labels (under it).
    pub v_labels: Rect,
    pub beta_labels: Rect,
    pub legend: Rect,
    /// Two lines: the cursor / state line and the key hints.
    pub status: Rect,
}

/// The layout of the view in `area` (any size; parts may be empty).
pub fn layout(area: Rect) -> BasinsLayout {
    let [body, status] = Layout::vertical([Constraint::Min(0), Constraint::Length(2)]).areas(area);
    let legend_width = if area.width >= LEGEND_FROM {
        LEGEND_WIDTH
    } else {
        0
    };
    let [block, legend] =
        Layout::horizontal([Constraint::Min(0), Constraint::Length(legend_width)]).areas(body);
    let inner = block.inner(ratatui::layout::Margin::new(1, 1));
    let [upper, beta_labels] =
        Layout::vertical([Constraint::Min(0), Constraint::Length(1)]).areas(inner);
    let [v_labels, map] =
        Layout::horizontal([Constraint::Length(V_LABEL_WIDTH), Constraint::Min(0)]).areas(upper);
    let beta_labels = Rect {
        x: map.x,
        width: map.width,
        ..beta_labels
    };
    BasinsLayout {
        block,
        map,
        v_labels,
        beta_labels,
        legend,
        status,
    }
}

/// The interval of half-width `half` centred at `c` as far as it fits into [lo, hi].
pub fn fit(c: f64, half: f64, lo: f64, hi: f64) -> (f64, f64) {
    let c = c.clamp(lo + half, hi - half);
    (c - half, c + half)
}

/// The cell of `grid` on `window` containing `x` (clamped to the grid).
pub fn cell_containing(window: &Window, grid: &Grid, x: [f64; 2]) -> (usize, usize) {
    let h = crate::basins::cell_size(window, grid);
    let idx = |x: f64, lo: f64, h: f64, n: usize| {
        let k = ((x - lo) / h).floor();
        if k.is_finite() {
            (k.max(0.0) as usize).min(n - 1)
        } else {
            0
        }
    };
    (
        idx(x[0], window.beta_min, h[0], grid.n_beta),
        idx(x[1], window.v_min, h[1], grid.n_v),
    )
}

/// The cell (along one axis of `n` cells) a display pixel of `pixels` shows: the one at the
/// pixel's centre.
pub fn cell_of_pixel(pixel: usize, pixels: usize, n: usize) -> usize {
    (((pixel as f64 + 0.5) * n as f64 / pixels.max(1) as f64) as usize).min(n.saturating_sub(1))
}

/// The display pixel (along one axis of `pixels`) that cell `cell` of `n` falls in.
pub fn pixel_of(cell: usize, n: usize, pixels: usize) -> usize {
    (((cell as f64 + 0.5) * pixels as f64 / n.max(1) as f64) as usize).min(pixels.saturating_sub(1))
}

/// Two section points closer than this (β mod 2π) put two attractors of the same period and
/// rotation on the same orbit.
const SAME_ORBIT_TOL: f64 = 0.05;

/// Renumber the attractors of `map` (a zoom) like the ones of `reference` (the full map) they
/// match — same period and rotation number and a common section point within
/// [`SAME_ORBIT_TOL`] — so a basin keeps its colour and letter when zooming. An attractor of
/// the reference missing from the zoom is listed with no cells; unmatched ones come after.
pub fn align_labels(map: &mut BasinMap, reference: &BasinMap) {
    let same = |a: &crate::basins::BasinAttractor, b: &crate::basins::BasinAttractor| {
        a.period() == b.period()
            && (a.rotation - b.rotation).abs() < 1e-6
            && a.points.iter().any(|p| {
                b.points
                    .iter()
                    .any(|q| crate::analysis::classify::section_distance(*p, *q) < SAME_ORBIT_TOL)
            })
    };
    let n_ref = reference.attractors.len();
    let mut slots: Vec<Option<crate::basins::BasinAttractor>> = vec![None; n_ref];
    let mut new_label = vec![0u32; map.attractors.len()];
    let mut extra = Vec::new();
    for (k, a) in map.attractors.iter().enumerate() {
        let found = (0..n_ref).find(|&r| slots[r].is_none() && same(a, &reference.attractors[r]));
        match found {
            Some(r) => {
                slots[r] = Some(a.clone());
                new_label[k] = r as u32;
            }
            None => {
                new_label[k] = (n_ref + extra.len()) as u32;
                extra.push(a.clone());
            }
        }
    }
    let mut attractors: Vec<_> = slots
        .into_iter()
        .zip(&reference.attractors)
        .map(|(slot, r)| {
            slot.unwrap_or_else(|| {
                let mut empty = r.clone();
                empty.cells = 0;
                empty.basin_fraction = 0.0;
                empty
            })
        })
        .collect();
    attractors.extend(extra);
    for l in &mut map.labels {
        if *l != crate::basins::SINK {
            *l = new_label[*l as usize];
        }
    }
    map.attractors = attractors;
}
