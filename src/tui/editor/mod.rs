//! The parameter editor: the model parameters being integrated and the control scheme with its
//! parameters, the selection, the step of each parameter and the line a value is typed into.
//! Keys reach it as [`EditorAction`]s (from the dashboard's table) and through [`INPUT_KEYS`]
//! while typing; every change is checked on a copy first, so a bad value changes nothing and says
//! why. What the rest of the dashboard must do about a change comes back as an [`Edit`].
//!
//! The order of the parameters, the step ladder and their symbols come from the parameter
//! registry and are read here, and only here ([`PARAM_ORDER`], [`STEP_LADDER`], [`symbol`]),
//! with the number formatting ([`fmt_value`], [`tidy`]).
//! The control parameters are in `editor/control.rs`, the drawing in `editor/panel.rs`.

mod control;
mod panel;

use std::collections::BTreeMap;

use ratatui::crossterm::event::KeyCode;

use crate::control::ControlSpec;
use crate::integrate::{check_step, Section};
use crate::model::{Model, Params};
use crate::preset::Preset;
use crate::registry::{self, ModelParam, RunParam};
use crate::tui::keys::{bind, hint, key, KeyTable};
use crate::tui::message::MessageLine;
use crate::tui::protocol::ControlStatus;
use crate::tui::speed::Speed;
use crate::tui::worker::SETTLE_PERIODS;

/// The parameters in the order the panel lists them ([`registry::PANEL_ORDER`]).
pub const PARAM_ORDER: [&str; 12] = registry::model_names(registry::PANEL_ORDER);

/// The start state, listed below the model parameters: β0 and v0 (the registry's run
/// entries). Changing one starts a new trajectory from (β0, v0).
pub const START_ROWS: [RunParam; 2] = [RunParam::Beta0, RunParam::V0];

/// Rows of the panel's parameter list: the model parameters, then the start state.
pub const ROWS: usize = PARAM_ORDER.len() + START_ROWS.len();

/// The name of row `i` of the parameter list.
pub fn row_name(i: usize) -> &'static str {
    match i.checked_sub(PARAM_ORDER.len()) {
        None => PARAM_ORDER[i],
        Some(j) => START_ROWS[j].entry().name,
    }
}

/// Step sizes `[` and `]` move through.
pub use crate::registry::STEP_LADDER;

/// The symbol of a parameter as the panel writes it (η_s run on to ηs).
pub fn symbol(name: &str) -> String {
    let entry = ModelParam::parse(name)
        .map(ModelParam::entry)
        .or_else(|| RunParam::parse(name).map(RunParam::entry));
    entry.map_or_else(|| "?".into(), |e| e.compact_symbol())
}

/// Keep 10 significant decimals: 2.1 + 0.01 shows and saves as 2.11, not 2.1100000000000003.
pub fn tidy(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let digits = 10 - x.abs().log10().floor() as i32;
    if !(0..=300).contains(&digits) {
        return x;
    }
    format!("{x:.*}", digits as usize).parse().unwrap_or(x)
}

/// Trim a float for display: up to 6 decimals, no trailing zeros.
pub fn fmt_value(x: f64) -> String {
    if x != 0.0 && (x.abs() >= 1e6 || x.abs() < 1e-4) {
        return format!("{x:.3e}");
    }
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// What the dashboard's editing keys ask of the editor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EditorAction {
    SelectPrev,
    SelectNext,
    Decrease,
    Increase,
    DecreaseBig,
    IncreaseBig,
    StepSmaller,
    StepLarger,
    /// Control scheme 1–6.
    Scheme(u8),
    /// Switch the selected control scheme on or off.
    ToggleControl,
}

/// Keys of the typing line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputAction {
    Confirm,
    DeleteChar,
    Cancel,
}

/// The typing line's keys (any other character is typed, if it can be part of a value).
pub const INPUT_KEYS: KeyTable<InputAction> = KeyTable {
    title: "typing a value (Enter on a parameter)",
    bindings: &[
        bind(
            &[key(KeyCode::Enter)],
            "apply the typed value (checked first)",
            InputAction::Confirm,
            hint(0, "apply"),
        ),
        bind(
            &[key(KeyCode::Backspace)],
            "delete the last character",
            InputAction::DeleteChar,
            None,
        ),
        bind(
            &[key(KeyCode::Esc)],
            "cancel",
            InputAction::Cancel,
            hint(1, "cancel"),
        ),
    ],
};

/// What the rest of the dashboard must do after an edit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Edit {
    /// Nothing (the message says what happened, if anything).
    None,
    /// The model parameters were set (to valid values, possibly the same ones).
    Params,
    /// The control the worker should run changed ([`ParamEditor::effective_control`]).
    Control,
    /// The start state (β0, v0) was set: a new trajectory from [`ParamEditor::start`].
    Start,
}

/// What the panel shows besides the editor's own state.
#[derive(Debug, Clone)]
pub struct PanelInfo<'a> {
    /// The preset loaded (its parameters mark the changed ones; its name, x0, steps).
    pub preset: &'a Preset,
    /// Ts of the current parameters.
    pub section_period: f64,
    pub speed: Speed,
    /// The control as the worker last reported it.
    pub control_status: Option<&'a ControlStatus>,
    /// The attractor summary for the rows the parameters leave free (may be empty).
    pub summary: Vec<String>,
}

/// The editor's state.
#[derive(Debug, Clone)]
pub struct ParamEditor {
    /// The parameters being integrated.
    params: Params,
    /// The state (β0, v0) the current trajectory started from.
    start: [f64; 2],
    /// Row of the parameter list ([`row_name`]).
    selected: usize,
    /// Index into [`STEP_LADDER`] for each row of the parameter list.
    steps: [usize; ROWS],
    /// The value being typed.
    typing: Option<String>,
    /// The selected control scheme with every scheme's parameters (its `scheme` is the
    /// selected one, on or off).
    control: ControlSpec,
    /// Whether the selected scheme is switched on (`t`).
    control_on: bool,
    /// Index into [`ParamEditor::control_keys`] when a control parameter is selected instead
    /// of a model parameter.
    control_selected: Option<usize>,
    /// Step-ladder index of each control parameter edited so far.
    control_steps: BTreeMap<&'static str, usize>,
    /// The preset's section and RK4 steps per period: the grid a delay is checked on.
    grid: (Section, usize),
}

impl ParamEditor {
    /// The editor on `preset`'s parameters and control.
    pub fn new(preset: &Preset) -> Self {
        ParamEditor {
            params: preset.params,
            start: preset.x0,
            selected: 0,
            steps: std::array::from_fn(|i| {
                let name = row_name(i);
                ModelParam::parse(name)
                    .map(ModelParam::entry)
                    .or_else(|| RunParam::parse(name).map(RunParam::entry))
                    .map_or(0, |e| e.default_rung())
            }),
            typing: None,
            control: preset.control.clone(),
            control_on: preset.control.is_active(),
            control_selected: None,
            control_steps: BTreeMap::new(),
            grid: (preset.run.section, preset.run.steps_per_period),
        }
    }

    /// Take the parameters and the control of a freshly loaded preset (selection and steps
    /// kept).
    pub fn load(&mut self, preset: &Preset) {
        self.params = preset.params;
        self.start = preset.x0;
        self.grid = (preset.run.section, preset.run.steps_per_period);
        self.load_control(&preset.control);
    }

    /// The parameters being integrated.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The state (β0, v0) the current trajectory started from.
    pub fn start(&self) -> [f64; 2] {
        self.start
    }

    /// A new trajectory was started from `x` (a reset, the basin view's Enter, a click).
    pub fn set_start(&mut self, x: [f64; 2]) {
        self.start = x;
    }

    /// Name of the selected row: a model parameter, `beta0` or `v0`.
    pub fn selected_name(&self) -> &'static str {
        row_name(self.selected)
    }

    /// The value of row `name`: a model parameter or a start coordinate.
    pub fn value(&self, name: &str) -> Option<f64> {
        match START_ROWS.iter().position(|r| r.entry().name == name) {
            Some(j) => Some(self.start[j]),
            None => self.params.get(name),
        }
    }

    /// Step of the selected model parameter.
    pub fn selected_step(&self) -> f64 {
        STEP_LADDER[self.steps[self.selected]]
    }

    /// Select model parameter `name` (the bifurcation view's Enter).
    pub fn select_param(&mut self, name: &str) {
        if let Some(i) = (0..ROWS).position(|i| row_name(i) == name) {
            self.selected = i;
        }
    }

    /// The value being typed, while typing.
    pub fn typing(&self) -> Option<&str> {
        self.typing.as_deref()
    }

    /// Start typing a value for the selection.
    pub fn start_typing(&mut self) {
        self.typing = Some(String::new());
    }

    /// Stop typing (Esc, or the value was applied).
    pub fn stop_typing(&mut self) {
        self.typing = None;
    }

    /// Type `c` if it can be part of a value (control parameters also take words:
    /// tau_d = 2T, target = orbit, orbit_set = gamma=1.9).
    pub fn type_char(&mut self, c: char) {
        let words = self.control_selected.is_some();
        if let Some(buffer) = &mut self.typing {
            if c.is_ascii_digit()
                || matches!(c, '.' | '-' | '+' | 'e' | 'E')
                || (words && (c.is_ascii_alphanumeric() || matches!(c, '=' | ',' | '_')))
            {
                buffer.push(c);
            }
        }
    }

    /// Backspace while typing.
    pub fn delete_char(&mut self) {
        if let Some(buffer) = &mut self.typing {
            buffer.pop();
        }
    }

    /// Enter while typing: apply the typed text (checked first); typing ends when it applied.
    pub fn commit_typed(&mut self, msg: &mut MessageLine) -> Edit {
        let Some(text) = self.typing.clone() else {
            return Edit::None;
        };
        if self.control_selected.is_some() {
            return self.commit_control_typed(&text, msg);
        }
        let name = self.selected_name();
        match text.trim().parse::<f64>() {
            Ok(v) => {
                let edit = self.set_param(name, v, msg);
                // applied (or the value it already had): typing ends
                if self.value(name) == Some(v) {
                    self.typing = None;
                }
                edit
            }
            Err(_) => {
                msg.error(format!(
                    "'{}' is not a number; type a value for {name} (e.g. 2.05) or Esc",
                    text.trim()
                ));
                Edit::None
            }
        }
    }

    /// Validate and apply `name = value`; an invalid value changes nothing and says why.
    pub fn set_param(&mut self, name: &str, value: f64, msg: &mut MessageLine) -> Edit {
        if let Some(j) = START_ROWS.iter().position(|r| r.entry().name == name) {
            return self.set_start_row(j, value, msg);
        }
        let mut candidate = self.params;
        match candidate.get_mut(name) {
            Some(slot) => *slot = value,
            None => {
                msg.error(format!("unknown parameter '{name}'"));
                return Edit::None;
            }
        }
        let (section, steps_per_period) = self.grid;
        let checked = candidate
            .validate()
            .and_then(|()| check_step(&Model::new(candidate)?, section, steps_per_period))
            .and_then(|()| self.check_control(&self.effective_control(), &candidate));
        if let Err(e) = checked {
            msg.error(format!("{e}; nothing changed"));
            return Edit::None;
        }
        self.params = candidate;
        msg.info(format!(
            "{name} = {} · the section and the exponents restart after {SETTLE_PERIODS} periods",
            fmt_value(value),
        ));
        Edit::Params
    }

    /// Set β0 (`j` = 0) or v0 (1) by the registry's rule; a new trajectory starts from there.
    fn set_start_row(&mut self, j: usize, value: f64, msg: &mut MessageLine) -> Edit {
        if let Err(e) = START_ROWS[j].entry().check(value) {
            msg.error(format!("{e}; nothing changed"));
            return Edit::None;
        }
        self.start[j] = value;
        msg.info(format!(
            "a new trajectory from β0 = {}, v0 = {}",
            fmt_value(self.start[0]),
            fmt_value(self.start[1])
        ));
        Edit::Start
    }

    /// Handle an editing key; `tau` is the live τ (a control armed for later says from when).
    pub fn action(&mut self, action: EditorAction, tau: f64, msg: &mut MessageLine) -> Edit {
        if let Some(edit) = self.control_action(action, tau, msg) {
            return edit;
        }
        match action {
            EditorAction::Decrease => self.nudge(-1.0, msg),
            EditorAction::Increase => self.nudge(1.0, msg),
            EditorAction::DecreaseBig => self.nudge(-10.0, msg),
            EditorAction::IncreaseBig => self.nudge(10.0, msg),
            EditorAction::StepSmaller => self.move_step(-1, msg),
            EditorAction::StepLarger => self.move_step(1, msg),
            _ => Edit::None,
        }
    }

    /// Change the selected parameter by `steps` steps.
    fn nudge(&mut self, steps: f64, msg: &mut MessageLine) -> Edit {
        let name = self.selected_name();
        let old = self.value(name).unwrap_or(f64::NAN);
        self.set_param(name, tidy(old + steps * self.selected_step()), msg)
    }

    /// `[` / `]`: move the selected parameter's step one rung down or up the ladder.
    fn move_step(&mut self, rungs: isize, msg: &mut MessageLine) -> Edit {
        let s = &mut self.steps[self.selected];
        *s = s.saturating_add_signed(rungs).min(STEP_LADDER.len() - 1);
        msg.info(format!(
            "{} step {}",
            self.selected_name(),
            fmt_value(self.selected_step())
        ));
        Edit::None
    }

    /// "gamma 2.1 -> 2.11" for every parameter that differs from `from`.
    pub fn changes_from(&self, from: &Params) -> Vec<String> {
        PARAM_ORDER
            .iter()
            .filter_map(|n| {
                let (a, b) = (from.get(n)?, self.params.get(n)?);
                (a != b).then(|| format!("{n} {} -> {}", fmt_value(a), fmt_value(b)))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tidy_removes_float_noise() {
        assert_eq!(tidy(2.1 + 0.01), 2.11);
        assert_eq!(tidy(0.1 + 0.2), 0.3);
        assert_eq!(tidy(-1e-7 + 1e-7), 0.0);
        assert_eq!(fmt_value(2.0200000000000005), "2.02");
        assert_eq!(fmt_value(-0.0), "0");
    }
}
