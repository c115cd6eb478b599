//! The preset picker (`p`): bundled presets (and the file the dashboard was started on) with
//! their descriptions.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Block, Borders, Clear, Paragraph, Widget};

use super::centered;
use crate::preset::BUNDLED;
use crate::tui::app::App;

/// The description of a bundled preset without parsing it (first `description = "…"` line).
fn description(name: &str) -> String {
    BUNDLED
        .iter()
        .find(|(n, _)| *n == name)
        .and_then(|(_, text)| {
            text.lines()
                .find_map(|l| l.trim().strip_prefix("description"))
                .map(|rest| {
                    rest.trim_start_matches([' ', '='])
                        .trim()
                        .trim_matches('"')
                        .to_string()
                })
        })
        .unwrap_or_else(|| "preset file".into())
}

pub fn render(app: &App, index: usize, area: Rect, buf: &mut Buffer) {
    let rect = centered(area, 110, app.presets.len() as u16 + 2);
    if rect.width < 3 || rect.height < 3 {
        return;
    }
    Clear.render(rect, buf);
    let lines: Vec<Line> = app
        .presets
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let text = format!(" {name:<24} {}", description(name));
            if i == index {
                Line::styled(
                    text,
                    Style::default().add_modifier(Modifier::REVERSED | Modifier::BOLD),
                )
            } else {
                Line::raw(text)
            }
        })
        .collect();
    let visible = rect.height.saturating_sub(2) as usize;
    let skip = (index + 1).saturating_sub(visible);
    Paragraph::new(lines.into_iter().skip(skip).collect::<Vec<_>>())
        .block(
            Block::default()
                .borders(Borders::ALL)
                .border_style(Style::default().fg(Color::LightCyan))
                .title("Presets · ↑↓ choose · Enter load · Esc close"),
        )
        .render(rect, buf);
}
