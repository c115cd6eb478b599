//! Poincaré map: the stroboscopic section points (docs/model.md §3) accumulated since the last
//! parameter change, β wrapped to (−π, π].

use std::f64::consts::PI;

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::widgets::canvas::Points;

use ratatui::widgets::Widget;

use super::axes::axes;
use super::multi;
use super::phase::beta_labels;
use super::zoom::Zoom;
use super::{
    fit_title, max_abs_y, nice_ceil, pane_block, plot, run_state_overlay, symmetric_labels, Look,
    PlotFrame,
};
use crate::tui::live::RunState;
use crate::tui::traces::Traces;

/// The pane; `settling` is the transient left before points accumulate.
/// The v range of the section: ± the largest |v| of its points, rounded up.
fn v_max(traces: &Traces) -> f64 {
    if traces.multi.on {
        return nice_ceil(traces.multi.max_abs_v().max(0.5));
    }
    let (a, b) = traces.section.as_slices();
    nice_ceil(max_abs_y([a, b]).max(0.5))
}

/// Where the pane drawn over `area` puts (β, v): a click there reads back as a state.
pub fn plot_frame(traces: &Traces, area: Rect) -> PlotFrame {
    let vmax = v_max(traces);
    PlotFrame::of(area, [-PI, PI], [-vmax, vmax], &symmetric_labels(vmax))
}

pub fn render(traces: &Traces, settling: usize, look: Look, area: Rect, buf: &mut Buffer) {
    if traces.multi.on {
        return render_multi(traces, look, area, buf);
    }
    let (a, b) = traces.section.as_slices();
    let vmax = v_max(traces);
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
        &symmetric_labels(vmax),
        |ctx| {
            ctx.draw(&Points::new(a, Color::Yellow));
            ctx.draw(&Points::new(b, Color::Yellow));
        },
    );
}

/// The pane in the many-trajectories mode: each trajectory's points in its mark, the legend.
fn render_multi(traces: &Traces, look: Look, area: Rect, buf: &mut Buffer) {
    let vmax = v_max(traces);
    let m = &traces.multi;
    let n: usize = m.lanes.iter().map(|l| l.section.len()).sum();
    let k = m.lanes.len();
    let titles = [
        format!("Poincaré map · {k} trajectories · {n} points"),
        format!("Poincaré · {k} · {n}"),
        "Poincaré".to_string(),
    ];
    let block = pane_block(fit_title(&titles, area.width.saturating_sub(2)));
    let inner = block.inner(area);
    block.render(area, buf);
    if !inner.is_empty() {
        let (xb, yb) = look.zoom.apply([-PI, PI], [-vmax, vmax]);
        let graph = if look.zoom.is_identity() {
            axes(
                inner,
                buf,
                &beta_labels(look.ascii),
                &symmetric_labels(vmax),
            )
        } else {
            axes(inner, buf, &Zoom::labels(xb), &Zoom::labels(yb))
        };
        multi::draw_section(m, graph, [xb, yb], buf);
        multi::draw_legend(m, graph, buf);
    }
    run_state_overlay(look.run_state, area, buf);
}
