//! Basins of attraction on the stroboscopic section by the modified interpolated cell mapping
//! (MICM) of Ge & Lee (paper §8, docs/model.md §4), with a brute-force check and the fractal
//! dimension of the basin boundary.
//!
//! The pipeline ([`compute_basins`]):
//! 1. grid a window of the section plane (β, v) into N1 × N2 cells and map every grid node
//!    exactly through one section period by RK4 ([`interpolated::map_nodes`], rayon) — the only
//!    integrations of the whole map;
//! 2. approximate the section map anywhere by bilinear interpolation of the four node images of
//!    the enclosing cell (paper (8.1)), seam-correct in β ([`interpolated::InterpolatedMap`]);
//! 3. sort the cells in Hsu's manner on the interpolated map ([`micm`]): paths that
//!    meet a processed cell inherit its label, paths that return into themselves form periodic
//!    groups (candidate attractors);
//! 4. refine every candidate by integrating the true equation to its exact attractor, classify
//!    it, and merge candidates that reach the same attractor ([`attractors`]);
//! 5. settle every cell's centre on the interpolated map onto an attractor's core
//!    ([`settle`]), and with `refine` integrate the boundary cells' centres directly;
//! 6. boundary cells and the box-counting / uncertainty dimension ([`boundary`]).
//!
//! [`zoom`] recomputes a sub-window at full resolution, continuing paths that leave it on a
//! context map of the whole section; [`check`] labels cells by direct integration.
//!
//! The result [`BasinMap`] is meant to be drawn directly: `label_at(i, j)` per cell (row j = 0
//! is v_min), [`SINK`] for cells that leave the v range, and every attractor's exact section
//! points with β wrapped to (−π, π].

pub mod accuracy;
pub mod adaptive;
pub mod attractors;
pub mod boundary;
pub mod check;
pub mod direct;
pub mod entropy;
pub mod interpolated;
pub mod micm;
pub mod settle;
pub mod verify;

use std::f64::consts::{PI, TAU};
use std::time::Instant;

use crate::error::{Error, Result};
use crate::integrate::{Rk4, Section};
use crate::model::{wrap_angle, Model, Params};

pub use accuracy::{
    accuracy_warning, estimated_seconds, warning_text, wilson_interval, SampledAccuracy,
    SampledFraction, TARGET_AGREEMENT,
};
pub use adaptive::{resolved_cells, AdaptiveSettings, RefineReport};
pub use attractors::{BasinAttractor, RefineSettings};
pub use boundary::{boundary_cells, box_counting_dimension, uncertainty_dimension, DimensionFit};
pub use check::{capture, CaptureSettings, CaptureState};
pub use direct::{label_points, DirectLabel, DirectSettings, Trusted};
pub use entropy::{basin_entropy, wada_test, BasinEntropy, WadaTest};
pub use interpolated::{map_nodes, InterpolatedMap};
pub use settle::{SettleSettings, Settler};
pub use verify::{brute_force_labels, check_against_brute_force, CheckReport};

/// Label of a cell whose path left the v range of the outermost window ("sink" cell).
pub const SINK: u32 = u32::MAX;

/// A rectangle of the section plane: β ∈ [beta_min, beta_max), v ∈ [v_min, v_max].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Window {
    pub beta_min: f64,
    pub beta_max: f64,
    pub v_min: f64,
    pub v_max: f64,
}

/// The v range of the default window for `params`: ±(1.5 η + 1), since rotations run at v ≈ ±η.
pub fn default_v_range(params: &Params) -> (f64, f64) {
    let v = 1.5 * params.eta + 1.0;
    (-v, v)
}

impl Window {
    /// β over a full turn [−π, π) with the given v range.
    pub fn full_turn(v_min: f64, v_max: f64) -> Self {
        Window {
            beta_min: -PI,
            beta_max: PI,
            v_min,
            v_max,
        }
    }

    /// Parse `B0:B1:V0:V1` (numbers, or `pi`/`-pi` for ±π).
    pub fn parse(text: &str) -> Result<Self> {
        let parts: Vec<&str> = text.split(':').collect();
        if parts.len() != 4 {
            return Err(Error::Input(format!(
                "--window {text}: expected B0:B1:V0:V1, e.g. --window -pi:pi:-4:4"
            )));
        }
        let num = |s: &str| -> Result<f64> {
            let t = s.trim().to_ascii_lowercase();
            let (sign, body) = match t.strip_prefix('-') {
                Some(rest) => (-1.0, rest.to_string()),
                None => (1.0, t.clone()),
            };
            let value = match body.as_str() {
                "pi" => PI,
                _ => body.parse::<f64>().map_err(|_| {
                    Error::Input(format!("--window {text}: '{s}' is not a number (or pi)"))
                })?,
            };
            Ok(sign * value)
        };
        let w = Window {
            beta_min: num(parts[0])?,
            beta_max: num(parts[1])?,
            v_min: num(parts[2])?,
            v_max: num(parts[3])?,
        };
        w.validate()?;
        Ok(w)
    }

    /// The window must be finite, non-empty and at most one turn wide in β.
    pub fn validate(&self) -> Result<()> {
        for (field, value) in [
            ("window beta_min", self.beta_min),
            ("window beta_max", self.beta_max),
            ("window v_min", self.v_min),
            ("window v_max", self.v_max),
        ] {
            if !value.is_finite() {
                return Err(Error::InvalidParameter {
                    field: field.into(),
                    rule: "a finite number".into(),
                    value,
                });
            }
        }
        if self.beta_max <= self.beta_min {
            return Err(Error::InvalidParameter {
                field: "window beta_max".into(),
                rule: format!("> beta_min = {} (the window is empty)", self.beta_min),
                value: self.beta_max,
            });
        }
        if self.beta_max - self.beta_min > TAU * (1.0 + 1e-12) {
            return Err(Error::InvalidParameter {
                field: "window beta_max - beta_min".into(),
                rule: "<= 2π (β is an angle: one turn covers the section)".into(),
                value: self.beta_max - self.beta_min,
            });
        }
        if self.v_max <= self.v_min {
            return Err(Error::InvalidParameter {
                field: "window v_max".into(),
                rule: format!("> v_min = {} (the window is empty)", self.v_min),
                value: self.v_max,
            });
        }
        Ok(())
    }

    /// True when the β range is a full turn, so the map wraps in β.
    pub fn is_full_turn(&self) -> bool {
        (self.beta_max - self.beta_min - TAU).abs() < 1e-9
    }

    /// True when the point lies in the window (β taken modulo 2π for a full turn).
    pub fn contains(&self, x: [f64; 2]) -> bool {
        if x[1] < self.v_min || x[1] > self.v_max || !x[0].is_finite() {
            return false;
        }
        if self.is_full_turn() {
            return true;
        }
        let b = self.beta_min + (x[0] - self.beta_min).rem_euclid(TAU);
        b < self.beta_max
    }
}

/// Cells per axis: `n_beta` × `n_v`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Grid {
    pub n_beta: usize,
    pub n_v: usize,
}

impl Grid {
    /// Parse `400x400` (β cells × v cells).
    pub fn parse(text: &str) -> Result<Self> {
        let (a, b) = text
            .split_once(['x', 'X'])
            .ok_or_else(|| Error::Input(format!("--grid {text}: expected N1xN2, e.g. 400x400")))?;
        let count = |s: &str| -> Result<usize> {
            s.trim().parse::<usize>().map_err(|_| {
                Error::Input(format!(
                    "--grid {text}: '{s}' is not a non-negative whole number"
                ))
            })
        };
        let g = Grid {
            n_beta: count(a)?,
            n_v: count(b)?,
        };
        g.validate()?;
        Ok(g)
    }

    /// At least 2 cells per axis, at most 2^31 cells.
    pub fn validate(&self) -> Result<()> {
        for (field, n) in [("grid n_beta", self.n_beta), ("grid n_v", self.n_v)] {
            if n < 2 {
                return Err(Error::InvalidParameter {
                    field: field.into(),
                    rule: ">= 2 cells".into(),
                    value: n as f64,
                });
            }
        }
        if self.cells() > (1 << 31) {
            return Err(Error::InvalidParameter {
                field: "grid n_beta × n_v".into(),
                rule: "<= 2^31 cells".into(),
                value: self.cells() as f64,
            });
        }
        Ok(())
    }

    pub fn cells(&self) -> usize {
        self.n_beta * self.n_v
    }
}

/// How the labels of the cell sorting are settled afterwards.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Settle {
    /// Keep the labels of the cell sorting.
    SortingOnly,
    /// Iterate the interpolated map from every cell's centre until an attractor's core
    /// captures it ([`settle::Settler`]; no integration; the default).
    #[default]
    Interpolated,
    /// As `Interpolated`, then refine adaptively (`--refine`, [`adaptive`]): cells whose
    /// image straddles labels are subdivided, and the centres of those still unresolved are
    /// integrated directly on the SIMD ensemble.
    #[serde(rename = "refine")]
    Integrated,
    /// Every cell's centre integrated directly on the SIMD ensemble (`--exact`).
    Exact,
}

/// Everything [`compute_basins`] needs besides the stepper.
#[derive(Debug, Clone, PartialEq)]
pub struct BasinSettings {
    pub window: Window,
    pub grid: Grid,
    pub refine: RefineSettings,
    pub settle: Settle,
    pub settling: SettleSettings,
    pub capture: CaptureSettings,
    /// For a window smaller than the whole section: the v range (default: the window's; give
    /// the whole range of the motion for a zoom) and grid of the context map on which paths
    /// that leave the window are continued.
    pub context_v: (f64, f64),
    pub context_grid: Grid,
    /// RK4 steps per period for the node images only (None: the stepper's). The node images
    /// need an error well below the O(h²) interpolation error, not the accuracy of the
    /// refinement and of the brute force, which always use the stepper's steps.
    pub node_steps_per_period: Option<usize>,
    /// The section the stepper samples (for a stepper with other node steps).
    pub section: Section,
    /// Direct labelling on the ensemble (the refinement, `--exact` and the sample).
    pub direct: DirectSettings,
    pub adaptive: AdaptiveSettings,
    /// Random cells checked by direct integration for the map's stated accuracy (0: none),
    /// and the seed that draws them.
    pub sample: usize,
    pub sample_seed: u64,
}

/// Cells of the built-in accuracy sample of every map.
pub const DEFAULT_SAMPLE: usize = 400;

impl BasinSettings {
    /// Defaults on `window` with `grid`.
    pub fn new(window: Window, grid: Grid) -> Self {
        BasinSettings {
            window,
            grid,
            refine: RefineSettings::default(),
            settle: Settle::default(),
            settling: SettleSettings::default(),
            capture: CaptureSettings::default(),
            context_v: (window.v_min, window.v_max),
            context_grid: Grid {
                n_beta: 200,
                n_v: 200,
            },
            node_steps_per_period: None,
            section: Section::Eta,
            direct: DirectSettings::default(),
            adaptive: AdaptiveSettings::default(),
            sample: DEFAULT_SAMPLE,
            sample_seed: 0x5eed_ba51,
        }
    }

    pub fn validate(&self) -> Result<()> {
        self.window.validate()?;
        self.grid.validate()?;
        self.context_grid.validate()?;
        if let Some(n) = self.node_steps_per_period {
            if n < 4 {
                return Err(Error::InvalidParameter {
                    field: "node steps per period".into(),
                    rule: ">= 4".into(),
                    value: n as f64,
                });
            }
        }
        self.refine.validate()
    }
}

/// Wall-clock seconds of each stage.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Timing {
    /// The context map of a zoom computed by [`compute_basins`] (0 otherwise).
    pub context: f64,
    pub node_images: f64,
    pub sorting: f64,
    pub refinement: f64,
    /// The settling of the cells ([`Settle`]) on the interpolated map.
    pub boundary: f64,
    /// The adaptive refinement or the direct labelling of every cell ([`Settle`]).
    pub direct: f64,
    /// The accuracy sample.
    pub sample: f64,
    pub total: f64,
}

/// The basin map of one window: per cell its attractor label and steps to settle, per
/// attractor its exact section points, period, rotation number and basin fraction.
#[derive(Debug, Clone)]
pub struct BasinMap {
    pub window: Window,
    pub grid: Grid,
    /// Attractor index per cell (into `attractors`) or [`SINK`]; row-major, index
    /// `j * n_beta + i`, cell i spans β ∈ [β_min + i h_β, β_min + (i+1) h_β), row j = 0 is v_min.
    pub labels: Vec<u32>,
    /// Interpolated-map steps from the cell until its path reached its attractor's cells.
    pub steps: Vec<u32>,
    pub attractors: Vec<BasinAttractor>,
    /// Periodic groups found by the cell sorting, before merging.
    pub candidates: usize,
    /// Fraction of cells labelled [`SINK`].
    pub sink_fraction: f64,
    /// Cells whose sorting label the settling changed (see [`Settle`]).
    pub relabelled: usize,
    pub timing: Timing,
    /// The interpolated section map (for point queries and zooms).
    pub map: InterpolatedMap,
    /// Per cell, the fraction of its area known to share its label ([`adaptive`]).
    pub confidence: Vec<f32>,
    /// What `--refine` / `--exact` did (None for the interpolated map alone).
    pub refinement: Option<RefineReport>,
    /// The stated accuracy from the built-in sample (None when the sample is 0).
    pub accuracy: Option<SampledAccuracy>,
    /// Basin entropy with boxes of [`DEFAULT_ENTROPY_BOX`] cells.
    pub entropy: BasinEntropy,
}

/// Box side (cells) of the basin entropy every map carries.
pub const DEFAULT_ENTROPY_BOX: usize = 5;

impl BasinMap {
    /// Label of cell (i, j): i along β, j along v (j = 0 at v_min).
    pub fn label_at(&self, i: usize, j: usize) -> u32 {
        self.labels[j * self.grid.n_beta + i]
    }

    /// Width of a cell in β and in v.
    pub fn cell_size(&self) -> [f64; 2] {
        cell_size(&self.window, &self.grid)
    }

    /// Centre of cell (i, j).
    pub fn cell_centre(&self, i: usize, j: usize) -> [f64; 2] {
        cell_centre(&self.window, &self.grid, i, j)
    }

    /// The cell (i, j) containing a point of the section, if it lies in the window.
    pub fn cell_of(&self, x: [f64; 2]) -> Option<(usize, usize)> {
        self.map
            .cell_of(x)
            .map(|c| (c % self.grid.n_beta, c / self.grid.n_beta))
    }

    /// The label of the cell containing `x`, if it lies in the window.
    pub fn label_of(&self, x: [f64; 2]) -> Option<u32> {
        self.map.cell_of(x).map(|c| self.labels[c])
    }

    /// Cells with a differently labelled neighbour ([`boundary::boundary_cells`]).
    pub fn boundary(&self) -> Vec<bool> {
        boundary_cells(&self.labels, self.grid, self.window.is_full_turn())
    }

    /// The sampled agreement is below [`TARGET_AGREEMENT`].
    pub fn needs_warning(&self) -> bool {
        self.accuracy
            .as_ref()
            .is_some_and(SampledAccuracy::below_target)
    }

    /// Cells the adaptive refinement would integrate directly: those not resolved (confidence
    /// below 1).
    pub fn unresolved_cells(&self) -> usize {
        self.confidence.iter().filter(|&&c| c < 1.0).count()
    }

    /// A short human-readable name of a label.
    pub fn label_name(&self, label: u32) -> String {
        if label == SINK {
            "sink".into()
        } else {
            self.attractors[label as usize].name()
        }
    }
}

/// Width of a cell in β and in v.
pub fn cell_size(window: &Window, grid: &Grid) -> [f64; 2] {
    [
        (window.beta_max - window.beta_min) / grid.n_beta as f64,
        (window.v_max - window.v_min) / grid.n_v as f64,
    ]
}

/// Centre of cell (i, j) of `grid` on `window`.
pub fn cell_centre(window: &Window, grid: &Grid, i: usize, j: usize) -> [f64; 2] {
    let h = cell_size(window, grid);
    [
        window.beta_min + (i as f64 + 0.5) * h[0],
        window.v_min + (j as f64 + 0.5) * h[1],
    ]
}

/// The section map must be autonomous: the drive has to be periodic with the section period.
pub fn require_periodic_section(model: &Model, section: Section) -> Result<()> {
    let p = &model.params;
    let periodic = match section {
        Section::Eta => p.eta_s == p.eta || p.d == 0.0,
        Section::EtaS => p.eta_s == p.eta || p.gamma == 0.0,
    };
    if periodic {
        Ok(())
    } else {
        Err(Error::Input(format!(
            "basins need a section map that does not change from period to period: \
             set eta_s = eta (now eta = {}, eta_s = {}) or d = 0",
            p.eta, p.eta_s
        )))
    }
}

/// Compute the basin map of `settings.window` by MICM. A window smaller than the whole section
/// gets a context map (full turn × `context_v` at `context_grid`) on which leaving paths are
/// continued; see [`zoom`] to reuse an existing map as the context.
pub fn compute_basins(rk: &Rk4, section: Section, settings: &BasinSettings) -> Result<BasinMap> {
    compute_basins_reporting(rk, section, settings, &|_| {})
}

/// [`compute_basins`], telling `progress` how many cells the refinement (or `--exact`) has
/// labelled directly so far.
pub fn compute_basins_reporting(
    rk: &Rk4,
    section: Section,
    settings: &BasinSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<BasinMap> {
    let settings = &with_section(rk, section, settings)?;
    let Some(ctx_settings) = context_settings(settings) else {
        return micm::run(rk, settings, None, progress);
    };
    let t = Instant::now();
    let mut ctx_settings = ctx_settings;
    ctx_settings.settle = settings.settle.min(Settle::Interpolated);
    ctx_settings.sample = 0;
    let context = micm::run(rk, &ctx_settings, None, &|_| {})?;
    let mut map = micm::run(rk, settings, Some(&context), progress)?;
    map.timing.context = seconds(t) - map.timing.total;
    map.timing.total += map.timing.context;
    Ok(map)
}

/// `settings` validated for `rk` and `section`, with the section set.
fn with_section(rk: &Rk4, section: Section, settings: &BasinSettings) -> Result<BasinSettings> {
    settings.validate()?;
    require_periodic_section(&rk.model, section)?;
    let mut s = settings.clone();
    s.section = section;
    Ok(s)
}

/// The settings of the context map of a window smaller than the whole section (None for a
/// full turn covering the context's v range).
fn context_settings(settings: &BasinSettings) -> Option<BasinSettings> {
    let w = settings.window;
    if w.is_full_turn() && w.v_min <= settings.context_v.0 && w.v_max >= settings.context_v.1 {
        return None;
    }
    let mut ctx = settings.clone();
    ctx.window = Window::full_turn(
        settings.context_v.0.min(w.v_min),
        settings.context_v.1.max(w.v_max),
    );
    ctx.grid = settings.context_grid;
    Some(ctx)
}

/// The node grids whose images [`compute_basins`] integrates, in order: the context map's (for
/// a window that needs one), then the window's. Their node rows (n_v + 1 each) are the work
/// items of a basin map computed in parts ([`node_image_rows`], [`basins_from_images`]).
pub fn node_grids(
    rk: &Rk4,
    section: Section,
    settings: &BasinSettings,
) -> Result<Vec<(Window, Grid)>> {
    let settings = with_section(rk, section, settings)?;
    Ok(context_settings(&settings)
        .into_iter()
        .chain([settings])
        .map(|s| (s.window, s.grid))
        .collect())
}

/// The images of the node rows `rows` (row j at v_min + j h_v) of one grid of [`node_grids`],
/// in the order of [`InterpolatedMap::nodes`], integrated as [`compute_basins`] integrates
/// them (each node independent of the others).
pub fn node_image_rows(
    rk: &Rk4,
    section: Section,
    settings: &BasinSettings,
    (window, grid): (Window, Grid),
    rows: std::ops::Range<usize>,
) -> Result<Vec<[f64; 2]>> {
    let settings = with_section(rk, section, settings)?;
    let nodes = InterpolatedMap::nodes(&window, &grid);
    let cols = nodes.len() / (grid.n_v + 1);
    let end = rows.end.min(grid.n_v + 1);
    let start = rows.start.min(end);
    Ok(map_nodes(
        &micm::node_stepper(rk, &settings),
        &nodes[start * cols..end * cols],
    ))
}

/// [`compute_basins`] from node images already integrated, one list per grid of
/// [`node_grids`] in the order of [`InterpolatedMap::nodes`]: the cell sorting, the attractor
/// merging and the settling, as [`compute_basins`] does them.
pub fn basins_from_images(
    rk: &Rk4,
    section: Section,
    settings: &BasinSettings,
    images: Vec<Vec<[f64; 2]>>,
) -> Result<BasinMap> {
    let settings = &with_section(rk, section, settings)?;
    let ctx_settings = context_settings(settings);
    let grids: Vec<&BasinSettings> = ctx_settings.iter().chain([settings]).collect();
    if images.len() != grids.len() {
        return Err(Error::Input(format!(
            "{} lists of node images for {} node grids",
            images.len(),
            grids.len()
        )));
    }
    let mut maps = Vec::with_capacity(grids.len());
    for (s, im) in grids.iter().zip(images) {
        let nodes = InterpolatedMap::nodes(&s.window, &s.grid).len();
        if im.len() != nodes {
            return Err(Error::Input(format!(
                "{} node images for the {} nodes of a {}x{} grid",
                im.len(),
                nodes,
                s.grid.n_beta,
                s.grid.n_v
            )));
        }
        maps.push(InterpolatedMap::from_images(s.window, s.grid, im));
    }
    let t = Instant::now();
    let mut maps = maps.into_iter();
    let context = match (ctx_settings.as_ref(), &mut maps) {
        (Some(c), m) => m
            .next()
            .map(|m| {
                let mut c = c.clone();
                c.settle = c.settle.min(Settle::Interpolated);
                c.sample = 0;
                micm::run_on(rk, &c, None, m, t, &|_| {})
            })
            .transpose()?,
        (None, _) => None,
    };
    let window = maps
        .next()
        .ok_or_else(|| Error::Input("no node images for the window".into()))?;
    micm::run_on(
        rk,
        settings,
        context.as_ref(),
        window,
        Instant::now(),
        &|_| {},
    )
}

/// Recompute the sub-window `window` at resolution `grid`, continuing the paths that leave it
/// on `context` (a map of the whole section, e.g. the one on screen) and starting from its
/// attractors (paper Figures 7(b)–(d)).
pub fn zoom(
    rk: &Rk4,
    section: Section,
    context: &BasinMap,
    window: Window,
    grid: Grid,
    settings: &BasinSettings,
) -> Result<BasinMap> {
    require_periodic_section(&rk.model, section)?;
    let mut s = settings.clone();
    s.window = window;
    s.grid = grid;
    s.section = section;
    s.validate()?;
    micm::run(rk, &s, Some(context), &|_| {})
}

/// Wrap β of a section point to (−π, π].
pub(crate) fn wrap_point(x: [f64; 2]) -> [f64; 2] {
    [wrap_angle(x[0]), x[1]]
}

/// Seconds since `t`.
pub(crate) fn seconds(t: Instant) -> f64 {
    t.elapsed().as_secs_f64()
}
