//! The full-screen basin map (`B`): the basin map of the current parameters computed by MICM
//! ([`crate::basins::compute_basins`], paper §8) as a basins [`Job`], zooms recomputed by
//! [`crate::basins::zoom`] with the full map as context, and a cursor whose cell centre becomes
//! the live panes' initial state.
//!
//! Nothing here blocks the UI: a computation runs on its own thread and its result arrives as
//! an event ([`BasinsView::finished`]). `compute_basins` has no cancel hook, so a computation
//! nobody wants any more (the parameters changed, a newer zoom was asked for) runs to completion
//! and its result is dropped; a new one waits until it has finished, so at most one computation
//! uses the CPU at a time. Leaving the view keeps a computation of the current parameters
//! running, so coming back shows its map without starting over.
//!
//! The grid follows the screen ([`BasinsView::set_screen`]): the map is drawn with half-blocks,
//! one display pixel per column and two per row, and the grid has
//! [`oversample`](crate::tui::basins_map::oversample) × that many cells along each axis (the
//! pixel shows the cell at its centre), within
//! [`MAX_CELLS`](crate::tui::basins_map::MAX_CELLS). Drawn by `basins_view/render.rs`.

pub mod render;

use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ratatui::crossterm::event::KeyCode;
use ratatui::layout::Rect;

use crate::basins::{compute_basins, zoom, BasinMap, Grid, Window};
use crate::model::Params;
use crate::preset::Preset;
use crate::tui::basins_map::{
    align_labels, cell_containing, cell_of_pixel, fit, grid_for_pane, layout, pixel_of, settings,
    MapKey,
};
use crate::tui::job::{Event, Job, JobError, JobId, JobKind, Output};
use crate::tui::keys::{bind, ch, hint, hint_keys, key, shift, KeyTable};

/// Screen size assumed until the dashboard is told its size.
const DEFAULT_SCREEN: (u16, u16) = (120, 40);

/// Keys of the basin view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BasinsAction {
    /// Back to the dashboard.
    Back,
    Quit,
    /// Move the cursor by (dβ, dv) display pixels.
    Move(i8, i8),
    /// Start the live panes from the cell under the cursor.
    Start,
    /// Zoom in ×2 around the cursor / out ×2 / back to the full window.
    ZoomIn,
    ZoomOut,
    ZoomFull,
    /// Export the map (figure, cells as CSV, preset) into a new folder.
    Export,
}

use BasinsAction as A;

pub const KEYS: KeyTable<BasinsAction> = KeyTable {
    title: "basins of attraction (B)",
    bindings: &[
        bind(
            &[key(KeyCode::Esc), ch('B')],
            "back to the dashboard",
            A::Back,
            hint_keys(0, "Esc", "back"),
        ),
        bind(&[ch('q')], "quit", A::Quit, hint(1, "quit")),
        bind(
            &[key(KeyCode::Left), ch('h')],
            "cursor left (smaller β)",
            A::Move(-1, 0),
            hint_keys(2, "←↑↓→", "cursor"),
        ),
        bind(
            &[key(KeyCode::Right), ch('l')],
            "cursor right (larger β)",
            A::Move(1, 0),
            None,
        ),
        bind(
            &[key(KeyCode::Up), ch('k')],
            "cursor up (larger v)",
            A::Move(0, 1),
            None,
        ),
        bind(
            &[key(KeyCode::Down), ch('j')],
            "cursor down (smaller v)",
            A::Move(0, -1),
            None,
        ),
        bind(
            &[shift(KeyCode::Left), ch('H')],
            "cursor 8 pixels left",
            A::Move(-8, 0),
            None,
        ),
        bind(
            &[shift(KeyCode::Right), ch('L')],
            "cursor 8 pixels right",
            A::Move(8, 0),
            None,
        ),
        bind(
            &[shift(KeyCode::Up), ch('K')],
            "cursor 8 pixels up",
            A::Move(0, 8),
            None,
        ),
        bind(
            &[shift(KeyCode::Down), ch('J')],
            "cursor 8 pixels down",
            A::Move(0, -8),
            None,
        ),
        bind(
            &[key(KeyCode::Enter)],
            "start the live panes from the cell under the cursor (parameters kept)",
            A::Start,
            hint(3, "start here"),
        ),
        bind(
            &[ch('+'), ch('=')],
            "zoom in ×2 around the cursor (recomputed at full resolution)",
            A::ZoomIn,
            hint_keys(4, "+-", "zoom"),
        ),
        bind(&[ch('-')], "zoom out ×2", A::ZoomOut, None),
        bind(
            &[ch('0')],
            "back to the full window",
            A::ZoomFull,
            hint(5, "full"),
        ),
        bind(
            &[ch('E')],
            "export the map: figure, CSV of the cells and the preset, to a folder",
            A::Export,
            hint(6, "export"),
        ),
    ],
};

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

/// The computation running.
#[derive(Debug)]
struct Running {
    request: Request,
    started: Instant,
    job: Job,
}

/// What a key in the view asks of the dashboard.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BasinsOutcome {
    Stay,
    /// Back to the dashboard.
    Leave,
    /// Start the live panes from this state (β, v), back on the dashboard.
    Start([f64; 2]),
    /// Export the map on screen.
    Export,
    Quit,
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
    window: Window,
    grid: Grid,
    shown: Option<Arc<BasinMap>>,
    /// Cell (i along β, j along v, j = 0 at v_min) under the cursor, in `grid`.
    cursor: (usize, usize),
    running: Option<Running>,
    /// A request waiting for superseded computations to finish.
    queued: Option<Request>,
    /// Superseded computations still running (their results are dropped).
    stale: Vec<Job>,
    error: Option<String>,
    /// Time the current computation has run, as of the last [`BasinsView::tick`].
    elapsed: Duration,
    /// A one-line note for the view's status line (zoom refused, …).
    note: Option<String>,
    /// Size of the screen (for the grid of the next computation and the cursor's pixels).
    screen: (u16, u16),
}

impl Default for BasinsView {
    fn default() -> Self {
        let window = Window::full_turn(-1.0, 1.0);
        BasinsView {
            key: None,
            full_window: window,
            full: None,
            window,
            grid: Grid { n_beta: 2, n_v: 2 },
            shown: None,
            cursor: (0, 0),
            running: None,
            queued: None,
            stale: Vec::new(),
            error: None,
            elapsed: Duration::ZERO,
            note: None,
            screen: DEFAULT_SCREEN,
        }
    }
}

impl BasinsView {
    /// The screen is `width` × `height` characters.
    pub fn set_screen(&mut self, width: u16, height: u16) {
        self.screen = (width, height);
    }

    /// The map pane (in characters) for the screen's size.
    fn pane(&self) -> Rect {
        let (w, h) = self.screen;
        layout(Rect::new(0, 0, w, h)).map
    }

    /// What the view shows now.
    pub fn status(&self) -> Status<'_> {
        if let Some(e) = &self.error {
            return Status::Failed(e);
        }
        if let Some(m) = &self.shown {
            return Status::Ready(m);
        }
        if self.is_computing() {
            return Status::Computing(self.elapsed);
        }
        Status::Idle
    }

    /// The map on screen, once computed.
    pub fn shown_map(&self) -> Option<&Arc<BasinMap>> {
        self.shown.as_ref()
    }

    /// The full-window map of the current parameters, once computed.
    pub fn full_map(&self) -> Option<&BasinMap> {
        self.full.as_deref()
    }

    /// The full window of the current parameters.
    pub fn full_window(&self) -> Window {
        self.full_window
    }

    /// The window on screen (or being computed).
    pub fn window(&self) -> Window {
        self.window
    }

    /// The grid of the window on screen.
    pub fn grid(&self) -> Grid {
        self.grid
    }

    /// Cell (i along β, j along v) under the cursor.
    pub fn cursor(&self) -> (usize, usize) {
        self.cursor
    }

    /// Put the cursor on cell (i, j) of the grid (clamped to it).
    pub fn set_cursor(&mut self, (i, j): (usize, usize)) {
        self.cursor = (
            i.min(self.grid.n_beta.saturating_sub(1)),
            j.min(self.grid.n_v.saturating_sub(1)),
        );
    }

    /// The note of the status line (a zoom refused, …).
    pub fn note(&self) -> Option<&str> {
        self.note.as_deref()
    }

    /// Is a computation running or waiting?
    pub fn is_computing(&self) -> bool {
        self.running.is_some() || self.queued.is_some()
    }

    /// Open the view on `params`: the cached map when it is of these parameters, otherwise
    /// a new computation of the full window.
    pub fn open(&mut self, preset: &Preset, params: Params, events: &Sender<Event>) {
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
        self.request(Kind::Full, self.full_window, grid, events);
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
        if let Some(r) = self.running.take() {
            self.stale.push(r.job);
        }
    }

    /// Show `window` at `grid`: start its computation (after superseded ones have finished).
    fn request(&mut self, kind: Kind, window: Window, grid: Grid, events: &Sender<Event>) {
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
        self.launch_queued(events);
    }

    /// Start the queued request if no superseded computation is still running.
    fn launch_queued(&mut self, events: &Sender<Event>) {
        if !self.stale.is_empty() || self.running.is_some() {
            return;
        }
        let Some(request) = self.queued.take() else {
            return;
        };
        let context = self.full.clone();
        let spawned = Job::spawn(JobKind::Basins, events, move |_| {
            compute(&request, context.as_deref())
                .map(|m| Output::Basins(Box::new(m)))
                .map_err(|e| e.to_string())
        });
        match spawned {
            Ok(job) => {
                self.running = Some(Running {
                    request,
                    started: Instant::now(),
                    job,
                })
            }
            Err(e) => self.error = Some(format!("cannot start the basins thread: {e}")),
        }
    }

    /// Take in the end of basins job `id`: the map (or why there is none) of the computation
    /// running, or a superseded one finished (which lets the queued request start). True when
    /// the view changed.
    pub fn finished(
        &mut self,
        id: JobId,
        result: Result<Output, JobError>,
        events: &Sender<Event>,
    ) -> bool {
        let before = self.stale.len();
        self.stale.retain(|j| j.id() != id);
        if self.stale.len() != before {
            self.launch_queued(events);
            return self.running.is_some();
        }
        let Some(running) = self.running.take_if(|r| r.job.id() == id) else {
            return false;
        };
        match result {
            Ok(Output::Basins(map)) => {
                let map: Arc<BasinMap> = Arc::from(map);
                if running.request.kind == Kind::Full {
                    self.full = Some(map.clone());
                }
                self.shown = Some(map);
            }
            Ok(_) => self.error = Some("the basins computation stopped without a map".into()),
            Err(JobError::Failed(e)) => self.error = Some(e),
            Err(JobError::Panicked(m)) => {
                self.error = Some(format!("the basins computation panicked: {m}"))
            }
        }
        true
    }

    /// Update the time the computation has run; true when the shown tenth of a second changed.
    pub fn tick(&mut self) -> bool {
        let Some(running) = &self.running else {
            return false;
        };
        let before = self.elapsed.as_millis() / 100;
        self.elapsed = running.started.elapsed();
        self.elapsed.as_millis() / 100 != before
    }

    /// Centre of the cursor's cell: the initial state Enter starts from.
    pub fn cursor_state(&self) -> [f64; 2] {
        crate::basins::cell_centre(&self.window, &self.grid, self.cursor.0, self.cursor.1)
    }

    /// Handle a key of the view.
    pub fn action(&mut self, action: BasinsAction, events: &Sender<Event>) -> BasinsOutcome {
        self.note = None;
        match action {
            A::Back => return BasinsOutcome::Leave,
            A::Quit => return BasinsOutcome::Quit,
            A::Start => return BasinsOutcome::Start(self.cursor_state()),
            A::Export => return BasinsOutcome::Export,
            A::Move(dx, dy) => self.move_cursor(dx as i64, dy as i64),
            A::ZoomIn => self.zoom_by(0.5, events),
            A::ZoomOut => self.zoom_by(2.0, events),
            A::ZoomFull => self.zoom_full(),
        }
        BasinsOutcome::Stay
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
    fn zoom_by(&mut self, factor: f64, events: &Sender<Event>) {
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
        self.request(Kind::Zoom, target, grid, events);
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

/// Run one request (on the basins thread).
fn compute(r: &Request, context: Option<&BasinMap>) -> crate::error::Result<BasinMap> {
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
