//! Poincaré map: the stroboscopic section points (docs/model.md §3) accumulated since the last
//! parameter change, β wrapped to (−π, π].

use std::f64::consts::PI;

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::widgets::canvas::Points;

use super::phase::beta_labels;
use super::{axis_label, max_abs_y, nice_ceil, plot, Look};
use crate::tui::live::RunState;
use crate::tui::traces::Traces;

/// The pane; `settling` is the transient left before points accumulate.
pub fn render(traces: &Traces, settling: usize, look: Look, area: Rect, buf: &mut Buffer) {
    let (a, b) = traces.section.as_slices();
    let vmax = nice_ceil(max_abs_y([a, b]).max(0.5));
    let n = traces.section.len();
    let titles = if settling > 0 && matches!(look.run_state, RunState::Running) {
        vec![
            format!("Poincaré map · settling, {settling} periods"),
            format!("Poincaré · settling {settling}"),
        ]
    } else {
        vec![
            format!("Poincaré map · {n} points"),
            format!("Poincaré · {n}"),
        ]
    };
    plot(
        look,
        area,
        buf,
        &titles,
        [-PI, PI],
        [-vmax, vmax],
        &beta_labels(look.ascii),
        &[axis_label(-vmax), "0".into(), axis_label(vmax)],
        |ctx| {
            ctx.draw(&Points::new(a, Color::Yellow));
            ctx.draw(&Points::new(b, Color::Yellow));
        },
    );
}
