//! The editor drawn: every model parameter with its step, the selected one highlighted and the
//! ones changed from the preset marked; derived quantities a, −aρ² and the verdict of
//! Lyapunov's direct method on the upright position (docs/model.md §4: with j23 = 0, γ = d = 0
//! the upright β = 0 is stable iff −aρ² > 1); the control scheme with its parameters; in the
//! rows left, the attractor summary. On narrow terminals one line with the selection instead.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use super::{fmt_value, row_name, symbol, PanelInfo, ParamEditor, ROWS, START_ROWS, STEP_LADDER};
use crate::model::Params;
use crate::tui::panes::pane_block;

/// "upright β=0: stable" when −aρ² > 1 (for γ = d = 0, j23 = 0) — docs/model.md §4, paper
/// (3.9)/(3.13).
fn upright_verdict(p: &Params) -> String {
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

impl ParamEditor {
    /// The side panel.
    pub fn render_panel(&self, info: &PanelInfo, area: Rect, buf: &mut Buffer) {
        let wide = area.width >= 32;
        let title = format!("Parameters · {}", info.preset.name);
        let rows = area.height.saturating_sub(2) as usize;
        Paragraph::new(self.panel_lines(info, wide, rows))
            .block(pane_block(title))
            .render(area, buf);
    }

    /// One line in place of the panel on narrow terminals: the selected parameter and its step.
    pub fn render_line(&self, info: &PanelInfo, area: Rect, buf: &mut Buffer) {
        if let Some(key) = self.selected_control_key() {
            return self.render_control_line(info, key, area, buf);
        }
        let name = self.selected_name();
        let value = match &self.typing {
            Some(buffer) => format!("{buffer}_"),
            None => fmt_value(self.value(name).unwrap_or(f64::NAN)),
        };
        let line = Line::from(vec![
            Span::styled(
                format!(" {} {name} = {value} ", symbol(name)),
                Style::default().add_modifier(Modifier::REVERSED | Modifier::BOLD),
            ),
            Span::raw(format!(
                " step {} · {} · {}",
                fmt_value(self.selected_step()),
                upright_verdict(&self.params),
                self.control_word(info)
            )),
        ]);
        Paragraph::new(line).render(area, buf);
    }

    /// The panel's lines for `rows` rows: the parameter rows, the derived quantities (left out
    /// when the rows are too few for all, so the control keys stay in view), the control
    /// section and the speed.
    fn panel_lines(&self, info: &PanelInfo, wide: bool, rows: usize) -> Vec<Line<'static>> {
        let mut lines = Vec::with_capacity(24);
        for i in 0..ROWS {
            let name = row_name(i);
            let value = self.value(name).unwrap_or(f64::NAN);
            // β0, v0: changed from the preset's x0 (a click, Enter on the basin view, typing)
            let preset_value = match START_ROWS.iter().position(|r| r.entry().name == name) {
                Some(j) => Some(info.preset.x0[j]),
                None => info.preset.params.get(name),
            };
            let changed = preset_value != Some(value);
            // with a control parameter selected, the model row loses its marker and cursor
            let selected = i == self.selected && self.control_selected.is_none();
            let mark = if selected { "▶" } else { " " };
            let value_text = match (&self.typing, selected) {
                (Some(buffer), true) => format!("{buffer}_"),
                _ => fmt_value(value),
            };
            let step = fmt_value(STEP_LADDER[self.steps[i]]);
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
        let p = &self.params;
        let dim = Style::default().fg(Color::Gray);
        let mut derived = vec![Line::raw("")];
        derived.push(Line::styled(
            format!(
                "a = {}  −aρ² = {}",
                fmt_value(p.a()),
                fmt_value(-p.a() * p.rho * p.rho)
            ),
            dim,
        ));
        derived.push(Line::styled(upright_verdict(p), dim));
        derived.push(Line::styled(
            format!(
                "Ts = {}, {} steps",
                fmt_value((info.section_period * 1e4).round() / 1e4),
                info.preset.run.steps_per_period
            ),
            dim,
        ));
        let control = self.control_lines(info, wide);
        if lines.len() + derived.len() + control.len() < rows {
            lines.extend(derived);
        }
        lines.extend(control);
        lines.push(Line::styled(format!("speed {}", info.speed.label()), dim));
        // the rows left: the attractor summary, as much of it as fits
        if !info.summary.is_empty() && lines.len() + 2 < rows {
            lines.push(Line::raw(""));
            let room = rows - lines.len();
            lines.extend(info.summary.iter().take(room).enumerate().map(|(i, s)| {
                let style = if i == 0 {
                    Style::default().add_modifier(Modifier::BOLD)
                } else {
                    dim
                };
                Line::styled(s.clone(), style)
            }));
        }
        lines
    }

    /// The control section of the panel: a heading and the active scheme's keys.
    fn control_lines(&self, info: &PanelInfo, wide: bool) -> Vec<Line<'static>> {
        let dim = Style::default().fg(Color::Gray);
        if !self.control.is_active() {
            return vec![Line::styled("control: none (1-6)", dim)];
        }
        let mut lines = vec![Line::styled(
            format!(
                "control: {} {}",
                self.control.scheme.name(),
                self.control_state_word(info.control_status)
            ),
            Style::default().fg(if self.control_on {
                Color::LightGreen
            } else {
                Color::Gray
            }),
        )];
        let entries = self.control.entries();
        for (i, key) in self.control_keys().iter().enumerate() {
            let selected = self.control_selected == Some(i);
            let value =
                entries
                    .iter()
                    .find(|(k, _)| k == key)
                    .map_or_else(String::new, |(_, v)| match v.parse::<f64>() {
                        Ok(x) if *key != "orbit_transient" => fmt_value(x),
                        _ => v.clone(),
                    });
            let value_text = match (&self.typing, selected) {
                (Some(buffer), true) => format!("{buffer}_"),
                _ => value,
            };
            let numeric = self.control.get(key).is_some() || *key == "tau_d";
            let step = if numeric {
                format!(" ±{}", fmt_value(self.control_step(key)))
            } else {
                String::new()
            };
            let mark = if selected { "▶" } else { " " };
            let text = if wide {
                format!("{mark} {key:<12}{value_text:>10}{step}")
            } else {
                format!("{mark}{key:<9}{value_text:>8}{step}")
            };
            let mut style = Style::default().fg(Color::LightCyan);
            if selected {
                style = style.add_modifier(Modifier::REVERSED | Modifier::BOLD);
            }
            lines.push(Line::styled(text, style));
        }
        lines
    }

    /// "control: none" or "control: torque on".
    fn control_word(&self, info: &PanelInfo) -> String {
        if self.control.is_active() {
            format!(
                "control: {} {}",
                self.control.scheme.name(),
                self.control_state_word(info.control_status)
            )
        } else {
            "control: none".into()
        }
    }

    /// The one-line panel with a control parameter selected.
    fn render_control_line(&self, info: &PanelInfo, key: &str, area: Rect, buf: &mut Buffer) {
        let value = match &self.typing {
            Some(buffer) => format!("{buffer}_"),
            None => self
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
                fmt_value(self.control_step(key)),
                self.control_word(info)
            )),
        ]);
        Paragraph::new(line).render(area, buf);
    }
}
