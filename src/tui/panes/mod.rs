//! Drawing helpers the views share (pane blocks, titles that fit, plot axes, the run-state
//! message, centring) and the dashboard's plot panes, one file each. The panes draw straight
//! from the buffers they are given — nothing is copied per frame beyond a few labels — and
//! nothing here knows about the terminal; the tests render into a `TestBackend`.

pub mod axes;
pub mod dots;
pub mod history;
pub mod lyapunov;
pub mod multi;
pub mod orbit;
pub mod phase;
pub mod poincare;
pub mod spectrum;
pub mod status;
pub mod zoom;

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::canvas::{Canvas, Context};
use ratatui::widgets::{Block, Borders, Clear, Paragraph, Widget, Wrap};

use crate::tui::editor::fmt_value;
use crate::tui::live::RunState;

/// Below this the dashboard shows "terminal too small".
pub const MIN_WIDTH: u16 = 48;
pub const MIN_HEIGHT: u16 = 16;

/// What every plot pane needs besides its data: the glyph set and whether the run stopped.
#[derive(Debug, Clone, Copy)]
pub struct Look<'a> {
    /// Non-braille markers and ASCII-only glyphs.
    pub ascii: bool,
    pub run_state: &'a RunState,
    /// The axes zoom of a pane shown full screen (the identity on the dashboard).
    pub zoom: zoom::Zoom,
}

/// "terminal too small (need W×H)", centred, at any size down to 1×1.
pub fn too_small(area: Rect, buf: &mut Buffer) {
    if area.is_empty() {
        return;
    }
    let text = format!(
        "terminal too small: {}×{} (need {MIN_WIDTH}×{MIN_HEIGHT})",
        area.width, area.height
    );
    let lines = (text.chars().count() as u16)
        .div_ceil(area.width.max(1))
        .max(1);
    let y = area.y + area.height.saturating_sub(lines) / 2;
    let rect = Rect {
        x: area.x,
        y,
        width: area.width,
        height: lines.min(area.bottom() - y),
    };
    Paragraph::new(text)
        .style(Style::default().fg(Color::Yellow))
        .centered()
        .wrap(Wrap { trim: true })
        .render(rect, buf);
}

/// The bordered block of a plot pane.
pub fn pane_block(title: String) -> Block<'static> {
    Block::default()
        .borders(Borders::ALL)
        .border_style(Style::default().fg(Color::DarkGray))
        .title(Line::styled(
            title,
            Style::default()
                .fg(Color::White)
                .add_modifier(Modifier::BOLD),
        ))
}

/// Braille dots, or `*` with `--ascii`.
pub fn marker(ascii: bool) -> Marker {
    if ascii {
        Marker::Custom('*')
    } else {
        Marker::Braille
    }
}

/// The first of `candidates` (longest first) that fits in `width` columns (else the last).
pub fn fit_title(candidates: &[String], width: u16) -> String {
    candidates
        .iter()
        .find(|t| t.chars().count() <= width as usize)
        .or(candidates.last())
        .cloned()
        .unwrap_or_default()
}

/// Title candidates of a pane that shows the single run, which is held while the
/// many-trajectories mode integrates the lanes: each candidate says so ("held while many
/// trajectories run", then "held"), the bare candidates last, longest first within each group.
pub fn held_titles(titles: Vec<String>, multi: bool) -> Vec<String> {
    if !multi {
        return titles;
    }
    let long = titles
        .iter()
        .map(|t| format!("held while many trajectories run · {t}"));
    let short = titles.iter().map(|t| format!("held · {t}"));
    long.chain(short).chain(titles.iter().cloned()).collect()
}

/// A plot pane: block with the longest title that fits, axes, and a canvas painted by
/// `paint`, then the run-state message if the run stopped.
#[allow(clippy::too_many_arguments)]
pub fn plot<F: Fn(&mut Context)>(
    look: Look,
    area: Rect,
    buf: &mut Buffer,
    titles: &[String],
    x_bounds: [f64; 2],
    y_bounds: [f64; 2],
    x_labels: &[String],
    y_labels: &[String],
    paint: F,
) {
    let block = pane_block(fit_title(titles, area.width.saturating_sub(2)));
    let inner = block.inner(area);
    block.render(area, buf);
    if !inner.is_empty() {
        let (x_bounds, y_bounds) = look.zoom.apply(x_bounds, y_bounds);
        let (xl, yl);
        let (x_labels, y_labels) = if look.zoom.is_identity() {
            (x_labels, y_labels)
        } else {
            xl = zoom::Zoom::labels(x_bounds);
            yl = zoom::Zoom::labels(y_bounds);
            (&xl[..], &yl[..])
        };
        let graph = axes::axes(inner, buf, x_labels, y_labels);
        Canvas::default()
            .marker(marker(look.ascii))
            .x_bounds(x_bounds)
            .y_bounds(y_bounds)
            .paint(paint)
            .render(graph, buf);
    }
    run_state_overlay(look.run_state, area, buf);
}

/// Where a plot pane draws its data: the graph area inside the pane's border and axes, and the
/// data ranges it spans. Drawing and reading a mouse click back as data both use it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotFrame {
    pub graph: Rect,
    pub x: [f64; 2],
    pub y: [f64; 2],
}

impl PlotFrame {
    /// The frame of a pane drawn over `area` (border, then [`axes::axes`] with `y_labels`).
    pub fn of(area: Rect, x: [f64; 2], y: [f64; 2], y_labels: &[String]) -> Self {
        let inner = Block::default().borders(Borders::ALL).inner(area);
        PlotFrame {
            graph: axes::graph_area(inner, y_labels),
            x,
            y,
        }
    }

    /// The data point at the centre of the screen cell (`col`, `row`); None outside the graph.
    pub fn at(&self, col: u16, row: u16) -> Option<[f64; 2]> {
        let g = self.graph;
        if g.is_empty() || col < g.x || col >= g.right() || row < g.y || row >= g.bottom() {
            return None;
        }
        let fx = (f64::from(col - g.x) + 0.5) / f64::from(g.width);
        let fy = (f64::from(row - g.y) + 0.5) / f64::from(g.height);
        Some([
            self.x[0] + fx * (self.x[1] - self.x[0]),
            self.y[1] - fy * (self.y[1] - self.y[0]),
        ])
    }
}

/// Labels of an axis symmetric about 0: −m, 0, m.
pub fn symmetric_labels(m: f64) -> [String; 3] {
    [axis_label(-m), "0".into(), axis_label(m)]
}

/// The smallest of 1, 2, 2.5, 5 × 10^k that is ≥ x (x > 0), for stable axis ranges.
pub fn nice_ceil(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    for m in [1.0, 2.0, 2.5, 5.0, 10.0] {
        if m * p >= x * (1.0 - 1e-12) {
            return m * p;
        }
    }
    10.0 * p
}

/// Axis label of a number: short, no float noise.
pub fn axis_label(x: f64) -> String {
    fmt_value(if x.abs() < 1e-12 { 0.0 } else { x })
}

/// Largest |v| of points, for a symmetric axis.
pub fn max_abs_y<'a>(parts: impl IntoIterator<Item = &'a [(f64, f64)]>) -> f64 {
    parts
        .into_iter()
        .flat_map(|p| p.iter())
        .map(|p| p.1.abs())
        .fold(0.0, f64::max)
}

/// If the run diverged or the worker died, say so over the pane (inside its border).
pub fn run_state_overlay(run_state: &RunState, area: Rect, buf: &mut Buffer) {
    let text = match run_state {
        RunState::Diverged(crate::error::Error::Divergence { tau, .. }) => format!(
            "diverged at τ = {tau:.2}: integration stopped. Press r to reset or change a parameter"
        ),
        RunState::Diverged(e) => format!("integration stopped: {e}"),
        RunState::Panicked(m) => format!("the integrator thread panicked: {m}"),
        _ => return,
    };
    let inner = area.inner(ratatui::layout::Margin::new(1, 1));
    if inner.width < 4 || inner.height < 1 {
        return;
    }
    let width = inner.width.min(text.chars().count() as u16 + 2).max(4);
    let lines = (text.chars().count() as u16).div_ceil(width.saturating_sub(2).max(1));
    let height = (lines + 2).min(inner.height);
    let rect = Rect {
        x: inner.x + (inner.width - width) / 2,
        y: inner.y + (inner.height - height) / 2,
        width,
        height,
    };
    Clear.render(rect, buf);
    Paragraph::new(text)
        .style(
            Style::default()
                .fg(Color::LightRed)
                .add_modifier(Modifier::BOLD),
        )
        .wrap(Wrap { trim: true })
        .block(
            Block::default()
                .borders(Borders::ALL)
                .border_style(Style::default().fg(Color::Red)),
        )
        .render(rect, buf);
}

/// "+0.2170±0.0040" with `d` decimals.
pub fn pm(value: f64, error: f64, d: usize) -> String {
    if error.is_finite() {
        format!("{value:+.d$}±{error:.d$}")
    } else {
        format!("{value:+.d$}")
    }
}

/// A rectangle of `width`×`height` centred in `area` (clamped to it).
pub fn centered(area: Rect, width: u16, height: u16) -> Rect {
    let w = width.min(area.width);
    let h = height.min(area.height);
    Rect {
        x: area.x + (area.width - w) / 2,
        y: area.y + (area.height - h) / 2,
        width: w,
        height: h,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_ceil_rounds_up_to_nice_numbers() {
        assert_eq!(nice_ceil(0.7), 1.0);
        assert_eq!(nice_ceil(1.0), 1.0);
        assert_eq!(nice_ceil(2.2), 2.5);
        assert_eq!(nice_ceil(3.1), 5.0);
        assert_eq!(nice_ceil(6.0), 10.0);
        assert_eq!(nice_ceil(0.031), 0.05);
        assert_eq!(nice_ceil(f64::NAN), 1.0);
    }
}
