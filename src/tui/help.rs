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
use crate::tui::keys::{bind, ch, hint, hint_keys, key, HelpGroup, KeyTable, GLOBAL_KEYS};
use crate::tui::panes::centered;
use crate::tui::picker;
use crate::tui::tuning;

/// Keys of the help.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HelpAction {
    Up,
    Down,
    PageUp,
    PageDown,
    Top,
    Bottom,
    Search,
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
            hint_keys(1, "↑↓", "scroll"),
        ),
        bind(
            &[key(KeyCode::Down), ch('j')],
            "scroll down",
            HelpAction::Down,
            None,
        ),
        bind(
            &[key(KeyCode::PageUp)],
            "scroll up a page",
            HelpAction::PageUp,
            None,
        ),
        bind(
            &[key(KeyCode::PageDown), ch(' ')],
            "scroll down a page",
            HelpAction::PageDown,
            hint_keys(2, "PgUp/PgDn", "page"),
        ),
        bind(
            &[key(KeyCode::Home), ch('g')],
            "to the top",
            HelpAction::Top,
            None,
        ),
        bind(
            &[key(KeyCode::End), ch('G')],
            "to the bottom",
            HelpAction::Bottom,
            None,
        ),
        bind(
            &[ch('/')],
            "search: type, Enter jumps to the next match, Esc leaves the search",
            HelpAction::Search,
            hint(3, "search"),
        ),
        bind(
            &[key(KeyCode::Esc), ch('?')],
            "close the help",
            HelpAction::Close,
            hint_keys(0, "Esc", "close"),
        ),
        bind(&[ch('q')], "quit", HelpAction::Quit, None),
    ],
};

/// Keys of the help's search line (other characters are typed into it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchAction {
    Next,
    DeleteChar,
    Leave,
}

pub const SEARCH_KEYS: KeyTable<SearchAction> = KeyTable {
    title: "searching the help (/)",
    bindings: &[
        bind(
            &[key(KeyCode::Enter)],
            "jump to the next line that contains the text",
            SearchAction::Next,
            hint(0, "next match"),
        ),
        bind(
            &[key(KeyCode::Backspace)],
            "delete the last character",
            SearchAction::DeleteChar,
            None,
        ),
        bind(
            &[key(KeyCode::Esc)],
            "leave the search (the help stays where it is)",
            SearchAction::Leave,
            hint_keys(1, "Esc", "leave search"),
        ),
    ],
};

/// Every key table, in the order the help lists them.
pub fn groups() -> [HelpGroup; 10] {
    [
        dashboard::KEYS.help(),
        basins_view::KEYS.help(),
        bifurcation::KEYS.help(),
        crate::tui::fullscreen::KEYS.help(),
        GLOBAL_KEYS.help(),
        INPUT_KEYS.help(),
        picker::KEYS.help(),
        KEYS.help(),
        SEARCH_KEYS.help(),
        tuning::KEYS.help(),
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

/// The help overlay: how far it is scrolled, how many lines the screen shows and the search.
#[derive(Debug, Clone, Default)]
pub struct Help {
    scroll: usize,
    /// Lines the overlay shows on the current screen (0 before the first resize).
    visible: usize,
    /// The text searched for, while searching.
    search: Option<String>,
}

/// Lines a page key scrolls before the screen size is known.
const DEFAULT_PAGE: usize = 20;

/// The text of a help line.
fn line_text(line: &Line) -> String {
    line.spans.iter().map(|s| s.content.as_ref()).collect()
}

impl Help {
    /// Open at the top, not searching.
    pub fn open(&mut self) {
        self.scroll = 0;
        self.search = None;
    }

    /// The terminal is `height` rows high (the overlay shows `height` − 4 lines).
    pub fn set_screen(&mut self, height: u16) {
        self.visible = usize::from(height).saturating_sub(4);
    }

    /// Lines scrolled past.
    pub fn scroll(&self) -> usize {
        self.scroll
    }

    /// The text searched for, while searching.
    pub fn search(&self) -> Option<&str> {
        self.search.as_deref()
    }

    /// The key table in force: the search line's while searching, else the help's.
    pub fn hints(&self) -> Vec<String> {
        if self.search.is_some() {
            SEARCH_KEYS.hints()
        } else {
            KEYS.hints()
        }
    }

    /// The last scroll position: the last page in view.
    fn max_scroll(&self, total: usize) -> usize {
        total.saturating_sub(self.visible.max(1))
    }

    fn page(&self) -> usize {
        if self.visible > 1 {
            self.visible - 1
        } else {
            DEFAULT_PAGE
        }
    }

    /// Handle a key of the help.
    pub fn action(&mut self, action: HelpAction) -> HelpOutcome {
        let max = self.max_scroll(lines().len());
        match action {
            HelpAction::Up => self.scroll = self.scroll.saturating_sub(1),
            HelpAction::Down => self.scroll = (self.scroll + 1).min(max),
            HelpAction::PageUp => self.scroll = self.scroll.saturating_sub(self.page()),
            HelpAction::PageDown => self.scroll = (self.scroll + self.page()).min(max),
            HelpAction::Top => self.scroll = 0,
            HelpAction::Bottom => self.scroll = max,
            HelpAction::Search => self.search = Some(String::new()),
            HelpAction::Close => return HelpOutcome::Close,
            HelpAction::Quit => return HelpOutcome::Quit,
        }
        HelpOutcome::Stay
    }

    /// Handle a key of the search line.
    pub fn search_action(&mut self, action: SearchAction) {
        match action {
            SearchAction::Next => self.next_match(),
            SearchAction::DeleteChar => {
                if let Some(s) = &mut self.search {
                    s.pop();
                }
            }
            SearchAction::Leave => self.search = None,
        }
    }

    /// Type `c` into the search line.
    pub fn type_char(&mut self, c: char) {
        if let Some(s) = &mut self.search {
            s.push(c);
        }
    }

    /// Scroll to the first line after the top one that contains the search text (ignoring
    /// case), wrapping around to the top.
    fn next_match(&mut self) {
        let Some(needle) = self.search.as_ref().map(|s| s.to_lowercase()) else {
            return;
        };
        if needle.is_empty() {
            return;
        }
        let all = lines();
        let n = all.len();
        let hit = (1..=n)
            .map(|k| (self.scroll + k) % n)
            .find(|&i| line_text(&all[i]).to_lowercase().contains(&needle));
        if let Some(i) = hit {
            self.scroll = i;
        }
    }

    /// Draw the overlay centred in `area`.
    pub fn render(&self, area: Rect, buf: &mut Buffer) {
        let rect = centered(area, 88, area.height.saturating_sub(2));
        if rect.width < 3 || rect.height < 3 {
            return;
        }
        let mut all = lines();
        let visible = rect.height.saturating_sub(2) as usize;
        let scroll = self.scroll.min(all.len().saturating_sub(visible));
        let more = all.len() > visible;
        if let Some(needle) = self.search.as_ref().filter(|s| !s.is_empty()) {
            let needle = needle.to_lowercase();
            for l in all.iter_mut() {
                if line_text(l).to_lowercase().contains(&needle) {
                    l.style = Style::default()
                        .fg(Color::Yellow)
                        .add_modifier(Modifier::REVERSED);
                }
            }
        }
        Clear.render(rect, buf);
        let mut title = if more {
            format!(
                "Keys ({}–{} of {}) · ↑↓ PgUp PgDn scroll · / search · Esc close",
                scroll + 1,
                (scroll + visible).min(all.len()),
                all.len()
            )
        } else {
            "Keys · / search · Esc close".to_string()
        };
        if let Some(s) = &self.search {
            title = format!("Keys · search: {s}_ · Enter next · Esc leave search");
        }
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
