//! Phase portrait: (β wrapped to (−π, π], v) of the recent trajectory as a polyline, drawn from
//! the trace buffers' ring in four age bands, the newest brightest. The line breaks where β wraps
//! and where samples are missing (at unlimited speed only some periods are recorded). Where the
//! line fills whole cells (chaotic motion) the glyph's weight shows how often the trajectory
//! passed there (`DotGrid::render_density`), so a strange attractor is not a solid block.

use std::f64::consts::PI;

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::widgets::Widget;

use super::axes::axes;
use super::dots::DotGrid;
use super::zoom::Zoom;
use super::{
    fit_title, max_abs_y, nice_ceil, pane_block, run_state_overlay, symmetric_labels, Look,
    PlotFrame,
};
use super::{multi, orbit};
use crate::tui::orbit::OrbitState;
use crate::tui::traces::Traces;

/// Colours of the age bands, oldest first.
const BANDS: [Color; 4] = [Color::DarkGray, Color::Gray, Color::White, Color::LightCyan];

/// β axis labels.
pub fn beta_labels(ascii: bool) -> Vec<String> {
    let l: [&str; 3] = if ascii {
        ["-pi", "0", "pi"]
    } else {
        ["−π", "0", "π"]
    };
    l.iter().map(|s| s.to_string()).collect()
}

/// Draw the trajectory samples: consecutive ones joined unless β wrapped or time jumped by more
/// than `max_dt`; band k of four (by age) in colour k.
fn draw_trajectory(traces: &Traces, grid: &mut DotGrid, max_dt: f64) {
    let n = traces.phase.len();
    let pts = traces.phase.iter();
    let taus = traces.phase_tau.iter();
    let mut prev: Option<(f64, f64, (usize, usize))> = None;
    let (mut band, mut next_band) = (0u8, n / 4);
    for (i, (&(b, v), &t)) in pts.zip(taus).enumerate() {
        if i >= next_band && band < 3 {
            band += 1;
            next_band = n * (band as usize + 1) / 4;
        }
        let Some(g) = grid.dot(b, v) else {
            prev = None;
            continue;
        };
        match prev {
            Some((pb, pt, pg)) if (b - pb).abs() < PI && t - pt <= max_dt => grid.line(pg, g, band),
            _ => grid.paint(g, band),
        }
        prev = Some((b, t, g));
    }
}

/// The v range of the portrait: ± the largest |v| of the samples and the orbit, rounded up.
fn v_max(traces: &Traces, orbit: &OrbitState) -> f64 {
    if traces.multi.on {
        return nice_ceil(traces.multi.max_abs_v().max(0.5));
    }
    let (a, b) = traces.phase.as_slices();
    nice_ceil(max_abs_y([a, b]).max(orbit::max_abs_v(orbit)).max(0.5))
}

/// Where the pane drawn over `area` puts (β, v): a click there reads back as a state.
pub fn plot_frame(traces: &Traces, orbit: &OrbitState, area: Rect) -> PlotFrame {
    let vmax = v_max(traces, orbit);
    PlotFrame::of(area, [-PI, PI], [-vmax, vmax], &symmetric_labels(vmax))
}

/// The pane, with the IHB `orbit` drawn over the trajectory.
pub fn render(traces: &Traces, orbit: &OrbitState, look: Look, area: Rect, buf: &mut Buffer) {
    let n = traces.phase.len();
    let vmax = v_max(traces, orbit);
    let legend = orbit::legend(orbit);
    let k = traces.multi.lanes.len();
    let mut titles = if traces.multi.on {
        vec![
            format!("Phase portrait (β, v) · {k} trajectories (click adds one)"),
            format!("Phase portrait (β, v) · {k} trajectories"),
            format!("Phase · {k} trajectories"),
            "Phase".to_string(),
        ]
    } else {
        vec![
            format!("Phase portrait (β, v) · {n} samples"),
            format!("Phase (β, v) · {n}"),
            "Phase".to_string(),
        ]
    };
    if let Some(l) = &legend {
        titles = titles
            .iter()
            .map(|t| format!("{t}{l}"))
            .chain(titles.clone())
            .collect();
    }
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
        let max_dt = 1.5 * traces.sample_dt;
        let mut grid = DotGrid::new(graph, xb, yb, look.ascii);
        if traces.multi.on {
            multi::draw_portrait(&traces.multi, graph, [xb, yb], max_dt, buf);
        } else {
            draw_trajectory(traces, &mut grid, max_dt);
            grid.render_density(graph, buf, &BANDS);
        }
        orbit::draw_circles(orbit, look.ascii, &grid, graph, buf);
    }
    orbit::draw_failure(orbit, area, buf);
    run_state_overlay(look.run_state, area, buf);
}
