//! The `?` overlay: every binding of every key table, grouped by the component it belongs to —
//! generated from the same tables the key handlers use.

use ratatui::buffer::Buffer;
use ratatui::crossterm::event::KeyCode;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Block, Borders, Clear, Paragraph, Widget};

use crate::tui::basins_view;
use crate::tui::bifurcation;
use crate::tui::dashboard;
use crate::tui::editor::INPUT_KEYS;
use crate::tui::keys::{bind, ch, key, HelpGroup, KeyTable, GLOBAL_KEYS};
use crate::tui::panes::centered;
use crate::tui::picker;

/// Keys of the help.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HelpAction {
    Up,
    Down,
    Close,
    Quit,
}

pub const KEYS: KeyTable<HelpAction> = KeyTable {
    title: "this help",
    bindings: &[
        bind(
            &[key(KeyCode::Up), ch('k')],
            "scroll up",
            HelpAction::Up,
            None,
        ),
        bind(
            &[key(KeyCode::Down), ch('j')],
            "scroll down",
            HelpAction::Down,
            None,
        ),
        bind(
            &[key(KeyCode::Esc), ch('?')],
            "close the help",
            HelpAction::Close,
            None,
        ),
        bind(&[ch('q')], "quit", HelpAction::Quit, None),
    ],
};

/// Every key table, in the order the help lists them.
pub fn groups() -> [HelpGroup; 7] {
    [
        dashboard::KEYS.help(),
        basins_view::KEYS.help(),
        bifurcation::KEYS.help(),
        GLOBAL_KEYS.help(),
        INPUT_KEYS.help(),
        picker::KEYS.help(),
        KEYS.help(),
    ]
}

/// The overlay's lines (a heading per group, then "keys  description").
pub fn lines() -> Vec<Line<'static>> {
    let mut out = Vec::new();
    for group in groups() {
        if !out.is_empty() {
            out.push(Line::raw(""));
        }
        out.push(Line::styled(
            group.title.to_string(),
            Style::default()
                .fg(Color::LightCyan)
                .add_modifier(Modifier::BOLD),
        ));
        for (keys, description) in group.rows {
            out.push(Line::raw(format!("  {keys:<16} {description}")));
        }
    }
    out
}

/// What a key of the help asks of the dashboard.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HelpOutcome {
    Stay,
    Close,
    Quit,
}

/// The help overlay and how far it is scrolled.
#[derive(Debug, Clone, Default)]
pub struct Help {
    scroll: usize,
}

impl Help {
    /// Open at the top.
    pub fn open(&mut self) {
        self.scroll = 0;
    }

    /// Lines scrolled past.
    pub fn scroll(&self) -> usize {
        self.scroll
    }

    /// Handle a key of the help.
    pub fn action(&mut self, action: HelpAction) -> HelpOutcome {
        match action {
            HelpAction::Up => self.scroll = self.scroll.saturating_sub(1),
            HelpAction::Down => self.scroll += 1,
            HelpAction::Close => return HelpOutcome::Close,
            HelpAction::Quit => return HelpOutcome::Quit,
        }
        HelpOutcome::Stay
    }

    /// Draw the overlay centred in `area`.
    pub fn render(&self, area: Rect, buf: &mut Buffer) {
        let rect = centered(area, 88, area.height.saturating_sub(2));
        if rect.width < 3 || rect.height < 3 {
            return;
        }
        let all = lines();
        let visible = rect.height.saturating_sub(2) as usize;
        let scroll = self.scroll.min(all.len().saturating_sub(visible));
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
}
