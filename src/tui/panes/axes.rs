//! Axes for the plot panes, drawn around a `Canvas` (rather than `Chart`, which makes a canvas
//! layer per dataset): labels on the left and at the bottom, evenly spaced, and the graph area
//! they leave, plus the polyline shape the panes share.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::widgets::canvas::{Painter, Shape};

/// Draw the axis lines and `x_labels` (left to right) / `y_labels` (bottom to top) inside
/// `inner`; returns the graph area. Too small for axes: the whole `inner`.
pub fn axes(inner: Rect, buf: &mut Buffer, x_labels: &[String], y_labels: &[String]) -> Rect {
    let graph = graph_area(inner, y_labels);
    if graph == inner {
        return inner;
    }
    let style = Style::default().fg(Color::DarkGray);
    let axis_col = graph.x - 1;
    let yw = axis_col - inner.x;
    let axis_row = graph.bottom();
    let label_row = inner.bottom() - 1;
    for y in inner.y..axis_row {
        buf[(axis_col, y)].set_char('│').set_style(style);
    }
    for x in graph.x..graph.right() {
        buf[(x, axis_row)].set_char('─').set_style(style);
    }
    buf[(axis_col, axis_row)].set_char('└').set_style(style);
    let n = y_labels.len();
    for (i, label) in y_labels.iter().enumerate() {
        let dy = if n > 1 {
            (i as u32 * (graph.height as u32 - 1) / (n as u32 - 1)) as u16
        } else {
            0
        };
        let row = graph.bottom() - 1 - dy;
        let w = (label.chars().count() as u16).min(yw);
        buf.set_stringn(axis_col - w, row, label, w as usize, style);
    }
    let n = x_labels.len();
    let mut next_free = inner.x;
    for (i, label) in x_labels.iter().enumerate() {
        let w = label.chars().count() as u16;
        let pos = if n > 1 {
            graph.x + (i as u32 * (graph.width as u32 - 1) / (n as u32 - 1)) as u16
        } else {
            graph.x
        };
        let start = pos
            .saturating_sub(w / 2)
            .max(inner.x)
            .min(inner.right().saturating_sub(w));
        if start < next_free || w > inner.width {
            continue; // would overlap the previous label
        }
        buf.set_stringn(start, label_row, label, w as usize, style);
        next_free = start + w + 1;
    }
    graph
}

/// The graph area [`axes`] leaves inside `inner` for these `y_labels` (the whole `inner` when it
/// is too small for axes): right of the labels and the axis line, above the axis and its labels.
pub fn graph_area(inner: Rect, y_labels: &[String]) -> Rect {
    let yw = y_labels
        .iter()
        .map(|l| l.chars().count())
        .max()
        .unwrap_or(0) as u16;
    let yw = yw.min(inner.width / 3);
    if inner.height < 4 || inner.width < yw + 6 {
        return inner;
    }
    let axis_col = inner.x + yw;
    Rect {
        x: axis_col + 1,
        y: inner.y,
        width: inner.right() - axis_col - 1,
        height: inner.bottom() - 2 - inner.y,
    }
}

/// A polyline through the points of up to two slices (a ring buffer's halves), in order.
pub struct Path<'a> {
    pub parts: [&'a [(f64, f64)]; 2],
    pub color: Color,
}

impl Shape for Path<'_> {
    fn draw(&self, painter: &mut Painter) {
        polyline(painter, self.parts, self.color, Dash::Solid);
    }
}

/// A line style that survives the loss of colour: which dots along the line are painted,
/// counted from the line's first dot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    Solid,
    /// Four dots on, two off.
    Dashed,
    /// One dot in three.
    Dotted,
    /// Five on, two off, one on, one off.
    DashDot,
}

impl Dash {
    /// Is dot `k` of the line painted?
    pub fn paints(self, k: usize) -> bool {
        match self {
            Dash::Solid => true,
            Dash::Dashed => k % 6 < 4,
            Dash::Dotted => k.is_multiple_of(3),
            Dash::DashDot => matches!(k % 9, 0..=4 | 7),
        }
    }

    /// How a legend draws the style.
    pub fn swatch(self) -> &'static str {
        match self {
            Dash::Solid => "━━",
            Dash::Dashed => "╍╍",
            Dash::Dotted => "┈┈",
            Dash::DashDot => "─·",
        }
    }
}

/// A [`Path`] drawn in a line style.
pub struct DashedPath<'a> {
    pub parts: [&'a [(f64, f64)]; 2],
    pub color: Color,
    pub dash: Dash,
}

impl Shape for DashedPath<'_> {
    fn draw(&self, painter: &mut Painter) {
        polyline(painter, self.parts, self.color, self.dash);
    }
}

/// The polyline through `parts` in `dash`: consecutive points joined dot by dot (DDA;
/// consecutive samples are a few dots apart, so this is much cheaper than clipping a canvas
/// `Line` per segment), a non-finite or out-of-range point breaking the line.
fn polyline(painter: &mut Painter, parts: [&[(f64, f64)]; 2], color: Color, dash: Dash) {
    let mut prev: Option<(usize, usize)> = None;
    let mut k = 0usize;
    let mut dot = |painter: &mut Painter, x: i64, y: i64| {
        if dash.paints(k) {
            painter.paint(x as usize, y as usize, color);
        }
        k += 1;
    };
    for &(x, y) in parts[0].iter().chain(parts[1]) {
        // non-finite or out of range: get_point says None and the line breaks
        let p = if x.is_finite() && y.is_finite() {
            painter.get_point(x, y)
        } else {
            None
        };
        match (prev, p) {
            (Some(a), Some(b)) => {
                let (dx, dy) = (b.0 as i64 - a.0 as i64, b.1 as i64 - a.1 as i64);
                let n = dx.abs().max(dy.abs());
                for i in 1..=n {
                    dot(painter, a.0 as i64 + dx * i / n, a.1 as i64 + dy * i / n);
                }
            }
            (None, Some(b)) => dot(painter, b.0 as i64, b.1 as i64),
            _ => {}
        }
        prev = p;
    }
}
