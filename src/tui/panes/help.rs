//! The `?` overlay: every binding of the keymap, grouped by where it applies — generated from
//! the same table the key handler uses.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Block, Borders, Clear, Paragraph, Widget};

use super::centered;
use crate::tui::keys::{keys_label, CONTEXTS, KEYMAP};

/// The overlay's lines (a heading per context, then "keys  description").
pub fn lines() -> Vec<Line<'static>> {
    let mut out = Vec::new();
    for ctx in CONTEXTS {
        if !out.is_empty() {
            out.push(Line::raw(""));
        }
        out.push(Line::styled(
            ctx.title().to_string(),
            Style::default()
                .fg(Color::LightCyan)
                .add_modifier(Modifier::BOLD),
        ));
        for b in KEYMAP.iter().filter(|b| b.context == ctx) {
            out.push(Line::raw(format!(
                "  {:<16} {}",
                keys_label(b),
                b.description
            )));
        }
    }
    out
}

pub fn render(scroll: usize, area: Rect, buf: &mut Buffer) {
    let rect = centered(area, 88, area.height.saturating_sub(2));
    if rect.width < 3 || rect.height < 3 {
        return;
    }
    let all = lines();
    let visible = rect.height.saturating_sub(2) as usize;
    let scroll = scroll.min(all.len().saturating_sub(visible));
    let more = all.len() > visible;
    Clear.render(rect, buf);
    let title = if more {
        format!(
            "Keys ({}–{} of {}) · ↑↓ scroll · Esc close",
            scroll + 1,
            (scroll + visible).min(all.len()),
            all.len()
        )
    } else {
        "Keys · Esc close".to_string()
    };
    Paragraph::new(
        all.into_iter()
            .skip(scroll)
            .take(visible)
            .collect::<Vec<_>>(),
    )
    .block(
        Block::default()
            .borders(Borders::ALL)
            .border_style(Style::default().fg(Color::LightCyan))
            .title(title),
    )
    .render(rect, buf);
}
