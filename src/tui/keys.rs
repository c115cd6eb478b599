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
    /// The full-screen basin map (`B`).
    Basins,
    /// The full-screen bifurcation view (`D`, diagram).
    Bifurcation,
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
            Context::Basins => "basins of attraction (B)",
            Context::Bifurcation => "bifurcation view (D)",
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
    /// Show / hide the IHB periodic orbit on the phase portrait.
    ToggleOrbit,
    /// Compute the IHB orbit of the next subharmonic order (1, 2, 4, 8).
    CycleOrbitOrder,
    /// Open / close the analysis popup.
    ToggleAnalysis,
    /// Open / close the bifurcation view.
    Bifurcation,
    /// Bifurcation view: move the column cursor by 1 or 10 columns.
    CursorLeft,
    CursorRight,
    CursorLeftBig,
    CursorRightBig,
    /// Bifurcation view: double / halve the swept range and restart the sweep.
    WidenRange,
    NarrowRange,
    /// Bifurcation view: sweep again.
    Restart,
    /// Bifurcation view: show β or v.
    ToggleObservable,
    /// Enter in the input line or the picker.
    Confirm,
    /// Backspace in the input line.
    DeleteChar,
    /// Move up / down in the help or the picker.
    Up,
    Down,
    /// Open / close the full-screen basin map.
    ToggleBasins,
    /// Move the basin-map cursor by (dβ, dv) display pixels.
    BasinsMove(i8, i8),
    /// Start the live panes from the cell under the cursor.
    BasinsStart,
    /// Zoom in ×2 around the cursor / out ×2 / back to the full window.
    BasinsZoomIn,
    BasinsZoomOut,
    BasinsZoomFull,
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
        description: "close the analysis popup, else dismiss the message",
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
        context: C::Dashboard,
        keys: &[ch('B')],
        description: "basins of attraction of the current parameters (full screen)",
        action: A::ToggleBasins,
        hint: hint(14, "basins"),
    },
    Binding {
        context: C::Basins,
        keys: &[key(KeyCode::Esc), ch('B')],
        description: "back to the dashboard",
        action: A::ToggleBasins,
        hint: hint_keys(0, "Esc", "back"),
    },
    Binding {
        context: C::Basins,
        keys: &[ch('q')],
        description: "quit",
        action: A::Quit,
        hint: hint(1, "quit"),
    },
    Binding {
        context: C::Basins,
        keys: &[key(KeyCode::Left), ch('h')],
        description: "cursor left (smaller β)",
        action: A::BasinsMove(-1, 0),
        hint: hint_keys(2, "←↑↓→", "cursor"),
    },
    Binding {
        context: C::Basins,
        keys: &[key(KeyCode::Right), ch('l')],
        description: "cursor right (larger β)",
        action: A::BasinsMove(1, 0),
        hint: None,
    },
    Binding {
        context: C::Basins,
        keys: &[key(KeyCode::Up), ch('k')],
        description: "cursor up (larger v)",
        action: A::BasinsMove(0, 1),
        hint: None,
    },
    Binding {
        context: C::Basins,
        keys: &[key(KeyCode::Down), ch('j')],
        description: "cursor down (smaller v)",
        action: A::BasinsMove(0, -1),
        hint: None,
    },
    Binding {
        context: C::Basins,
        keys: &[shift(KeyCode::Left), ch('H')],
        description: "cursor 8 pixels left",
        action: A::BasinsMove(-8, 0),
        hint: None,
    },
    Binding {
        context: C::Basins,
        keys: &[shift(KeyCode::Right), ch('L')],
        description: "cursor 8 pixels right",
        action: A::BasinsMove(8, 0),
        hint: None,
    },
    Binding {
        context: C::Basins,
        keys: &[shift(KeyCode::Up), ch('K')],
        description: "cursor 8 pixels up",
        action: A::BasinsMove(0, 8),
        hint: None,
    },
    Binding {
        context: C::Basins,
        keys: &[shift(KeyCode::Down), ch('J')],
        description: "cursor 8 pixels down",
        action: A::BasinsMove(0, -8),
        hint: None,
    },
    Binding {
        context: C::Basins,
        keys: &[key(KeyCode::Enter)],
        description: "start the live panes from the cell under the cursor (parameters kept)",
        action: A::BasinsStart,
        hint: hint(3, "start here"),
    },
    Binding {
        context: C::Basins,
        keys: &[ch('+'), ch('=')],
        description: "zoom in ×2 around the cursor (recomputed at full resolution)",
        action: A::BasinsZoomIn,
        hint: hint_keys(4, "+-", "zoom"),
    },
    Binding {
        context: C::Basins,
        keys: &[ch('-')],
        description: "zoom out ×2",
        action: A::BasinsZoomOut,
        hint: None,
    },
    Binding {
        context: C::Basins,
        keys: &[ch('0')],
        description: "back to the full window",
        action: A::BasinsZoomFull,
        hint: hint(5, "full"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('o')],
        description: "show / hide the IHB periodic orbit as ○ on the phase portrait",
        action: A::ToggleOrbit,
        hint: hint(14, "IHB orbit"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('O')],
        description: "IHB orbit of the next order q = 1, 2, 4, 8 (o: the period seen)",
        action: A::CycleOrbitOrder,
        hint: None,
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('a')],
        description: "analysis: equilibria, stability, −aρ², ρ*, Melnikov γ_crit",
        action: A::ToggleAnalysis,
        hint: hint(15, "analysis"),
    },
    Binding {
        context: C::Dashboard,
        keys: &[ch('D')],
        description: "bifurcation view: sweep the selected parameter around its value",
        action: A::Bifurcation,
        hint: hint(14, "bifurcation"),
    },
    Binding {
        context: C::Bifurcation,
        keys: &[ch('D'), key(KeyCode::Esc)],
        description: "back to the dashboard (stops the sweep)",
        action: A::Bifurcation,
        hint: hint_keys(1, "B/Esc", "back"),
    },
    Binding {
        context: C::Bifurcation,
        keys: &[key(KeyCode::Left), ch('h')],
        description: "move the column cursor left",
        action: A::CursorLeft,
        hint: hint_keys(2, "←→", "cursor"),
    },
    Binding {
        context: C::Bifurcation,
        keys: &[key(KeyCode::Right), ch('l')],
        description: "move the column cursor right",
        action: A::CursorRight,
        hint: None,
    },
    Binding {
        context: C::Bifurcation,
        keys: &[shift(KeyCode::Left), ch('H')],
        description: "move the cursor 10 columns left",
        action: A::CursorLeftBig,
        hint: None,
    },
    Binding {
        context: C::Bifurcation,
        keys: &[shift(KeyCode::Right), ch('L')],
        description: "move the cursor 10 columns right",
        action: A::CursorRightBig,
        hint: None,
    },
    Binding {
        context: C::Bifurcation,
        keys: &[key(KeyCode::Enter)],
        description: "jump the live panes to the cursor's value (back to the dashboard)",
        action: A::Confirm,
        hint: hint(3, "jump"),
    },
    Binding {
        context: C::Bifurcation,
        keys: &[ch('+'), ch('=')],
        description: "widen the range 2× and sweep again",
        action: A::WidenRange,
        hint: hint_keys(4, "+-", "range"),
    },
    Binding {
        context: C::Bifurcation,
        keys: &[ch('-')],
        description: "narrow the range 2× and sweep again",
        action: A::NarrowRange,
        hint: None,
    },
    Binding {
        context: C::Bifurcation,
        keys: &[ch('o')],
        description: "show β (wrapped) or v on the section",
        action: A::ToggleObservable,
        hint: hint(5, "β/v"),
    },
    Binding {
        context: C::Bifurcation,
        keys: &[ch('r')],
        description: "sweep again",
        action: A::Restart,
        hint: hint(6, "restart"),
    },
    Binding {
        context: C::Bifurcation,
        keys: &[ch('q')],
        description: "quit",
        action: A::Quit,
        hint: hint(0, "quit"),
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
pub const CONTEXTS: [Context; 7] = [
    Context::Dashboard,
    Context::Basins,
    Context::Bifurcation,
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

/// Status-bar hints of the dashboard ("q quit", "? help", …) in priority order.
pub fn hints() -> Vec<String> {
    hints_for(Context::Dashboard)
}

/// Status-bar hints of `context` in priority order.
pub fn hints_for(context: Context) -> Vec<String> {
    let mut hs: Vec<(u8, String)> = KEYMAP
        .iter()
        .filter(|b| b.context == context)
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
        for ctx in CONTEXTS {
            let mut seen = Vec::new();
            for b in KEYMAP.iter().filter(|b| b.context == ctx) {
                for k in b.keys {
                    assert!(!seen.contains(k), "{k:?} bound twice in {ctx:?}");
                    seen.push(*k);
                }
            }
        }
    }
}
