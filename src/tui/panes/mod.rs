//! Drawing the dashboard: `impl Widget for &App` lays the panes out and each pane (one file
//! each) draws straight from the App's buffers — nothing is copied per frame beyond a few
//! labels. Nothing here knows about the terminal; the tests render into a `TestBackend`.

pub mod analysis;
pub mod axes;
pub mod basins;
pub mod bifurcation;
pub mod control;
pub mod dots;
pub mod help;
pub mod history;
pub mod lyapunov;
pub mod orbit;
pub mod params;
pub mod phase;
pub mod picker;
pub mod poincare;
pub mod spectrum;
pub mod status;

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::canvas::{Canvas, Context};
use ratatui::widgets::{Block, Borders, Clear, Paragraph, Widget, Wrap};
use ratatui::Frame;

use crate::tui::app::{App, Mode, RunState};
use crate::tui::glyphs;

/// Below this the dashboard shows "terminal too small".
pub const MIN_WIDTH: u16 = 48;
pub const MIN_HEIGHT: u16 = 16;

/// Draw the whole dashboard into the frame.
pub fn render(app: &App, frame: &mut Frame) {
    frame.render_widget(app, frame.area());
}

impl Widget for &App {
    fn render(self, area: Rect, buf: &mut Buffer) {
        self.basins.note_screen(area);
        if area.width < MIN_WIDTH || area.height < MIN_HEIGHT {
            too_small(area, buf);
        } else if self.mode == Mode::Basins {
            basins::render(self, area, buf);
        } else {
            dashboard(self, area, buf);
        }
        if self.options.ascii {
            glyphs::asciify(area, buf);
        }
    }
}

fn dashboard(app: &App, area: Rect, buf: &mut Buffer) {
    let [body, status_area] =
        Layout::vertical([Constraint::Min(0), Constraint::Length(2)]).areas(area);
    if app.mode == Mode::Bifurcation {
        bifurcation::render(app, body, buf);
        status::render(app, status_area, buf);
        return;
    }
    let side_width = if area.width >= 110 {
        34
    } else if area.width >= 76 {
        26
    } else {
        0
    };
    let plots = if side_width > 0 {
        let [plots, side] =
            Layout::horizontal([Constraint::Min(0), Constraint::Length(side_width)]).areas(body);
        params::render(app, side, buf);
        plots
    } else {
        let [line, plots] =
            Layout::vertical([Constraint::Length(1), Constraint::Min(0)]).areas(body);
        params::render_line(app, line, buf);
        plots
    };
    let grid = if app.show_history {
        let [grid, hist] =
            Layout::vertical([Constraint::Percentage(72), Constraint::Percentage(28)]).areas(plots);
        history::render(app, hist, buf);
        grid
    } else {
        plots
    };
    let [top, bottom] =
        Layout::vertical([Constraint::Ratio(1, 2), Constraint::Ratio(1, 2)]).areas(grid);
    let halves = Layout::horizontal([Constraint::Ratio(1, 2), Constraint::Ratio(1, 2)]);
    let [phase_area, section_area] = halves.areas(top);
    let [spectrum_area, lyapunov_area] = halves.areas(bottom);
    phase::render(app, phase_area, buf);
    poincare::render(app, section_area, buf);
    spectrum::render(app, spectrum_area, buf);
    lyapunov::render(app, lyapunov_area, buf);
    status::render(app, status_area, buf);
    analysis::render(app, plots, buf);
    match app.mode {
        Mode::Help { scroll } => help::render(scroll, area, buf),
        Mode::Picker { index } => picker::render(app, index, area, buf),
        _ => {}
    }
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
pub fn marker(app: &App) -> Marker {
    if app.options.ascii {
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

/// A plot pane: block with the longest title that fits, axes, and a canvas painted by
/// `paint`, then the run-state message if the run stopped.
#[allow(clippy::too_many_arguments)]
pub fn plot<F: Fn(&mut Context)>(
    app: &App,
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
        let graph = axes::axes(inner, buf, x_labels, y_labels);
        Canvas::default()
            .marker(marker(app))
            .x_bounds(x_bounds)
            .y_bounds(y_bounds)
            .paint(paint)
            .render(graph, buf);
    }
    run_state_overlay(app, area, buf);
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
    crate::tui::app::fmt_value(if x.abs() < 1e-12 { 0.0 } else { x })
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
pub fn run_state_overlay(app: &App, area: Rect, buf: &mut Buffer) {
    let text = match &app.run_state {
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
