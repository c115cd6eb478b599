//! Time history β(τ) (wrapped to (−π, π]) over the last ten section periods, toggled by `b`.

use std::f64::consts::PI;

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::widgets::canvas::Points;

use super::phase::beta_labels;
use super::{plot, Look};
use crate::tui::traces::Traces;

/// Section periods shown.
pub const HISTORY_PERIODS: f64 = 10.0;

/// The pane; `period` is the section period Ts.
pub fn render(traces: &Traces, period: f64, look: Look, area: Rect, buf: &mut Buffer) {
    let (a, b) = traces.history.as_slices();
    let t1 = traces.history.last().map_or(0.0, |p| p.0);
    let t0 = t1 - HISTORY_PERIODS * period;
    plot(
        look,
        area,
        buf,
        &[
            format!("Time history β(τ) · last {HISTORY_PERIODS} periods"),
            "β(τ)".into(),
        ],
        [t0, t1.max(t0 + 1e-9)],
        [-PI, PI],
        &[format!("τ = {t0:.1}"), format!("{t1:.1}")],
        &beta_labels(look.ascii),
        |ctx| {
            ctx.draw(&Points::new(a, Color::LightYellow));
            ctx.draw(&Points::new(b, Color::LightYellow));
        },
    );
}
