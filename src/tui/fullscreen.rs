//! One dashboard pane alone on the whole screen (`F1` phase portrait, `F2` Poincaré map, `F3`
//! spectrum, `F4` exponents), at the terminal's full braille resolution, with its own axes
//! zoom: `+`/`-` about the centre, the arrows pan, `0` resets, the mouse wheel zooms about the
//! pointer, `Esc` goes back. The pane is drawn by the same function as on the dashboard, with
//! the [`Zoom`] applied to the ranges it picks.

use ratatui::crossterm::event::KeyCode;
use ratatui::layout::Rect;

use crate::tui::keys::{bind, ch, hint, hint_keys, key, KeyTable};
use crate::tui::panes::zoom::{Zoom, STEP};
use crate::tui::panes::PlotFrame;

/// The panes that go full screen, in the order of their keys F1–F4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FullPane {
    #[default]
    Phase,
    Section,
    Spectrum,
    Lyapunov,
}

impl FullPane {
    /// The pane of key F`n` (1–4).
    pub fn of_key(n: u8) -> Option<Self> {
        match n {
            1 => Some(FullPane::Phase),
            2 => Some(FullPane::Section),
            3 => Some(FullPane::Spectrum),
            4 => Some(FullPane::Lyapunov),
            _ => None,
        }
    }
}

/// What a key does in the full-screen pane.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FullscreenAction {
    Leave,
    Quit,
    ZoomIn,
    ZoomOut,
    PanLeft,
    PanRight,
    PanUp,
    PanDown,
    Reset,
    Help,
}

use FullscreenAction as A;

/// Every key of the full-screen pane.
pub const KEYS: KeyTable<FullscreenAction> = KeyTable {
    title: "full-screen pane (F1-F4 on the dashboard)",
    bindings: &[
        bind(
            &[key(KeyCode::Esc)],
            "back to the dashboard",
            A::Leave,
            hint(0, "back"),
        ),
        bind(&[ch('q')], "quit", A::Quit, hint(1, "quit")),
        bind(
            &[ch('+'), ch('=')],
            "zoom in ×1.5 about the centre (the mouse wheel: about the pointer)",
            A::ZoomIn,
            hint_keys(2, "+-", "zoom"),
        ),
        bind(&[ch('-')], "zoom out ×1.5", A::ZoomOut, None),
        bind(
            &[key(KeyCode::Left), ch('h')],
            "pan left",
            A::PanLeft,
            hint_keys(3, "←→↑↓", "pan"),
        ),
        bind(
            &[key(KeyCode::Right), ch('l')],
            "pan right",
            A::PanRight,
            None,
        ),
        bind(&[key(KeyCode::Up), ch('k')], "pan up", A::PanUp, None),
        bind(&[key(KeyCode::Down), ch('j')], "pan down", A::PanDown, None),
        bind(
            &[ch('0')],
            "reset the zoom: the pane's own ranges",
            A::Reset,
            hint(4, "reset zoom"),
        ),
        bind(&[ch('?')], "show the help", A::Help, hint(5, "help")),
    ],
};

/// What the App does after a key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FullscreenOutcome {
    Stay,
    Leave,
    Quit,
    Help,
}

/// The pane shown and its zoom (kept per pane while the dashboard runs).
#[derive(Debug, Clone, Default)]
pub struct Fullscreen {
    pane: FullPane,
    zooms: [Zoom; 4],
}

impl Fullscreen {
    pub fn pane(&self) -> FullPane {
        self.pane
    }

    /// The zoom of the pane shown.
    pub fn zoom(&self) -> Zoom {
        self.zooms[self.pane as usize]
    }

    fn zoom_mut(&mut self) -> &mut Zoom {
        &mut self.zooms[self.pane as usize]
    }

    /// Show `pane` (with the zoom it had).
    pub fn open(&mut self, pane: FullPane) {
        self.pane = pane;
    }

    pub fn action(&mut self, a: FullscreenAction) -> FullscreenOutcome {
        let z = self.zoom_mut();
        match a {
            A::Leave => return FullscreenOutcome::Leave,
            A::Quit => return FullscreenOutcome::Quit,
            A::Help => return FullscreenOutcome::Help,
            A::ZoomIn => z.zoom(STEP),
            A::ZoomOut => z.zoom(1.0 / STEP),
            A::PanLeft => z.pan([-1.0, 0.0]),
            A::PanRight => z.pan([1.0, 0.0]),
            A::PanUp => z.pan([0.0, 1.0]),
            A::PanDown => z.pan([0.0, -1.0]),
            A::Reset => *z = Zoom::default(),
        }
        FullscreenOutcome::Stay
    }

    /// A wheel notch (`zoom_in` up) over the cell (`col`, `row`) of the pane drawn over
    /// `area`: zoom about the point under the pointer (about the centre off the graph).
    pub fn wheel(&mut self, zoom_in: bool, col: u16, row: u16, area: Rect) {
        // the graph of the full-screen pane: border, axis labels of up to 6 columns
        let graph = PlotFrame::of(area, [0.0, 1.0], [0.0, 1.0], &["-0.000".to_string()]).graph;
        let at = if graph.is_empty()
            || col < graph.x
            || col >= graph.right()
            || row < graph.y
            || row >= graph.bottom()
        {
            [0.5, 0.5]
        } else {
            [
                (f64::from(col - graph.x) + 0.5) / f64::from(graph.width),
                1.0 - (f64::from(row - graph.y) + 0.5) / f64::from(graph.height),
            ]
        };
        let by = if zoom_in { STEP } else { 1.0 / STEP };
        self.zoom_mut().zoom_about(by, at);
    }
}
