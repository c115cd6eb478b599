//! Parameters panel: every model parameter with its step, the selected one highlighted and the
//! ones changed from the preset marked; derived quantities a, −aρ² and the verdict of
//! Lyapunov's direct method on the upright position (docs/model.md §4: with j23 = 0, γ = d = 0 the
//! upright β = 0 is stable iff −aρ² > 1); the active control scheme.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use super::pane_block;
use crate::registry::ModelParam;
use crate::tui::app::{fmt_value, App, Mode, PARAM_ORDER, STEP_LADDER};

/// The symbol of a parameter as the panel writes it (η_s run on to ηs).
fn symbol(name: &str) -> String {
    ModelParam::parse(name).map_or_else(|| "?".into(), |p| p.entry().compact_symbol())
}

/// "upright β=0: stable" when −aρ² > 1 (for γ = d = 0, j23 = 0) — docs/model.md §4, paper
/// (3.9)/(3.13).
pub fn upright_verdict(app: &App) -> String {
    let p = &app.params;
    if p.j23 != 0.0 {
        return "upright: no verdict (j23 ≠ 0)".into();
    }
    let s = -p.a() * p.rho * p.rho;
    if s > 1.0 {
        "upright β=0: stable".into()
    } else {
        "upright β=0: unstable".into()
    }
}

fn param_lines(app: &App, wide: bool) -> Vec<Line<'static>> {
    let mut lines = Vec::with_capacity(24);
    for (i, name) in PARAM_ORDER.iter().enumerate() {
        let value = app.params.get(name).unwrap_or(f64::NAN);
        let changed = app.preset.params.get(name) != Some(value);
        let selected = i == app.selected;
        let mark = if selected { "▶" } else { " " };
        let value_text = match (&app.mode, selected) {
            (Mode::Input { buffer }, true) => format!("{buffer}_"),
            _ => fmt_value(value),
        };
        let step = fmt_value(STEP_LADDER[app.steps[i]]);
        let text = if wide {
            format!(
                "{mark}{:<4}{name:<6}{value_text:>10} ±{step:<6}",
                symbol(name)
            )
        } else {
            format!("{mark}{name:<6}{value_text:>9} ±{step:<6}")
        };
        let mut style = Style::default();
        if changed {
            style = style.fg(Color::Yellow);
        }
        if selected {
            style = style.add_modifier(Modifier::REVERSED | Modifier::BOLD);
        }
        lines.push(Line::styled(text, style));
    }
    let p = &app.params;
    let dim = Style::default().fg(Color::Gray);
    lines.push(Line::raw(""));
    lines.push(Line::styled(
        format!(
            "a = {}  −aρ² = {}",
            fmt_value(p.a()),
            fmt_value(-p.a() * p.rho * p.rho)
        ),
        dim,
    ));
    lines.push(Line::styled(upright_verdict(app), dim));
    let period = app.section_period();
    lines.push(Line::styled(
        format!(
            "Ts = {}, {} steps",
            fmt_value((period * 1e4).round() / 1e4),
            app.preset.run.steps_per_period
        ),
        dim,
    ));
    lines.push(Line::styled(
        format!(
            "x0 = ({}, {})",
            fmt_value(app.preset.x0[0]),
            fmt_value(app.preset.x0[1])
        ),
        dim,
    ));
    lines.extend(super::control::panel_lines(app, wide));
    lines.push(Line::styled(format!("speed {}", app.speed.label()), dim));
    lines
}

/// The side panel.
pub fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let wide = area.width >= 32;
    let title = format!("Parameters · {}", app.preset.name);
    Paragraph::new(param_lines(app, wide))
        .block(pane_block(title))
        .render(area, buf);
}

/// One line in place of the panel on narrow terminals: the selected parameter and its step.
pub fn render_line(app: &App, area: Rect, buf: &mut Buffer) {
    if let Some(key) = app.selected_control_key() {
        return render_control_line(app, key, area, buf);
    }
    let name = app.selected_name();
    let value = match &app.mode {
        Mode::Input { buffer } => format!("{buffer}_"),
        _ => fmt_value(app.params.get(name).unwrap_or(f64::NAN)),
    };
    let line = Line::from(vec![
        Span::styled(
            format!(" {} {name} = {value} ", symbol(name)),
            Style::default().add_modifier(Modifier::REVERSED | Modifier::BOLD),
        ),
        Span::raw(format!(
            " step {} · {} · {}",
            fmt_value(app.selected_step()),
            upright_verdict(app),
            control_word(app)
        )),
    ]);
    Paragraph::new(line).render(area, buf);
}

/// "control: none" or "control: torque on".
fn control_word(app: &App) -> String {
    if app.control.is_active() {
        format!(
            "control: {} {}",
            app.control.scheme.name(),
            super::control::state_word(app)
        )
    } else {
        "control: none".into()
    }
}

/// The one-line panel with a control parameter selected.
fn render_control_line(app: &App, key: &str, area: Rect, buf: &mut Buffer) {
    let value = match &app.mode {
        Mode::Input { buffer } => format!("{buffer}_"),
        _ => app
            .control
            .entries()
            .into_iter()
            .find(|(k, _)| *k == key)
            .map_or_else(String::new, |(_, v)| v),
    };
    let line = Line::from(vec![
        Span::styled(
            format!(" control.{key} = {value} "),
            Style::default().add_modifier(Modifier::REVERSED | Modifier::BOLD),
        ),
        Span::raw(format!(
            " step {} · {}",
            fmt_value(app.control_step(key)),
            control_word(app)
        )),
    ]);
    Paragraph::new(line).render(area, buf);
}
