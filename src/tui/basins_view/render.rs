//! The full-screen basin map (`B`): the basin map of the current parameters in coloured
//! half-blocks ('▀', foreground = upper cell, background = lower cell, so a character shows two
//! display pixels vertically), the attractors' section points on top, a cursor, axes with the
//! window's β and v ranges, a legend (name, period, rotation, basin fraction) and a status line.
//! With `--ascii` every character shows one letter per attractor instead.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget, Wrap};

use super::{BasinsView, Status, KEYS};
use crate::basins::{BasinMap, Window, SINK};
use crate::model::Params;
use crate::tui::basins_map::{cell_of_pixel, layout, pixel_of, BasinsLayout};
use crate::tui::editor::fmt_value;
use crate::tui::keys::hint_line;
use crate::tui::panes::{fit_title, pane_block};

/// What the view shows besides its own state.
#[derive(Debug, Clone, Copy)]
pub struct BasinsFrame<'a> {
    pub preset_name: &'a str,
    pub params: &'a Params,
    pub ascii: bool,
}

/// The terminal colour of a label (`pendulab basins --png`'s palette).
pub fn colour(label: u32) -> Color {
    let c = crate::plot::label_colour(label);
    Color::Rgb(c.0, c.1, c.2)
}

/// The letter of a label in `--ascii` mode: A, B, … per attractor, space for the sink.
pub fn letter(label: u32) -> char {
    match label {
        SINK => ' ',
        k if k < 26 => (b'A' + k as u8) as char,
        _ => '#',
    }
}

/// Glyph of an attractor's section point.
const POINT_GLYPH: char = '◆';
const POINT_GLYPH_ASCII: char = '@';
const CURSOR_GLYPH: char = '+';

/// A number for an axis: ±π as such, else up to 3 decimals.
fn short(x: f64) -> String {
    if (x.abs() - std::f64::consts::PI).abs() < 1e-9 {
        return if x < 0.0 { "−π".into() } else { "π".into() };
    }
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    match s {
        "-0" => "0".into(),
        s => s.replace('-', "−"),
    }
}

fn window_text(w: &Window) -> String {
    format!(
        "β [{}, {}) × v [{}, {}]",
        short(w.beta_min),
        short(w.beta_max),
        short(w.v_min),
        short(w.v_max)
    )
}

impl BasinsView {
    /// Draw the view over the whole of `area`.
    pub fn render(&self, frame: &BasinsFrame, area: Rect, buf: &mut Buffer) {
        let view = self;
        let l = layout(area);
        let status = view.status();
        let shown = match status {
            Status::Ready(m) => Some(m),
            _ => None,
        };
        let zoomed = view.window != view.full_window();
        let titles = [
            format!(
                "Basins of attraction · {} · {}{} · {} · grid {}×{}",
                frame.preset_name,
                window_text(&view.window),
                if zoomed { " (zoom)" } else { "" },
                params_text(frame.params),
                view.grid.n_beta,
                view.grid.n_v
            ),
            format!(
                "Basins · {}{} · {}",
                window_text(&view.window),
                if zoomed { " (zoom)" } else { "" },
                params_text(frame.params)
            ),
            format!("Basins · {}", window_text(&view.window)),
            "Basins".to_string(),
        ];
        let block = pane_block(fit_title(&titles, l.block.width.saturating_sub(2)));
        block.render(l.block, buf);
        axes(&view.window, &l, buf);
        match status {
            Status::Ready(m) => draw_map(view, m, l.map, frame.ascii, buf),
            Status::Computing(elapsed) => centred_text(
                &format!(
                    "computing the basins… {:.1} s  ({}×{} cells by MICM; Esc returns, the \
                 computation finishes in the background)",
                    elapsed.as_secs_f64(),
                    view.grid.n_beta,
                    view.grid.n_v
                ),
                Style::default().fg(Color::Yellow),
                l.map,
                buf,
            ),
            Status::Failed(e) => centred_text(
                &format!("no basin map: {e}"),
                Style::default().fg(Color::LightRed),
                l.map,
                buf,
            ),
            Status::Idle => {}
        }
        if shown.is_some() {
            draw_cursor(view, l.map, buf);
        }
        legend(shown, frame.ascii, l.legend, buf);
        status_lines(view, shown, l.status, buf);
    }
}

fn params_text(p: &Params) -> String {
    format!(
        "γ {} ρ {} c {} d {}",
        fmt_value(p.gamma),
        fmt_value(p.rho),
        fmt_value(p.c),
        fmt_value(p.d)
    )
}

/// v labels (top v_max, middle "v", bottom v_min) and β labels (β_min, "β", β_max).
fn axes(w: &Window, l: &BasinsLayout, buf: &mut Buffer) {
    let style = Style::default().fg(Color::Gray);
    let put = |buf: &mut Buffer, x: u16, y: u16, text: &str, width: u16| {
        if width > 0 {
            buf.set_stringn(x, y, text, width as usize, style);
        }
    };
    let v = l.v_labels;
    if v.height >= 1 && v.width >= 2 {
        let right = |t: &str| {
            let n = t.chars().count() as u16;
            v.x + v.width.saturating_sub(n + 1)
        };
        let top = short(w.v_max);
        put(buf, right(&top), v.y, &top, v.width - 1);
        if v.height >= 2 {
            let bottom = short(w.v_min);
            put(buf, right(&bottom), v.bottom() - 1, &bottom, v.width - 1);
        }
        if v.height >= 3 {
            put(buf, right("v"), v.y + v.height / 2, "v", 1);
        }
    }
    let b = l.beta_labels;
    if b.width >= 1 && b.height >= 1 {
        let left = short(w.beta_min);
        let right = short(w.beta_max);
        put(buf, b.x, b.y, &left, b.width);
        let n = right.chars().count() as u16;
        if b.width > n + left.chars().count() as u16 + 1 {
            put(buf, b.right() - n, b.y, &right, n);
        }
        if b.width >= 12 {
            put(buf, b.x + b.width / 2, b.y, "β", 1);
        }
    }
}

/// The cell label a display pixel shows (px from the left, py from the top).
fn pixel_label(m: &BasinMap, px: usize, py: usize, w: usize, h: usize) -> u32 {
    let i = cell_of_pixel(px, w, m.grid.n_beta);
    let j = cell_of_pixel(h - 1 - py, h, m.grid.n_v);
    m.label_at(i, j)
}

fn draw_map(view: &BasinsView, m: &BasinMap, area: Rect, ascii: bool, buf: &mut Buffer) {
    if area.is_empty() {
        return;
    }
    let (w, h) = (area.width as usize, 2 * area.height as usize);
    for cy in 0..area.height {
        for cx in 0..area.width {
            let upper = pixel_label(m, cx as usize, 2 * cy as usize, w, h);
            let lower = pixel_label(m, cx as usize, 2 * cy as usize + 1, w, h);
            let cell = &mut buf[(area.x + cx, area.y + cy)];
            if ascii {
                cell.set_char(letter(upper))
                    .set_style(Style::default().fg(colour(upper)).bg(Color::Reset));
            } else {
                cell.set_char('▀')
                    .set_style(Style::default().fg(colour(upper)).bg(colour(lower)));
            }
        }
    }
    // the attractors' exact section points
    let win = view.window;
    for a in &m.attractors {
        for p in &a.points {
            let fb = (p[0] - win.beta_min) / (win.beta_max - win.beta_min);
            let fv = (p[1] - win.v_min) / (win.v_max - win.v_min);
            if !(0.0..1.0).contains(&fb) || !(0.0..=1.0).contains(&fv) {
                continue;
            }
            let px = ((fb * w as f64) as usize).min(w - 1);
            let pyb = ((fv * h as f64) as usize).min(h - 1);
            let cy = ((h - 1 - pyb) / 2) as u16;
            let cell = &mut buf[(area.x + px as u16, area.y + cy)];
            cell.set_char(if ascii {
                POINT_GLYPH_ASCII
            } else {
                POINT_GLYPH
            });
            cell.set_style(
                Style::default()
                    .fg(Color::White)
                    .add_modifier(Modifier::BOLD),
            );
        }
    }
}

fn draw_cursor(view: &BasinsView, area: Rect, buf: &mut Buffer) {
    if area.is_empty() {
        return;
    }
    let (w, h) = (area.width as usize, 2 * area.height as usize);
    let px = pixel_of(view.cursor.0, view.grid.n_beta, w);
    let pyb = pixel_of(view.cursor.1, view.grid.n_v, h);
    let cy = ((h - 1 - pyb) / 2) as u16;
    buf[(area.x + px as u16, area.y + cy)]
        .set_char(CURSOR_GLYPH)
        .set_style(
            Style::default()
                .fg(Color::Black)
                .bg(Color::White)
                .add_modifier(Modifier::BOLD),
        );
}

/// `text` wrapped and centred in `area`.
fn centred_text(text: &str, style: Style, area: Rect, buf: &mut Buffer) {
    if area.is_empty() {
        return;
    }
    let lines = (text.chars().count() as u16).div_ceil(area.width.max(1)) + 1;
    let h = lines.min(area.height);
    let rect = Rect {
        y: area.y + (area.height - h) / 2,
        height: h,
        ..area
    };
    Paragraph::new(text)
        .style(style)
        .centered()
        .wrap(Wrap { trim: true })
        .render(rect, buf);
}

fn legend(map: Option<&BasinMap>, ascii: bool, area: Rect, buf: &mut Buffer) {
    if area.width < 4 || area.height == 0 {
        return;
    }
    let bold = Style::default().add_modifier(Modifier::BOLD);
    let grey = Style::default().fg(Color::Gray);
    let mut lines: Vec<Line> = Vec::new();
    match map {
        Some(m) => {
            lines.push(Line::styled(
                format!("Attractors ({})", m.attractors.len()),
                bold,
            ));
            for (k, a) in m.attractors.iter().enumerate() {
                let swatch = if ascii {
                    Span::styled(
                        format!("{} ", letter(k as u32)),
                        Style::default()
                            .fg(colour(k as u32))
                            .add_modifier(Modifier::BOLD),
                    )
                } else {
                    Span::styled("██ ", Style::default().fg(colour(k as u32)))
                };
                lines.push(Line::from(vec![swatch, Span::styled(a.name(), bold)]));
                let period = a
                    .period()
                    .map_or_else(|| "p –".to_string(), |p| format!("p {p}"));
                lines.push(Line::styled(
                    format!(
                        "   {period} · rot {:+.3} · {:.1}%",
                        a.rotation,
                        100.0 * a.basin_fraction
                    ),
                    grey,
                ));
                if let Some(x) = a.points.first() {
                    lines.push(Line::styled(
                        format!("   at ({:+.3}, {:+.3})", x[0], x[1]),
                        grey,
                    ));
                }
            }
            if m.sink_fraction > 0.0 {
                lines.push(Line::styled(
                    format!("   sink (left v range) {:.1}%", 100.0 * m.sink_fraction),
                    grey,
                ));
            }
            lines.push(Line::raw(""));
            let glyph = if ascii {
                POINT_GLYPH_ASCII
            } else {
                POINT_GLYPH
            };
            lines.push(Line::styled(format!("{glyph} section points"), grey));
            lines.push(Line::styled(
                format!("{CURSOR_GLYPH} cursor (Enter starts here)"),
                grey,
            ));
            lines.push(Line::styled(
                format!("MICM {:.2} s, {} candidates", m.timing.total, m.candidates),
                grey,
            ));
            lines.extend(accuracy_lines(m, grey));
        }
        None => lines.push(Line::styled("Attractors: –", bold)),
    }
    Paragraph::new(lines)
        .block(ratatui::widgets::Block::default().padding(ratatui::widgets::Padding::left(1)))
        .render(area, buf);
}

/// The map's stated accuracy, its basin entropy and, below 98 % sampled agreement, the
/// warning naming `basins --refine` / `--exact` with their estimated time.
fn accuracy_lines(m: &BasinMap, grey: Style) -> Vec<Line<'static>> {
    let mut lines = Vec::new();
    if let Some(a) = &m.accuracy {
        lines.push(Line::styled(
            format!(
                "accuracy {:.1}% [{:.1}, {:.1}] of {}",
                100.0 * a.fraction,
                100.0 * a.low,
                100.0 * a.high,
                a.samples
            ),
            grey,
        ));
    }
    let e = &m.entropy;
    lines.push(Line::styled(
        format!(
            "S_b {:.3} · S_bb {:.3}{}",
            e.s_b,
            e.s_bb,
            if e.fractal { " > ln 2" } else { "" }
        ),
        grey,
    ));
    if m.needs_warning() {
        let warn = Style::default()
            .fg(Color::Yellow)
            .add_modifier(Modifier::BOLD);
        lines.push(Line::styled("below 98 %: uncertain cells", warn));
        if let Some((refine, exact)) = crate::basins::estimated_seconds(m) {
            lines.push(Line::styled(
                format!("basins --refine ~{refine:.0} s, --exact ~{exact:.0} s"),
                warn,
            ));
        }
    }
    lines
}

fn status_lines(view: &BasinsView, map: Option<&BasinMap>, area: Rect, buf: &mut Buffer) {
    if area.height == 0 {
        return;
    }
    let x = view.cursor_state();
    let basin = map.map(|m| m.label_name(m.label_at(view.cursor.0, view.cursor.1)));
    let mut line1 = format!(
        " cursor β {} v {}",
        fmt_value(round6(x[0])),
        fmt_value(round6(x[1]))
    );
    if let Some(b) = basin {
        line1.push_str(&format!(" → {b}"));
    }
    if let Some(n) = &view.note {
        line1.push_str(&format!(" │ {n}"));
    }
    let hints = hint_line(KEYS.hints(), area.width as usize);
    Paragraph::new(vec![
        Line::styled(line1, Style::default().add_modifier(Modifier::BOLD)),
        Line::styled(hints, Style::default().fg(Color::DarkGray)),
    ])
    .style(Style::default().bg(Color::Black))
    .render(area, buf);
}

/// Round to 6 decimals so a cell centre prints without float noise.
fn round6(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}
