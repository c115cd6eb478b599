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
    let period = traces
        .attractor
        .as_ref()
        .and_then(|a| a.period())
        .filter(|q| settling == 0 && n >= *q);
    let titles = if settling > 0 && matches!(look.run_state, RunState::Running) {
        vec![
            format!("Poincaré map · settling, {settling} periods"),
            format!("Poincaré · settling {settling}"),
        ]
    } else if let Some(q) = period {
        vec![
            format!("Poincaré map · period-{q}: {q} points marked · {n} points"),
            format!("Poincaré · period-{q}: {q} marked · {n}"),
            format!("Poincaré · {q} marked"),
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
    if let Some(q) = period {
        mark_periodic_points(traces, q, vmax, look, area, buf);
    }
}

/// A small cross of cells round each of the `q` newest points of a period-q section, so the
/// orbit's points stand out from the transient's and are counted at a glance.
fn mark_periodic_points(
    traces: &Traces,
    q: usize,
    vmax: f64,
    look: Look,
    area: Rect,
    buf: &mut Buffer,
) {
    let (xb, yb) = look.zoom.apply([-PI, PI], [-vmax, vmax]);
    let labels = if look.zoom.is_identity() {
        symmetric_labels(vmax).to_vec()
    } else {
        Zoom::labels(yb)
    };
    let g = PlotFrame::of(area, xb, yb, &labels).graph;
    if g.width < 3 || g.height < 3 {
        return;
    }
    let style = ratatui::style::Style::default().fg(Color::LightRed);
    for &(b, v) in traces.section.iter().rev().take(q) {
        let fx = (b - xb[0]) / (xb[1] - xb[0]);
        let fy = (yb[1] - v) / (yb[1] - yb[0]);
        if !((0.0..1.0).contains(&fx) && (0.0..1.0).contains(&fy)) {
            continue;
        }
        let cx = g.x + (fx * f64::from(g.width)) as u16;
        let cy = g.y + (fy * f64::from(g.height)) as u16;
        for (dx, dy, c) in [(-1, 0, '─'), (1, 0, '─'), (0, -1, '│'), (0, 1, '│')] {
            let (x, y) = (i32::from(cx) + dx, i32::from(cy) + dy);
            if x >= i32::from(g.x)
                && x < i32::from(g.right())
                && y >= i32::from(g.y)
                && y < i32::from(g.bottom())
            {
                buf[(x as u16, y as u16)].set_char(c).set_style(style);
            }
        }
    }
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
