//! State of the full-screen basin map (`B`): the basin map of the current parameters computed
//! by MICM ([`crate::basins::compute_basins`], paper §8) on a background thread, zooms
//! recomputed by [`crate::basins::zoom`] with the full map as context, and a cursor whose cell
//! centre becomes the live panes' initial state.
//!
//! Nothing here blocks the UI: a computation runs on its own thread and [`BasinsView::poll`]
//! (called by the event loop every frame) picks the result up. `compute_basins` has no cancel
//! hook, so a computation nobody wants any more (the parameters changed, a newer zoom was asked
//! for) runs to completion and its result is dropped; a new one waits until it has finished,
//! so at most one computation uses the CPU at a time. Leaving the view keeps a computation of
//! the current parameters running, so coming back shows its map without starting over.
//!
//! The grid follows the pane: the map is drawn with half-blocks, one display pixel per column
//! and two per row, and the grid has [`oversample`] × that many cells along each axis (the
//! pixel shows the cell at its centre), within [`MAX_CELLS`].

use std::cell::Cell;
use std::sync::mpsc::{self, Receiver, TryRecvError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use ratatui::layout::Rect;

use crate::basins::{compute_basins, zoom, BasinMap, BasinSettings, Grid, Window};
use crate::error::Result;
use crate::integrate::{Rk4, Section};
use crate::model::{Model, Params};
use crate::preset::Preset;
use crate::tui::keys::Action;

/// Most cells of a map computed for the screen (node images dominate the time: about
/// 1 µs × steps per period per cell and core).
pub const MAX_CELLS: usize = 100_000;

/// Largest number of grid cells per display pixel along each axis.
pub const MAX_OVERSAMPLE: usize = 4;

/// RK4 steps per period of the node images (the refinement of the attractors uses the
/// preset's): docs/basins.md measured the same agreement with brute force at 50 as at 200.
pub const NODE_STEPS: usize = 50;

/// Name of the computing thread.
pub const BASINS_THREAD_NAME: &str = "pendulab-basins";

/// Screen size assumed before the first frame is drawn.
const DEFAULT_SCREEN: (u16, u16) = (120, 40);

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
        let (v0, v1) = crate::basins::default_v_range(&self.params);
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

/// Which map a computation produces.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    /// The full window: becomes the context of the zooms.
    Full,
    /// A sub-window recomputed on the full map.
    Zoom,
}

/// A computation asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Request {
    key: MapKey,
    kind: Kind,
    full: Window,
    window: Window,
    grid: Grid,
}

/// A computation running on its thread.
#[derive(Debug)]
struct Job {
    request: Request,
    started: Instant,
    rx: Receiver<Result<BasinMap>>,
    handle: JoinHandle<()>,
}

/// What a key in the view asks the App to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    Stay,
    /// Back to the dashboard.
    Leave,
    /// Start the live panes from this state (β, v), back on the dashboard.
    Start([f64; 2]),
}

/// What the view shows.
#[derive(Debug, Clone)]
pub enum Status<'a> {
    /// The map of the target window is on screen.
    Ready(&'a BasinMap),
    /// Computing the target window for this long.
    Computing(Duration),
    /// The computation failed.
    Failed(&'a str),
    /// Not opened yet.
    Idle,
}

/// The basin-map view's state (kept while the dashboard is shown, as a cache).
#[derive(Debug)]
pub struct BasinsView {
    key: Option<MapKey>,
    /// The full window of `key` and its map once computed (the zooms' context).
    full_window: Window,
    full: Option<Arc<BasinMap>>,
    /// The window and grid on screen (or being computed) and its map once computed.
    pub window: Window,
    pub grid: Grid,
    shown: Option<Arc<BasinMap>>,
    /// Cell (i along β, j along v, j = 0 at v_min) under the cursor, in `grid`.
    pub cursor: (usize, usize),
    job: Option<Job>,
    /// A request waiting for superseded computations to finish.
    queued: Option<Request>,
    /// Threads of superseded computations still running (their results are dropped).
    stale: Vec<JoinHandle<()>>,
    error: Option<String>,
    /// Time the current computation has run, as of the last [`BasinsView::poll`].
    elapsed: Duration,
    /// A one-line note for the view's status line (zoom refused, …).
    pub note: Option<String>,
    /// Size of the last frame drawn (for the grid of the next computation).
    screen: Cell<(u16, u16)>,
}

impl Default for BasinsView {
    fn default() -> Self {
        Self::new()
    }
}

impl BasinsView {
    pub fn new() -> Self {
        let window = Window::full_turn(-1.0, 1.0);
        let grid = Grid { n_beta: 2, n_v: 2 };
        BasinsView {
            key: None,
            full_window: window,
            full: None,
            window,
            grid,
            shown: None,
            cursor: (0, 0),
            job: None,
            queued: None,
            stale: Vec::new(),
            error: None,
            elapsed: Duration::ZERO,
            note: None,
            screen: Cell::new(DEFAULT_SCREEN),
        }
    }

    /// Remember the size of the frame being drawn.
    pub fn note_screen(&self, area: Rect) {
        self.screen.set((area.width, area.height));
    }

    /// The map pane (in characters) for the last frame's size.
    fn pane(&self) -> Rect {
        let (w, h) = self.screen.get();
        crate::tui::panes::basins::layout(Rect::new(0, 0, w, h)).map
    }

    /// What the view shows now.
    pub fn status(&self) -> Status<'_> {
        if let Some(e) = &self.error {
            return Status::Failed(e);
        }
        if let Some(m) = &self.shown {
            return Status::Ready(m);
        }
        if self.job.is_some() || self.queued.is_some() {
            return Status::Computing(self.elapsed);
        }
        Status::Idle
    }

    /// The full-window map of the current parameters, once computed.
    pub fn full_map(&self) -> Option<&BasinMap> {
        self.full.as_deref()
    }

    /// The full window of the current parameters.
    pub fn full_window(&self) -> Window {
        self.full_window
    }

    /// Is a computation running or waiting?
    pub fn is_computing(&self) -> bool {
        self.job.is_some() || self.queued.is_some()
    }

    /// Open the view on `params`: the cached map when it is of these parameters, otherwise
    /// a new computation of the full window.
    pub fn open(&mut self, preset: &Preset, params: Params) {
        let key = MapKey::new(preset, params);
        self.note = None;
        if self.key == Some(key) && (self.shown.is_some() || self.is_computing()) {
            return;
        }
        self.key = Some(key);
        self.full = None;
        self.full_window = key.full_window();
        let Some(grid) = self.screen_grid() else {
            self.discard();
            self.shown = None;
            self.error = Some("the window is too small for a basin map".into());
            return;
        };
        self.request(Kind::Full, self.full_window, grid);
        self.cursor = (grid.n_beta / 2, grid.n_v / 2);
    }

    /// A completed map of the full window of `params` (computed by the caller, e.g. a test),
    /// shown as if the view had computed it.
    pub fn show_map(&mut self, preset: &Preset, params: Params, map: BasinMap) {
        self.discard();
        self.queued = None;
        self.key = Some(MapKey::new(preset, params));
        self.full_window = map.window;
        self.window = map.window;
        self.grid = map.grid;
        self.cursor = (map.grid.n_beta / 2, map.grid.n_v / 2);
        let m = Arc::new(map);
        self.full = Some(m.clone());
        self.shown = Some(m);
        self.error = None;
    }

    fn screen_grid(&self) -> Option<Grid> {
        let p = self.pane();
        grid_for_pane(p.width, p.height)
    }

    /// Move the running computation to the stale list (its result will be dropped).
    fn discard(&mut self) {
        if let Some(job) = self.job.take() {
            self.stale.push(job.handle);
        }
    }

    /// Show `window` at `grid`: start its computation (after superseded ones have finished).
    fn request(&mut self, kind: Kind, window: Window, grid: Grid) {
        let Some(key) = self.key else { return };
        self.discard();
        self.shown = None;
        self.error = None;
        self.elapsed = Duration::ZERO;
        self.window = window;
        self.grid = grid;
        self.queued = Some(Request {
            key,
            kind,
            full: self.full_window,
            window,
            grid,
        });
        self.launch_queued();
    }

    /// Start the queued request if no superseded computation is still running.
    fn launch_queued(&mut self) {
        self.stale.retain(|h| !h.is_finished());
        if !self.stale.is_empty() || self.job.is_some() {
            return;
        }
        let Some(request) = self.queued.take() else {
            return;
        };
        let context = self.full.clone();
        let (tx, rx) = mpsc::channel();
        let spawned = std::thread::Builder::new()
            .name(BASINS_THREAD_NAME.into())
            .spawn(move || {
                let _ = tx.send(compute(&request, context.as_deref()));
            });
        match spawned {
            Ok(handle) => {
                self.job = Some(Job {
                    request,
                    started: Instant::now(),
                    rx,
                    handle,
                })
            }
            Err(e) => self.error = Some(format!("cannot start the basins thread: {e}")),
        }
    }

    /// Pick up a finished computation, start a queued one, update the elapsed time. True when
    /// the view changed (a redraw is due).
    pub fn poll(&mut self) -> bool {
        let mut changed = false;
        if self.queued.is_some() {
            self.launch_queued();
            changed |= self.job.is_some();
        }
        let Some(job) = &self.job else {
            return changed;
        };
        match job.rx.try_recv() {
            Ok(result) => {
                let job = self.job.take().expect("job present");
                self.stale.push(job.handle);
                match result {
                    Ok(map) => {
                        let map = Arc::new(map);
                        if job.request.kind == Kind::Full {
                            self.full = Some(map.clone());
                        }
                        self.shown = Some(map);
                    }
                    Err(e) => self.error = Some(e.to_string()),
                }
                self.stale.retain(|h| !h.is_finished());
                true
            }
            Err(TryRecvError::Empty) => {
                let before = self.elapsed.as_millis() / 100;
                self.elapsed = job.started.elapsed();
                changed || self.elapsed.as_millis() / 100 != before
            }
            Err(TryRecvError::Disconnected) => {
                let job = self.job.take().expect("job present");
                self.stale.push(job.handle);
                self.error = Some("the basins computation stopped unexpectedly".into());
                true
            }
        }
    }

    /// Wait for the running computation (tests and the measurement; the UI never calls this).
    pub fn wait(&mut self, timeout: Duration) -> bool {
        let start = Instant::now();
        while self.is_computing() && start.elapsed() < timeout {
            self.poll();
            std::thread::sleep(Duration::from_millis(5));
        }
        !self.is_computing()
    }

    /// Centre of the cursor's cell: the initial state Enter starts from.
    pub fn cursor_state(&self) -> [f64; 2] {
        crate::basins::cell_centre(&self.window, &self.grid, self.cursor.0, self.cursor.1)
    }

    /// Handle a key of the view.
    pub fn action(&mut self, action: Action) -> Outcome {
        self.note = None;
        match action {
            Action::ToggleBasins => Outcome::Leave,
            Action::BasinsStart => Outcome::Start(self.cursor_state()),
            Action::BasinsMove(dx, dy) => {
                self.move_cursor(dx as i64, dy as i64);
                Outcome::Stay
            }
            Action::BasinsZoomIn => {
                self.zoom_by(0.5);
                Outcome::Stay
            }
            Action::BasinsZoomOut => {
                self.zoom_by(2.0);
                Outcome::Stay
            }
            Action::BasinsZoomFull => {
                self.zoom_full();
                Outcome::Stay
            }
            _ => Outcome::Stay,
        }
    }

    /// Move the cursor by display pixels of the current pane.
    fn move_cursor(&mut self, dx: i64, dy: i64) {
        let pane = self.pane();
        let (w, h) = (pane.width.max(1) as usize, 2 * pane.height.max(1) as usize);
        let (i, j) = self.cursor;
        let px = pixel_of(i, self.grid.n_beta, w) as i64 + dx;
        let py = pixel_of(j, self.grid.n_v, h) as i64 + dy;
        let px = px.clamp(0, w as i64 - 1) as usize;
        let py = py.clamp(0, h as i64 - 1) as usize;
        self.cursor = (
            cell_of_pixel(px, w, self.grid.n_beta),
            cell_of_pixel(py, h, self.grid.n_v),
        );
    }

    /// Zoom by `factor` (0.5 in, 2 out) around the cursor (in) or the window's centre (out),
    /// kept inside the full window.
    fn zoom_by(&mut self, factor: f64) {
        if self.full.is_none() {
            self.note = Some(match self.status() {
                Status::Failed(_) => "no map to zoom into".into(),
                _ => "zoom once the full map is computed".into(),
            });
            return;
        }
        let full = self.full_window;
        let w = self.window;
        let centre = if factor < 1.0 {
            self.cursor_state()
        } else {
            [0.5 * (w.beta_min + w.beta_max), 0.5 * (w.v_min + w.v_max)]
        };
        let half_b =
            (0.5 * (w.beta_max - w.beta_min) * factor).min(0.5 * (full.beta_max - full.beta_min));
        let half_v = (0.5 * (w.v_max - w.v_min) * factor).min(0.5 * (full.v_max - full.v_min));
        if factor < 1.0 && half_b < 1e-9 * (full.beta_max - full.beta_min) {
            self.note = Some("zoomed in as far as it goes".into());
            return;
        }
        let (b0, b1) = fit(centre[0], half_b, full.beta_min, full.beta_max);
        let (v0, v1) = fit(centre[1], half_v, full.v_min, full.v_max);
        let target = Window {
            beta_min: b0,
            beta_max: b1,
            v_min: v0,
            v_max: v1,
        };
        let is_full = (b1 - b0) >= (full.beta_max - full.beta_min) * (1.0 - 1e-12)
            && (v1 - v0) >= (full.v_max - full.v_min) * (1.0 - 1e-12);
        if is_full {
            return self.zoom_full();
        }
        let point = self.cursor_state();
        let Some(grid) = self.screen_grid() else {
            self.note = Some("the window is too small for a basin map".into());
            return;
        };
        self.request(Kind::Zoom, target, grid);
        self.cursor = cell_containing(&target, &grid, point);
    }

    /// Back to the full window (its map is kept, so nothing is recomputed).
    fn zoom_full(&mut self) {
        let Some(full) = self.full.clone() else {
            self.note = Some("the full map is still being computed".into());
            return;
        };
        let point = self.cursor_state();
        self.discard();
        self.queued = None;
        self.error = None;
        self.window = full.window;
        self.grid = full.grid;
        self.cursor = cell_containing(&full.window, &full.grid, point);
        self.shown = Some(full);
    }
}

/// The interval of half-width `half` centred at `c` as far as it fits into [lo, hi].
fn fit(c: f64, half: f64, lo: f64, hi: f64) -> (f64, f64) {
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

/// Run one request (on the basins thread).
fn compute(r: &Request, context: Option<&BasinMap>) -> Result<BasinMap> {
    let rk = r.key.rk4()?;
    let s = settings(r.full, r.window, r.grid, r.key.steps_per_period);
    match (r.kind, context) {
        (Kind::Zoom, Some(ctx)) => {
            let mut map = zoom(&rk, r.key.section, ctx, r.window, r.grid, &s)?;
            align_labels(&mut map, ctx);
            Ok(map)
        }
        _ => compute_basins(&rk, r.key.section, &s),
    }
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
