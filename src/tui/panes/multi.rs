//! The many-trajectories mode on the phase portrait and the Poincaré pane: each trajectory
//! drawn in its own colour and its own mark (one mark per cell, so the trajectories stay apart
//! without colour), and the legend — mark, number, classification — over the Poincaré pane.

use std::f64::consts::PI;

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::widgets::{Block, Borders, Clear, Widget};

use super::dots::DotGrid;
use crate::tui::multi::{MultiTraces, COLORS, MARKERS};

/// Each trajectory's recent samples joined into lines, trajectory k in mark k.
pub fn draw_portrait(
    m: &MultiTraces,
    graph: Rect,
    [xb, yb]: [[f64; 2]; 2],
    max_dt: f64,
    buf: &mut Buffer,
) {
    let mut grid = DotGrid::new(graph, xb, yb, true);
    for l in &m.lanes {
        let mut prev: Option<(f64, f64, (usize, usize))> = None;
        let id = l.id as u8;
        for (&(b, v), &t) in l.phase.iter().zip(l.phase_tau.iter()) {
            let Some(g) = grid.dot(b, v) else {
                prev = None;
                continue;
            };
            match prev {
                Some((pb, pt, pg)) if (b - pb).abs() < PI && t - pt <= max_dt => {
                    grid.line(pg, g, id)
                }
                _ => grid.paint(g, id),
            }
            prev = Some((b, t, g));
        }
    }
    grid.render_marks(graph, buf, &MARKERS, &COLORS);
}

/// Each trajectory's section points, trajectory k in mark k.
pub fn draw_section(m: &MultiTraces, graph: Rect, [xb, yb]: [[f64; 2]; 2], buf: &mut Buffer) {
    let mut grid = DotGrid::new(graph, xb, yb, true);
    for l in &m.lanes {
        for &(b, v) in l.section.iter() {
            if let Some(g) = grid.dot(b, v) {
                grid.paint(g, l.id as u8);
            }
        }
    }
    grid.render_marks(graph, buf, &MARKERS, &COLORS);
}

/// The legend lines: "• 1 period-2", "+ 2 chaotic λ1 +0.132", …
pub fn legend_lines(m: &MultiTraces) -> Vec<(char, Color, String)> {
    m.lanes
        .iter()
        .map(|l| (l.marker(), l.color(), format!("{} {}", l.id + 1, l.label())))
        .collect()
}

/// The legend boxed in the top-right corner of `graph` (as many lines as fit).
pub fn draw_legend(m: &MultiTraces, graph: Rect, buf: &mut Buffer) {
    let lines = legend_lines(m);
    if lines.is_empty() || graph.height < 3 || graph.width < 12 {
        return;
    }
    let text_w = lines
        .iter()
        .map(|(_, _, t)| t.chars().count() + 2)
        .max()
        .unwrap_or(0) as u16;
    let width = (text_w + 2).min(graph.width);
    let height = (lines.len() as u16 + 2).min(graph.height);
    let rect = Rect {
        x: graph.right() - width,
        y: graph.y,
        width,
        height,
    };
    Clear.render(rect, buf);
    let block = Block::default()
        .borders(Borders::ALL)
        .border_style(Style::default().fg(Color::DarkGray))
        .title("trajectories");
    let inner = block.inner(rect);
    block.render(rect, buf);
    for (row, (mark, color, text)) in lines.iter().enumerate().take(inner.height as usize) {
        let y = inner.y + row as u16;
        let line = format!("{mark} {text}");
        buf.set_stringn(
            inner.x,
            y,
            line,
            inner.width as usize,
            Style::default().fg(*color),
        );
    }
}
