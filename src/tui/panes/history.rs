//! Time history β(τ) (wrapped to (−π, π]) over the last ten section periods, toggled by `b`.

use std::f64::consts::PI;

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::widgets::canvas::Points;

use super::phase::beta_labels;
use super::plot;
use crate::tui::app::App;

/// Section periods shown.
pub const HISTORY_PERIODS: f64 = 10.0;

pub fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let (a, b) = app.history.as_slices();
    let period = app.section_period();
    let t1 = app.history.last().map_or(0.0, |p| p.0);
    let t0 = t1 - HISTORY_PERIODS * period;
    plot(
        app,
        area,
        buf,
        &[
            format!("Time history β(τ) · last {HISTORY_PERIODS} periods"),
            "β(τ)".into(),
        ],
        [t0, t1.max(t0 + 1e-9)],
        [-PI, PI],
        &[format!("τ = {t0:.1}"), format!("{t1:.1}")],
        &beta_labels(app.options.ascii),
        |ctx| {
            ctx.draw(&Points::new(a, Color::LightYellow));
            ctx.draw(&Points::new(b, Color::LightYellow));
        },
    );
}
