//! Key tables. Every component that takes the keyboard (the dashboard, the typing line, the
//! help, the preset picker, the basin and bifurcation views) has one [`KeyTable`] of (keys,
//! description, action, status-bar hint) with an action type of its own: its key handler looks
//! actions up in it, the `?` overlay lists it and the status bar takes its hints from it, so the
//! three never disagree. This file holds the types, the lookups and [`GLOBAL_KEYS`], the keys
//! that apply everywhere.

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// A key: its code, whether Ctrl is held and, for non-character keys, whether Shift is held
/// (for characters the case already says it: `H` is Shift-h).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key {
    pub code: KeyCode,
    pub ctrl: bool,
    pub shift: bool,
}

/// A character key.
pub const fn ch(c: char) -> Key {
    Key {
        code: KeyCode::Char(c),
        ctrl: false,
        shift: false,
    }
}

/// Ctrl and a character.
pub const fn ctrl(c: char) -> Key {
    Key {
        code: KeyCode::Char(c),
        ctrl: true,
        shift: false,
    }
}

/// A non-character key (arrows, Enter, Esc, …).
pub const fn key(code: KeyCode) -> Key {
    Key {
        code,
        ctrl: false,
        shift: false,
    }
}

/// Shift and a non-character key.
pub const fn shift(code: KeyCode) -> Key {
    Key {
        code,
        ctrl: false,
        shift: true,
    }
}

impl Key {
    /// Does the terminal event `ev` press this key?
    pub fn matches(&self, ev: &KeyEvent) -> bool {
        let ctrl = ev.modifiers.contains(KeyModifiers::CONTROL);
        match (self.code, ev.code) {
            (KeyCode::Char(a), KeyCode::Char(b)) => a == b && ctrl == self.ctrl,
            (a, b) => {
                a == b
                    && ctrl == self.ctrl
                    && ev.modifiers.contains(KeyModifiers::SHIFT) == self.shift
            }
        }
    }

    /// How the help overlay writes the key.
    pub fn label(&self) -> String {
        let base = match self.code {
            KeyCode::Char(' ') => "space".to_string(),
            KeyCode::Char(c) => c.to_string(),
            KeyCode::Up => "↑".into(),
            KeyCode::Down => "↓".into(),
            KeyCode::Left => "←".into(),
            KeyCode::Right => "→".into(),
            KeyCode::Enter => "Enter".into(),
            KeyCode::Esc => "Esc".into(),
            KeyCode::Backspace => "Backspace".into(),
            KeyCode::PageUp => "PgUp".into(),
            KeyCode::PageDown => "PgDn".into(),
            KeyCode::F(n) => format!("F{n}"),
            other => format!("{other:?}"),
        };
        match (self.ctrl, self.shift) {
            (true, _) => format!("Ctrl-{}", base.to_uppercase()),
            (false, true) => format!("Shift-{base}"),
            _ => base,
        }
    }
}

/// A status-bar hint: shown in order of `priority` (0 first) while they fit. `keys` overrides
/// the label made from the binding's first key (for pairs like ↑↓).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Hint {
    pub priority: u8,
    pub keys: Option<&'static str>,
    pub word: &'static str,
}

/// A hint labelled with the binding's first key.
pub const fn hint(priority: u8, word: &'static str) -> Option<Hint> {
    Some(Hint {
        priority,
        keys: None,
        word,
    })
}

/// A hint with its own key label.
pub const fn hint_keys(priority: u8, keys: &'static str, word: &'static str) -> Option<Hint> {
    Some(Hint {
        priority,
        keys: Some(keys),
        word,
    })
}

/// One row of a key table.
#[derive(Debug, Clone, Copy)]
pub struct Binding<A: 'static> {
    pub keys: &'static [Key],
    pub description: &'static str,
    pub action: A,
    pub hint: Option<Hint>,
    /// How the help writes the keys, when not by listing them ("1-6").
    pub label: Option<&'static str>,
}

/// A binding whose keys the help lists one by one.
pub const fn bind<A>(
    keys: &'static [Key],
    description: &'static str,
    action: A,
    hint: Option<Hint>,
) -> Binding<A> {
    Binding {
        keys,
        description,
        action,
        hint,
        label: None,
    }
}

/// A binding whose keys the help writes as `label`.
pub const fn bind_labelled<A>(
    keys: &'static [Key],
    label: &'static str,
    description: &'static str,
    action: A,
    hint: Option<Hint>,
) -> Binding<A> {
    let mut b = bind(keys, description, action, hint);
    b.label = Some(label);
    b
}

/// The keys of one component, under the heading the help gives them.
#[derive(Debug, Clone, Copy)]
pub struct KeyTable<A: 'static> {
    pub title: &'static str,
    pub bindings: &'static [Binding<A>],
}

/// One group of the help overlay: a heading and (keys, description) rows.
#[derive(Debug, Clone, PartialEq)]
pub struct HelpGroup {
    pub title: &'static str,
    pub rows: Vec<(String, &'static str)>,
}

impl<A: Copy> KeyTable<A> {
    /// The action of key event `ev` and the key of the binding that matched.
    pub fn lookup(&self, ev: &KeyEvent) -> Option<(A, Key)> {
        self.bindings.iter().find_map(|b| {
            b.keys
                .iter()
                .find(|k| k.matches(ev))
                .map(|k| (b.action, *k))
        })
    }

    /// The action of key event `ev`.
    pub fn action_for(&self, ev: &KeyEvent) -> Option<A> {
        self.lookup(ev).map(|(a, _)| a)
    }

    /// Status-bar hints ("q quit", "? help", …) in priority order.
    pub fn hints(&self) -> Vec<String> {
        let mut hs: Vec<(u8, String)> = self
            .bindings
            .iter()
            .filter_map(|b| {
                b.hint.map(|h| {
                    let keys = h.keys.map_or_else(|| b.keys[0].label(), str::to_string);
                    (h.priority, format!("{keys} {}", h.word))
                })
            })
            .collect();
        hs.sort_by_key(|(p, _)| *p);
        hs.into_iter().map(|(_, s)| s).collect()
    }

    /// The table as the help lists it: "↑ k" — every key of a binding — and its description.
    pub fn help(&self) -> HelpGroup {
        HelpGroup {
            title: self.title,
            rows: self
                .bindings
                .iter()
                .map(|b| {
                    let keys = b.label.map_or_else(
                        || b.keys.iter().map(Key::label).collect::<Vec<_>>().join(" "),
                        str::to_string,
                    );
                    (keys, b.description)
                })
                .collect(),
        }
    }
}

/// The status-bar line of `hints`: as many as fit in `width` columns, joined by " · ", after
/// one space.
pub fn hint_line(hints: Vec<String>, width: usize) -> String {
    let mut text = String::from(" ");
    for h in hints {
        let add = if text.len() > 1 {
            format!(" · {h}")
        } else {
            h
        };
        if text.chars().count() + add.chars().count() > width {
            break;
        }
        text.push_str(&add);
    }
    text
}

/// What a key does everywhere.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GlobalAction {
    Quit,
}

/// The keys that apply everywhere, before the focused component's.
pub const GLOBAL_KEYS: KeyTable<GlobalAction> = KeyTable {
    title: "everywhere",
    bindings: &[bind(&[ctrl('c')], "quit", GlobalAction::Quit, None)],
};
