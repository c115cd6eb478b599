//! The bifurcation view drawn: the section points (β wrapped to (−π, π], or v) of each swept
//! value after the transient, as braille dots coloured by the column's period, drawn as the
//! columns arrive; a progress gauge, the live value as a vertical line, the column cursor with
//! its value, period and points count; with `c`, the continued branches over the columns
//! (stable solid, unstable dotted), their fold and period-doubling points on the axis row.

use std::f64::consts::PI;

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget, Wrap};

use super::branches::{BranchState, Branches};
use super::{BifurcationView, SweepStatus, ViewColumn};
use crate::analysis::bifurcation::paper_symbol;
use crate::analysis::{Attractor, Observable};
use crate::periodic::EventKind;
use crate::tui::editor::fmt_value;
use crate::tui::panes::axes::axes;
use crate::tui::panes::dots::DotGrid;
use crate::tui::panes::phase::beta_labels;
use crate::tui::panes::{axis_label, fit_title, nice_ceil, pane_block};

/// Colour indices of the dot grid.
const LIVE_LINE: u8 = 0;
/// Period 1, 2, 4, 8 and more, other periods, not periodic; then the continued branches,
/// stable and unstable (the figures' colours of the two: sky blue and vermilion).
const PALETTE: [Color; 9] = [
    Color::Magenta,
    Color::LightGreen,
    Color::LightCyan,
    Color::Yellow,
    Color::LightRed,
    Color::LightBlue,
    Color::White,
    Color::Rgb(86, 180, 233),
    Color::Rgb(213, 94, 0),
];
const STABLE: u8 = 7;
const UNSTABLE: u8 = 8;

/// The continued branches over the columns: a line between successive points where both are
/// stable, a dot at each unstable point (dotted, readable without colour), no line across the
/// wrap of β.
fn paint_branches(grid: &mut DotGrid, b: &Branches, obs: Observable) {
    let y = |p: &[f64; 2]| match obs {
        Observable::Beta => p[0],
        Observable::V => p[1],
    };
    for branch in &b.branches {
        for w in branch.points.windows(2) {
            let (a, c) = (&w[0], &w[1]);
            for (pa, pc) in a.section.iter().zip(&c.section) {
                let (ya, yc) = (y(pa), y(pc));
                let Some(da) = grid.dot(a.value, ya) else {
                    continue;
                };
                let wraps = obs == Observable::Beta && (ya - yc).abs() > PI;
                match grid.dot(c.value, yc) {
                    Some(dc) if a.stable && c.stable && !wraps => grid.line(da, dc, STABLE),
                    _ => grid.paint(da, if a.stable { STABLE } else { UNSTABLE }),
                }
            }
        }
        if let Some(last) = branch.points.last() {
            for p in &last.section {
                if let Some(d) = grid.dot(last.value, y(p)) {
                    grid.paint(d, if last.stable { STABLE } else { UNSTABLE });
                }
            }
        }
    }
}

/// The letter marking a special point on the axis.
fn mark_letter(kind: EventKind) -> char {
    match kind {
        EventKind::PeriodDoubling => 'P',
        EventKind::Fold => 'F',
        EventKind::NeimarkSacker => 'N',
    }
}

/// The overlay's text line: what is being computed, what was found, or why it failed.
fn branches_line(view: &BifurcationView, ascii: bool) -> Option<Line<'static>> {
    let sym = paper_symbol(view.param);
    Some(match &view.branches {
        BranchState::Off => return None,
        BranchState::Computing { seed, .. } => Line::styled(
            format!(
                "continuing the period-{} orbit from {sym} = {} …",
                seed.1,
                fmt_value(seed.0)
            ),
            Style::default().fg(Color::Yellow),
        ),
        BranchState::Shown(b) => {
            let (solid, dotted) = if ascii { ("*", ". ") } else { ("━", "┈") };
            Line::from(vec![
                Span::styled(
                    format!("{solid} stable "),
                    Style::default().fg(PALETTE[STABLE as usize]),
                ),
                Span::styled(
                    format!("{dotted} unstable "),
                    Style::default().fg(PALETTE[UNSTABLE as usize]),
                ),
                Span::raw(format!("· P/F on the axis · {}", b.summary(view.param))),
            ])
        }
        BranchState::Failed(e) => Line::styled(
            format!("continuation: {e}"),
            Style::default().fg(Color::LightRed),
        ),
    })
}

/// Colour index of a column by its period.
fn period_colour(c: &ViewColumn) -> u8 {
    match &c.attractor {
        Some(Attractor::Periodic { period: 1, .. }) => 1,
        Some(Attractor::Periodic { period: 2, .. }) => 2,
        Some(Attractor::Periodic { period: 4, .. }) => 3,
        Some(Attractor::Periodic { period, .. }) if period.is_power_of_two() => 4,
        Some(Attractor::Periodic { .. }) => 5,
        _ => 6,
    }
}

/// The y range of the observable: (−π, π] for β, symmetric and rounded up for v.
fn y_bounds(view: &BifurcationView) -> [f64; 2] {
    match view.observable {
        Observable::Beta => [-PI, PI],
        Observable::V => {
            let m = view
                .columns
                .iter()
                .flatten()
                .flat_map(|c| c.v.iter())
                .map(|v| v.abs())
                .fold(0.0, f64::max);
            let m = nice_ceil(m.max(0.5));
            [-m, m]
        }
    }
}

/// The progress line: a bar and "120/200 columns · 350 columns/s".
fn gauge(view: &BifurcationView, ascii: bool, width: u16) -> Line<'static> {
    let total = view.values.len();
    let state = match &view.status {
        SweepStatus::Running => "sweeping".to_string(),
        SweepStatus::Complete { .. } => "done".to_string(),
        SweepStatus::Cancelled => "stopped".to_string(),
        SweepStatus::Failed(_) => "failed".to_string(),
    };
    let rate = view
        .columns_per_second()
        .map_or(String::new(), |r| format!(" · {r:.0} columns/s"));
    let text = format!(" {}/{total} columns{rate} · {state}", view.received);
    let bar_width = (width as usize)
        .saturating_sub(text.chars().count() + 1)
        .min(60);
    let filled = ((view.progress() * bar_width as f64).round() as usize).min(bar_width);
    let (full, empty) = if ascii { ('#', '.') } else { ('█', '░') };
    let bar: String = std::iter::repeat_n(full, filled)
        .chain(std::iter::repeat_n(empty, bar_width - filled))
        .collect();
    Line::from(vec![
        Span::styled(bar, Style::default().fg(Color::LightGreen)),
        Span::raw(text),
    ])
}

/// "cursor γ = 2.0213 · period-8 (rotating +1) · 100 points · live 2.02".
fn cursor_line(view: &BifurcationView) -> Line<'static> {
    let sym = paper_symbol(view.param);
    let Some(x) = view.cursor_value() else {
        return Line::raw("");
    };
    let what = view
        .cursor_column()
        .map_or("not computed yet".to_string(), ViewColumn::describe);
    Line::from(vec![
        Span::styled(
            format!("cursor {sym} = {}", fmt_value(x)),
            Style::default()
                .fg(Color::LightCyan)
                .add_modifier(Modifier::BOLD),
        ),
        Span::raw(format!(" · {what}")),
        Span::styled(
            format!(" · live {sym} = {}", fmt_value(view.current)),
            Style::default().fg(Color::Magenta),
        ),
    ])
}

impl BifurcationView {
    /// Draw the view in `area`.
    pub fn render(&self, ascii: bool, area: Rect, buf: &mut Buffer) {
        let view = self;
        let sym = paper_symbol(view.param);
        let obs = view.observable.symbol();
        let titles = match view.range() {
        Some((a, b)) => vec![
            format!(
                "Bifurcation · section {obs} vs {sym} from {} to {} · {} values from {} · {} periods each",
                fmt_value(a),
                fmt_value(b),
                view.values.len(),
                if view.from_live_state { "the live state" } else { "x0" },
                view.spec.as_ref().map_or(0, |s| s.base.run.transient + s.base.run.periods),
            ),
            format!(
                "Bifurcation · {obs} vs {sym} {} … {}",
                fmt_value(a),
                fmt_value(b)
            ),
            format!("Bifurcation {sym}"),
        ],
        None => vec![format!("Bifurcation · {sym}"), "Bifurcation".into()],
    };
        let block = pane_block(fit_title(&titles, area.width.saturating_sub(2)));
        let inner = block.inner(area);
        block.render(area, buf);
        if inner.is_empty() {
            return;
        }
        if let SweepStatus::Failed(e) = &view.status {
            Paragraph::new(e.clone())
                .style(Style::default().fg(Color::LightRed))
                .wrap(Wrap { trim: true })
                .render(inner, buf);
            return;
        }
        let gauge_row = Rect { height: 1, ..inner };
        gauge(view, ascii, inner.width).render(gauge_row, buf);
        if inner.height < 3 {
            return;
        }
        let cursor_row = Rect {
            y: inner.bottom() - 1,
            height: 1,
            ..inner
        };
        cursor_line(view).render(cursor_row, buf);
        let overlay_line = branches_line(view, ascii).filter(|_| inner.height >= 4);
        let text_rows = if overlay_line.is_some() { 3 } else { 2 };
        if let Some(line) = overlay_line {
            let row = Rect {
                y: inner.bottom() - 2,
                height: 1,
                ..inner
            };
            line.render(row, buf);
        }
        let plot_area = Rect {
            y: inner.y + 1,
            height: inner.height - text_rows,
            ..inner
        };
        let Some((from, to)) = view.range() else {
            return;
        };
        let yb = y_bounds(view);
        let x_labels = [
            axis_label(from),
            axis_label(0.5 * (from + to)),
            axis_label(to),
        ];
        let y_labels = match view.observable {
            Observable::Beta => beta_labels(ascii),
            Observable::V => vec![axis_label(yb[0]), "0".into(), axis_label(yb[1])],
        };
        let graph = axes(plot_area, buf, &x_labels, &y_labels);
        if graph.is_empty() {
            return;
        }
        let mut grid = DotGrid::new(graph, [from, to], yb, ascii);
        // the live value: dotted braille painted first, so the data over it keeps its colours;
        // with --ascii a `|` in the cells the data leaves empty (a `*` would look like data)
        let live = grid
            .dot(view.current, yb[1])
            .zip(grid.dot(view.current, yb[0]));
        if let (Some((top, bottom)), false) = (live, ascii) {
            for gy in (top.1..=bottom.1).step_by(2) {
                grid.paint((top.0, gy), LIVE_LINE);
            }
        }
        for c in view.columns.iter().flatten() {
            let colour = period_colour(c);
            for &y in c.of(view.observable) {
                if let Some(d) = grid.dot(c.value, y) {
                    grid.paint(d, colour);
                }
            }
        }
        if let BranchState::Shown(b) = &view.branches {
            paint_branches(&mut grid, b, view.observable);
        }
        grid.render(graph, buf, &PALETTE);
        if let (Some((top, _)), true) = (live, ascii) {
            let col = graph.x + top.0 as u16;
            if col < graph.right() {
                for y in graph.y..graph.bottom() {
                    if buf[(col, y)].symbol() == " " {
                        buf[(col, y)]
                            .set_char('|')
                            .set_fg(PALETTE[LIVE_LINE as usize]);
                    }
                }
            }
        }
        // the special points of the branches: a letter each on the axis row
        if let (BranchState::Shown(b), true) = (&view.branches, graph.bottom() < plot_area.bottom())
        {
            for m in &b.marks {
                if let Some((gx, _)) = grid.dot(m.value, yb[0]) {
                    let col = graph.x + (gx / if ascii { 1 } else { 2 }) as u16;
                    if col < graph.right() {
                        buf[(col, graph.bottom())]
                            .set_char(mark_letter(m.kind))
                            .set_fg(Color::Yellow);
                    }
                }
            }
        }
        // the cursor: its cell column highlighted, a mark on the axis row under it
        if let Some(x) = view.cursor_value() {
            if let Some((gx, _)) = grid.dot(x, yb[0]) {
                let col = graph.x + (gx / if ascii { 1 } else { 2 }) as u16;
                if col < graph.right() {
                    for y in graph.y..graph.bottom() {
                        buf[(col, y)].set_bg(Color::DarkGray);
                    }
                    if graph.bottom() < plot_area.bottom() {
                        buf[(col, graph.bottom())]
                            .set_char(if ascii { '^' } else { '▲' })
                            .set_fg(Color::LightCyan);
                    }
                }
            }
        }
    }
}
