//! The keymap: one table of (context, keys, description, action, status-bar hint). The key
//! handler looks actions up in it, the `?` overlay lists it and the status bar takes its hints
//! from it, so the three never disagree.

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// Where a binding applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Context {
    /// Everywhere, before anything else.
    Global,
    /// The dashboard itself (no overlay open).
    Dashboard,
    /// Typing an exact parameter value.
    Input,
    /// The help overlay.
    Help,
    /// The preset picker.
    Picker,
}

impl Context {
    /// Heading of the group in the help overlay.
    pub fn title(self) -> &'static str {
        match self {
            Context::Global => "everywhere",
            Context::Dashboard => "dashboard",
            Context::Input => "typing a value (Enter on a parameter)",
            Context::Help => "this help",
            Context::Picker => "preset picker (p)",
        }
    }
}

/// What a key does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    Quit,
    /// Close the overlay / cancel typing / dismiss the message.
    Cancel,
    SelectPrev,
    SelectNext,
    Decrease,
    Increase,
    DecreaseBig,
    IncreaseBig,
    StepSmaller,
    StepLarger,
    EditValue,
    TogglePause,
    Reset,
    Clear,
    NextPreset,
    PrevPreset,
    PresetPicker,
    /// Control scheme 1–6.
    ControlScheme(u8),
    /// Switch the selected control scheme on or off.
    ToggleControl,
    Save,
    Faster,
    Slower,
    Help,
    ToggleHistory,
    /// Enter in the input line or the picker.
    Confirm,
    /// Backspace in the input line.
    DeleteChar,
    /// Move up / down in the help or the picker.
    Up,
    Down,
}

/// A key: its code, whether Ctrl is held and, for non-character keys, whether Shift is held
/// (for characters the case already says it: `H` is Shift-h).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key {
    pub code: KeyCode,
    pub ctrl: bool,
    pub shift: bool,
}

const fn ch(c: char) -> Key {
    Key {
        code: KeyCode::Char(c),
        ctrl: false,
        shift: false,
    }
}

const fn ctrl(c: char) -> Key {
    Key {
        code: KeyCode::Char(c),
        ctrl: true,
        shift: false,
    }
}

const fn key(code: KeyCode) -> Key {
    Key {
        code,
        ctrl: false,
        shift: false,
    }
}

const fn shift(code: KeyCode) -> Key {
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

/// One row of the keymap.
#[derive(Debug, Clone, Copy)]
pub struct Binding {
    pub context: Context,
    pub keys: &'static [Key],
    pub description: &'static str,
    pub action: Action,
    pub hint: Option<Hint>,
}

const fn hint(priority: u8, word: &'static str) -> Option<Hint> {
    Some(Hint {
        priority,
        keys: None,
        word,
    })
}

const fn hint_keys(priority: u8, keys: &'static str, word: &'static str) -> Option<Hint> {
    Some(Hint {
        priority,
        keys: Some(keys),
        word,
    })
}

use Action as A;
use Context as C;

/// Every key the dashboard knows.
pub const KEYMAP: &[Binding] = &[
    Binding {
        context: C::Global,
        keys: &[ctrl('c')],
        description: "quit",
        action: A::Quit,
        hint: None,
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('q')],
        description: "quit",
        action: A::Quit,
        hint: hint(0, "quit"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('?')],
        description: "show this help",
        action: A::Help,
        hint: hint(1, "help"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[key(KeyCode::Esc)],
        description: "dismiss the message",
        action: A::Cancel,
        hint: None,
    },
    Binding {
        context: C::Dashboard,
        keys: &[key(KeyCode::Up), ch('k')],
        description: "select the previous parameter",
        action: A::SelectPrev,
        hint: hint_keys(3, "↑↓", "select"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[key(KeyCode::Down), ch('j')],
        description: "select the next parameter",
        action: A::SelectNext,
        hint: None,
    },
    Binding {
        context: C::Dashboard,
        keys: &[key(KeyCode::Left), ch('h')],
        description: "decrease the selected parameter by its step",
        action: A::Decrease,
        hint: hint_keys(4, "←→", "adjust"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[key(KeyCode::Right), ch('l')],
        description: "increase the selected parameter by its step",
        action: A::Increase,
        hint: None,
    },
    Binding {
        context: C::Dashboard,
        keys: &[shift(KeyCode::Left), ch('H')],
        description: "decrease by 10 steps",
        action: A::DecreaseBig,
        hint: None,
    },
    Binding {
        context: C::Dashboard,
        keys: &[shift(KeyCode::Right), ch('L')],
        description: "increase by 10 steps",
        action: A::IncreaseBig,
        hint: None,
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('[')],
        description: "make the step 10× smaller",
        action: A::StepSmaller,
        hint: hint_keys(8, "[]", "step"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch(']')],
        description: "make the step 10× larger",
        action: A::StepLarger,
        hint: None,
    },
    Binding {
        context: C::Dashboard,
        keys: &[key(KeyCode::Enter)],
        description: "type an exact value for the selected parameter",
        action: A::EditValue,
        hint: hint(5, "type"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch(' ')],
        description: "pause / resume the integration",
        action: A::TogglePause,
        hint: hint(2, "pause"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('r')],
        description: "reset the state to the preset's initial condition",
        action: A::Reset,
        hint: hint(9, "reset"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('c')],
        description: "clear the Poincaré points and the Lyapunov estimates",
        action: A::Clear,
        hint: hint(10, "clear"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('n')],
        description: "next preset",
        action: A::NextPreset,
        hint: hint_keys(7, "n/N", "preset"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('N')],
        description: "previous preset",
        action: A::PrevPreset,
        hint: None,
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('p')],
        description: "pick a preset from a list",
        action: A::PresetPicker,
        hint: hint(12, "presets"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('1'), ch('2'), ch('3'), ch('4'), ch('5'), ch('6')],
        description: "scheme 1 none 2 torque 3 periodic 4 delayed 5 adaptive 6 sliding",
        action: A::ControlScheme(0),
        hint: hint_keys(14, "1-6", "control"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('t')],
        description: "switch the selected control scheme on/off",
        action: A::ToggleControl,
        hint: None,
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('s')],
        description: "save the parameters to ./<preset>-saved.toml (never overwrites)",
        action: A::Save,
        hint: hint(11, "save"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('+'), ch('=')],
        description: "faster (periods per second, up to as fast as possible)",
        action: A::Faster,
        hint: hint_keys(6, "+-", "speed"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('-')],
        description: "slower",
        action: A::Slower,
        hint: None,
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('b')],
        description: "show / hide the time history β(τ)",
        action: A::ToggleHistory,
        hint: hint(13, "β(τ)"),
    },
    Binding {
        context: C::Input,
        keys: &[key(KeyCode::Enter)],
        description: "apply the typed value (checked first)",
        action: A::Confirm,
        hint: None,
    },
    Binding {
        context: C::Input,
        keys: &[key(KeyCode::Backspace)],
        description: "delete the last character",
        action: A::DeleteChar,
        hint: None,
    },
    Binding {
        context: C::Input,
        keys: &[key(KeyCode::Esc)],
        description: "cancel",
        action: A::Cancel,
        hint: None,
    },
    Binding {
        context: C::Help,
        keys: &[key(KeyCode::Up), ch('k')],
        description: "scroll up",
        action: A::Up,
        hint: None,
    },
    Binding {
        context: C::Help,
        keys: &[key(KeyCode::Down), ch('j')],
        description: "scroll down",
        action: A::Down,
        hint: None,
    },
    Binding {
        context: C::Help,
        keys: &[key(KeyCode::Esc), ch('?')],
        description: "close the help",
        action: A::Cancel,
        hint: None,
    },
    Binding {
        context: C::Help,
        keys: &[ch('q')],
        description: "quit",
        action: A::Quit,
        hint: None,
    },
    Binding {
        context: C::Picker,
        keys: &[key(KeyCode::Up), ch('k')],
        description: "previous preset",
        action: A::Up,
        hint: None,
    },
    Binding {
        context: C::Picker,
        keys: &[key(KeyCode::Down), ch('j')],
        description: "next preset",
        action: A::Down,
        hint: None,
    },
    Binding {
        context: C::Picker,
        keys: &[key(KeyCode::Enter)],
        description: "load the highlighted preset",
        action: A::Confirm,
        hint: None,
    },
    Binding {
        context: C::Picker,
        keys: &[key(KeyCode::Esc)],
        description: "close the picker",
        action: A::Cancel,
        hint: None,
    },
    Binding {
        context: C::Picker,
        keys: &[ch('q')],
        description: "quit",
        action: A::Quit,
        hint: None,
    },
];

/// The groups in the order the help overlay shows them.
pub const CONTEXTS: [Context; 5] = [
    Context::Dashboard,
    Context::Global,
    Context::Input,
    Context::Picker,
    Context::Help,
];

/// The action of key event `ev` in `context` (global bindings first). Control-scheme keys
/// carry their digit.
pub fn action_for(context: Context, ev: &KeyEvent) -> Option<Action> {
    for ctx in [Context::Global, context] {
        for b in KEYMAP.iter().filter(|b| b.context == ctx) {
            if let Some(k) = b.keys.iter().find(|k| k.matches(ev)) {
                return Some(match (b.action, k.code) {
                    (Action::ControlScheme(_), KeyCode::Char(c)) => {
                        Action::ControlScheme(c.to_digit(10).unwrap_or(0) as u8)
                    }
                    (a, _) => a,
                });
            }
        }
    }
    None
}

/// "↑ k" — every key of a binding as the help shows it.
pub fn keys_label(b: &Binding) -> String {
    if matches!(b.action, Action::ControlScheme(_)) {
        return "1-6".into();
    }
    b.keys.iter().map(Key::label).collect::<Vec<_>>().join(" ")
}

/// Status-bar hints ("q quit", "? help", …) in priority order.
pub fn hints() -> Vec<String> {
    let mut hs: Vec<(u8, String)> = KEYMAP
        .iter()
        .filter(|b| b.context == Context::Dashboard)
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

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(code: KeyCode, m: KeyModifiers) -> KeyEvent {
        KeyEvent::new(code, m)
    }

    #[test]
    fn ctrl_c_quits_but_c_clears() {
        let c = ev(KeyCode::Char('c'), KeyModifiers::NONE);
        let cc = ev(KeyCode::Char('c'), KeyModifiers::CONTROL);
        assert_eq!(action_for(Context::Dashboard, &c), Some(Action::Clear));
        assert_eq!(action_for(Context::Dashboard, &cc), Some(Action::Quit));
        assert_eq!(action_for(Context::Input, &cc), Some(Action::Quit));
    }

    #[test]
    fn shift_arrows_and_capitals_take_big_steps() {
        let sl = ev(KeyCode::Left, KeyModifiers::SHIFT);
        let cap = ev(KeyCode::Char('L'), KeyModifiers::SHIFT);
        assert_eq!(
            action_for(Context::Dashboard, &sl),
            Some(Action::DecreaseBig)
        );
        assert_eq!(
            action_for(Context::Dashboard, &cap),
            Some(Action::IncreaseBig)
        );
        let l = ev(KeyCode::Left, KeyModifiers::NONE);
        assert_eq!(action_for(Context::Dashboard, &l), Some(Action::Decrease));
    }

    #[test]
    fn every_dashboard_key_is_bound_once() {
        let mut seen = Vec::new();
        for b in KEYMAP.iter().filter(|b| b.context == Context::Dashboard) {
            for k in b.keys {
                assert!(!seen.contains(k), "{k:?} bound twice");
                seen.push(*k);
            }
        }
    }
}
