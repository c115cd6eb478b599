//! The IHB orbit over the phase portrait (key `o`): the harmonic-balance samples as circles on
//! the RK4 trajectory's line, the paper's Figure 2 "○ IHB, — RK4" comparison. Yellow circles
//! for a stable orbit, red for an unstable one (which the trajectory does not follow); `o` with
//! `--ascii`. A failed computation shows its reason (the residual) in a box at the bottom.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::widgets::{Block, Borders, Clear, Paragraph, Widget, Wrap};

use super::dots::DotGrid;
use crate::tui::orbit::OrbitState;

/// Colour of the circles of a stable / unstable orbit.
const STABLE: Color = Color::LightYellow;
const UNSTABLE: Color = Color::LightRed;

/// Largest |v| of the orbit's samples (0 without one), so the axis shows the whole orbit.
pub fn max_abs_v(orbit: &OrbitState) -> f64 {
    orbit.overlay().map_or(0.0, |o| {
        o.samples
            .iter()
            .map(|s| s[1].abs())
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max)
    })
}

/// The title suffix: " · ○ IHB p2" while an orbit is shown.
pub fn legend(orbit: &OrbitState) -> Option<String> {
    orbit.overlay().map(|o| {
        format!(
            " · ○ IHB p{} {}",
            o.orbit.config.subharmonic,
            if o.stability.is_stable() {
                "stable"
            } else {
                "unstable"
            }
        )
    })
}

/// Write a circle into every cell of `graph` that holds a sample of the orbit (the same
/// mapping as the trajectory's `grid`, so the circles sit on its line).
pub fn draw_circles(
    orbit: &OrbitState,
    ascii: bool,
    grid: &DotGrid,
    graph: Rect,
    buf: &mut Buffer,
) {
    let Some(o) = orbit.overlay() else {
        return;
    };
    let glyph = if ascii { 'o' } else { '○' };
    let color = if o.stability.is_stable() {
        STABLE
    } else {
        UNSTABLE
    };
    for &[b, v] in &o.samples {
        let Some((cx, cy)) = grid.cell(b, v) else {
            continue;
        };
        let (x, y) = (graph.x + cx as u16, graph.y + cy as u16);
        if x < graph.right() && y < graph.bottom() {
            buf[(x, y)]
                .set_char(glyph)
                .set_style(Style::default().fg(color).add_modifier(Modifier::BOLD));
        }
    }
}

/// Why the orbit could not be computed, wrapped in a box at the bottom of the pane.
pub fn draw_failure(orbit: &OrbitState, area: Rect, buf: &mut Buffer) {
    let Some(message) = orbit.failure() else {
        return;
    };
    let q = orbit.order().unwrap_or(1);
    let text = format!("IHB period-{q} failed: {message} · o dismisses, O tries another q");
    let inner = area.inner(ratatui::layout::Margin::new(1, 1));
    if inner.width < 6 || inner.height < 3 {
        return;
    }
    let width = inner.width;
    // one spare line: word wrapping leaves the ends of lines short
    let lines = (text.chars().count() as u16).div_ceil(width.saturating_sub(2).max(1)) + 1;
    let height = (lines + 2).min(inner.height);
    let rect = Rect {
        x: inner.x,
        y: inner.bottom() - height,
        width,
        height,
    };
    Clear.render(rect, buf);
    Paragraph::new(text)
        .style(Style::default().fg(Color::LightRed))
        .wrap(Wrap { trim: true })
        .block(
            Block::default()
                .borders(Borders::ALL)
                .border_style(Style::default().fg(Color::Red)),
        )
        .render(rect, buf);
}
