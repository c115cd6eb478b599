//! Poincaré map: the stroboscopic section points (docs/model.md §3) accumulated since the last
//! parameter change, β wrapped to (−π, π].

use std::f64::consts::PI;

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::widgets::canvas::Points;

use super::phase::beta_labels;
use super::{axis_label, max_abs_y, nice_ceil, plot};
use crate::tui::app::{App, RunState};

pub fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let (a, b) = app.section.as_slices();
    let vmax = nice_ceil(max_abs_y([a, b]).max(0.5));
    let n = app.section.len();
    let titles = if app.settling > 0 && matches!(app.run_state, RunState::Running) {
        vec![
            format!("Poincaré map · settling, {} periods", app.settling),
            format!("Poincaré · settling {}", app.settling),
        ]
    } else {
        vec![
            format!("Poincaré map · {n} points"),
            format!("Poincaré · {n}"),
        ]
    };
    plot(
        app,
        area,
        buf,
        &titles,
        [-PI, PI],
        [-vmax, vmax],
        &beta_labels(app.options.ascii),
        &[axis_label(-vmax), "0".into(), axis_label(vmax)],
        |ctx| {
            ctx.draw(&Points::new(a, Color::Yellow));
            ctx.draw(&Points::new(b, Color::Yellow));
        },
    );
}
