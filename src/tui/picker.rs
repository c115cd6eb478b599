//! The preset list: the bundled presets (and the file the dashboard was started on, first),
//! then the user's presets of the configuration's folder (marked `user`), which one is loaded,
//! and the picker (`p`) that shows them with their descriptions. `n`/`N` on the dashboard step
//! through the same list.

use ratatui::buffer::Buffer;
use ratatui::crossterm::event::KeyCode;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Block, Borders, Clear, Paragraph, Widget};

use crate::preset::{bundled_names, BUNDLED};
use crate::tui::config::{description_line, UserPreset};
use crate::tui::keys::{bind, ch, hint, hint_keys, key, KeyTable};
use crate::tui::panes::centered;

/// Keys of the picker.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PickerAction {
    Up,
    Down,
    Load,
    Close,
    Quit,
}

pub const KEYS: KeyTable<PickerAction> = KeyTable {
    title: "preset picker (p)",
    bindings: &[
        bind(
            &[key(KeyCode::Up), ch('k')],
            "previous preset",
            PickerAction::Up,
            hint_keys(1, "↑↓", "select"),
        ),
        bind(
            &[key(KeyCode::Down), ch('j')],
            "next preset",
            PickerAction::Down,
            None,
        ),
        bind(
            &[key(KeyCode::Enter)],
            "load the highlighted preset",
            PickerAction::Load,
            hint(2, "load"),
        ),
        bind(
            &[key(KeyCode::Esc)],
            "close the picker",
            PickerAction::Close,
            hint(0, "close"),
        ),
        bind(&[ch('q')], "quit", PickerAction::Quit, hint(3, "quit")),
    ],
};

/// What a key of the picker asks of the dashboard.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PickerOutcome {
    Stay,
    Close,
    /// Load entry `i` of the list (the picker is closed).
    Load(usize),
    Quit,
}

/// The preset list and the picker's highlight.
#[derive(Debug, Clone)]
pub struct Picker {
    /// Names (or paths) `n`/`N`/`p` cycle through.
    presets: Vec<String>,
    /// What the picker shows of each: its name, its description, whether it is a user preset.
    shown: Vec<(String, String, bool)>,
    /// The entry loaded.
    current: usize,
    /// The entry highlighted while the picker is open.
    highlight: usize,
}

impl Picker {
    /// The bundled presets, with `loaded` first when it is none of the list, then the `user`
    /// presets (loaded by path, so one named like a bundled preset is still reachable).
    pub fn new(loaded: &str, user: &[UserPreset]) -> Self {
        let mut presets: Vec<String> = bundled_names().iter().map(|s| s.to_string()).collect();
        let mut shown: Vec<(String, String, bool)> = presets
            .iter()
            .map(|n| (n.clone(), description(n), false))
            .collect();
        for u in user {
            presets.push(u.path.display().to_string());
            shown.push((u.name.clone(), u.description.clone(), true));
        }
        let current = match shown.iter().position(|(n, _, _)| n == loaded) {
            Some(i) => i,
            None => {
                presets.insert(0, loaded.to_string());
                shown.insert(0, (loaded.to_string(), "preset file".into(), false));
                0
            }
        };
        Picker {
            presets,
            shown,
            current,
            highlight: current,
        }
    }

    pub fn presets(&self) -> &[String] {
        &self.presets
    }

    /// Index of the entry loaded.
    pub fn current(&self) -> usize {
        self.current
    }

    /// The name of entry `i`.
    pub fn name(&self, i: usize) -> &str {
        &self.presets[i]
    }

    /// Entry `i` was loaded.
    pub fn set_current(&mut self, i: usize) {
        self.current = i;
    }

    /// The entry after (`step` 1) or before (−1) the loaded one, wrapping.
    pub fn neighbour(&self, step: isize) -> usize {
        let n = self.presets.len();
        (self.current + n).wrapping_add_signed(step) % n
    }

    /// Open on the loaded entry.
    pub fn open(&mut self) {
        self.highlight = self.current;
    }

    /// Handle a key of the picker.
    pub fn action(&mut self, action: PickerAction) -> PickerOutcome {
        let n = self.presets.len();
        match action {
            PickerAction::Up => self.highlight = (self.highlight + n - 1) % n,
            PickerAction::Down => self.highlight = (self.highlight + 1) % n,
            PickerAction::Load => return PickerOutcome::Load(self.highlight),
            PickerAction::Close => return PickerOutcome::Close,
            PickerAction::Quit => return PickerOutcome::Quit,
        }
        PickerOutcome::Stay
    }

    /// Draw the picker centred in `area`.
    pub fn render(&self, area: Rect, buf: &mut Buffer) {
        let rect = centered(area, 110, self.presets.len() as u16 + 2);
        if rect.width < 3 || rect.height < 3 {
            return;
        }
        Clear.render(rect, buf);
        let any_user = self.shown.iter().any(|(_, _, u)| *u);
        let lines: Vec<Line> = self
            .shown
            .iter()
            .enumerate()
            .map(|(i, (name, description, user))| {
                // a column marking the user presets, when there are any
                let text = match (any_user, *user) {
                    (false, _) => format!(" {name:<24} {description}"),
                    (true, u) => format!(
                        " {name:<24} {:<4} {description}",
                        if u { "user" } else { "" }
                    ),
                };
                if i == self.highlight {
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
        let skip = (self.highlight + 1).saturating_sub(visible);
        Paragraph::new(lines.into_iter().skip(skip).collect::<Vec<_>>())
            .block(
                Block::default()
                    .borders(Borders::ALL)
                    .border_style(Style::default().fg(Color::LightCyan))
                    .title("Presets · ↑↓ choose · Enter load · Esc close"),
            )
            .render(rect, buf);
    }
}

/// The description of a bundled preset without parsing it (first `description = "…"` line).
fn description(name: &str) -> String {
    BUNDLED
        .iter()
        .find(|(n, _)| *n == name)
        .and_then(|(_, text)| description_line(text))
        .unwrap_or_else(|| "preset file".into())
}
