//! The editor's chaos-control part (docs/model.md §5): `1`–`6` select a scheme, `t` switches it
//! on and off, and the active scheme's parameters (from [`ControlSpec::entries`]) sit below the
//! model parameters in the panel, selected and edited with the same keys. Every change is
//! checked on a copy first ([`ControlSpec::set`] for the key's own rule, then
//! [`ControlSpec::validate_on`] for the rules between keys and the delay on the RK4 grid, so
//! that a delay whose history would not fit is refused here): a bad value changes nothing and
//! says why.

use super::{fmt_value, tidy, Edit, EditorAction, ParamEditor, ROWS, STEP_LADDER};
use crate::control::{AdaptedParam, ControlSpec, Delay, Difference, SchemeKind, TargetKind};
use crate::error::Result;
use crate::integrate::Rk4;
use crate::model::{Model, Params};
use crate::registry::{rung_of, ControlParam, DEFAULT_STEP};
use crate::tui::message::MessageLine;
use crate::tui::protocol::ControlStatus;
use crate::tui::worker::SETTLE_PERIODS;

/// The step-ladder rung control key `key` starts at (its registry step).
fn default_rung(key: &str) -> usize {
    ControlParam::parse(key).map_or(rung_of(DEFAULT_STEP), |p| p.entry().default_rung())
}

impl ParamEditor {
    /// The selected control scheme with every scheme's parameters.
    pub fn control(&self) -> &ControlSpec {
        &self.control
    }

    /// Whether the selected scheme is switched on.
    pub fn control_on(&self) -> bool {
        self.control_on
    }

    /// The editable keys of the selected scheme, in the panel's order (`start` first).
    pub fn control_keys(&self) -> Vec<&'static str> {
        self.control
            .entries()
            .into_iter()
            .map(|(k, _)| k)
            .filter(|k| *k != "scheme")
            .collect()
    }

    /// Index into [`ParamEditor::control_keys`] of the selection, if a control parameter is
    /// selected.
    pub fn control_selected(&self) -> Option<usize> {
        self.control_selected
    }

    /// The selected control key, if a control parameter is selected.
    pub fn selected_control_key(&self) -> Option<&'static str> {
        self.control_selected
            .and_then(|i| self.control_keys().get(i).copied())
    }

    /// The name shown for the selection (model parameter or `control.KEY`).
    pub fn selected_label(&self) -> String {
        match self.selected_control_key() {
            Some(k) => format!("control.{k}"),
            None => self.selected_name().to_string(),
        }
    }

    /// Step of control key `key`.
    pub fn control_step(&self, key: &str) -> f64 {
        STEP_LADDER[self
            .control_steps
            .get(key)
            .copied()
            .unwrap_or_else(|| default_rung(key))]
    }

    /// The spec the worker runs: the selected scheme when on, none when off.
    pub fn effective_control(&self) -> ControlSpec {
        let mut spec = self.control.clone();
        if !self.control_on {
            spec.scheme = SchemeKind::None;
        }
        spec
    }

    /// "on", "off" or "armed, on at τ ≥ start", from the worker's `status`.
    pub fn control_state_word(&self, status: Option<&ControlStatus>) -> String {
        if !self.control_on {
            return "off".into();
        }
        match status {
            Some(s) if s.on => "on".into(),
            Some(_) => format!("armed, on at τ ≥ {}", fmt_value(self.control.start)),
            None => "on".into(),
        }
    }

    /// Whether the worker could run `spec` at `params`: its rules ([`ControlSpec::validate_on`]),
    /// the delay checked on the grid of the preset's section and steps per period.
    pub(super) fn check_control(&self, spec: &ControlSpec, params: &Params) -> Result<()> {
        let (section, steps_per_period) = self.grid;
        let rk = Rk4::new(Model::new(*params)?, section, steps_per_period, 0.0);
        spec.validate_on(&rk)
    }

    /// Take the control of a freshly loaded preset (on when it has one).
    pub(super) fn load_control(&mut self, spec: &ControlSpec) {
        self.control = spec.clone();
        self.control_on = spec.is_active();
        self.control_selected = None;
    }

    /// Handle `action` if it concerns the control (scheme keys, the selection across model and
    /// control parameters, or a control parameter selected); None to let the model-parameter
    /// handling have it.
    pub(super) fn control_action(
        &mut self,
        action: EditorAction,
        tau: f64,
        msg: &mut MessageLine,
    ) -> Option<Edit> {
        let n_model = ROWS;
        let n_control = self.control_keys().len();
        let total = n_model + n_control;
        // position in the combined list: model parameters, then control parameters
        let at = self.control_selected.map_or(self.selected, |i| n_model + i);
        let select = |editor: &mut ParamEditor, pos: usize| {
            if pos < n_model {
                editor.selected = pos;
                editor.control_selected = None;
            } else {
                editor.control_selected = Some(pos - n_model);
            }
            Edit::None
        };
        Some(match action {
            EditorAction::Scheme(d) => self.select_scheme(d, tau, msg),
            EditorAction::ToggleControl => self.toggle_control(msg),
            EditorAction::SelectNext => select(self, (at + 1) % total),
            EditorAction::SelectPrev => select(self, (at + total - 1) % total),
            _ => {
                let key = self.selected_control_key()?;
                match action {
                    EditorAction::Decrease => self.nudge_control(key, -1.0, msg),
                    EditorAction::Increase => self.nudge_control(key, 1.0, msg),
                    EditorAction::DecreaseBig => self.nudge_control(key, -10.0, msg),
                    EditorAction::IncreaseBig => self.nudge_control(key, 10.0, msg),
                    EditorAction::StepSmaller | EditorAction::StepLarger => {
                        let i = self
                            .control_steps
                            .entry(key)
                            .or_insert_with(|| default_rung(key));
                        *i = if action == EditorAction::StepSmaller {
                            i.saturating_sub(1)
                        } else {
                            (*i + 1).min(STEP_LADDER.len() - 1)
                        };
                        msg.info(format!("control.{key} step {}", fmt_value(STEP_LADDER[*i])));
                        Edit::None
                    }
                    _ => return None,
                }
            }
        })
    }

    /// The scheme key `d` (1–6) selects: `SchemeKind::ALL[d − 1]`.
    pub fn scheme_of_key(d: u8) -> Option<SchemeKind> {
        SchemeKind::ALL.get((d as usize).wrapping_sub(1)).copied()
    }

    /// What selecting `scheme` would run: the current values with `scheme` chosen and, for
    /// adaptive and sliding control, a target that needs no orbit when theirs would not do;
    /// with the note that says so.
    pub fn scheme_candidate(&self, scheme: SchemeKind) -> (ControlSpec, &'static str) {
        let mut candidate = self.control.clone();
        candidate.scheme = scheme;
        let defaulted = match (scheme, candidate.target) {
            (SchemeKind::Adaptive, None | Some(TargetKind::Sinusoid)) => {
                candidate.target = Some(TargetKind::Level);
                " (target = level βs; type target = orbit for a recorded orbit)"
            }
            (SchemeKind::Sliding, None | Some(TargetKind::Level)) => {
                candidate.target = Some(TargetKind::Sinusoid);
                " (target = sinusoid; type target = orbit for a recorded orbit)"
            }
            _ => "",
        };
        (candidate, defaulted)
    }

    /// Take `spec` (checked first) as the control and switch it on; None, with the reason in
    /// the message, when the worker could not run it. The message is left to the caller.
    pub fn apply_control(&mut self, spec: ControlSpec, msg: &mut MessageLine) -> Option<Edit> {
        if let Err(e) = self.check_control(&spec, &self.params) {
            msg.error(format!("{}: {e}; nothing changed", spec.scheme.name()));
            return None;
        }
        self.control_on = spec.scheme != SchemeKind::None;
        self.control = spec;
        self.control_selected = None;
        Some(Edit::Control)
    }

    /// Key `d` (1–6): select scheme `SchemeKind::ALL[d − 1]` and switch it on (1 = none: off).
    fn select_scheme(&mut self, d: u8, tau: f64, msg: &mut MessageLine) -> Edit {
        let Some(scheme) = Self::scheme_of_key(d) else {
            return Edit::None;
        };
        let (candidate, defaulted) = self.scheme_candidate(scheme);
        let Some(edit) = self.apply_control(candidate, msg) else {
            return Edit::None;
        };
        if self.control_on {
            let when = if self.control.start > tau {
                format!(" from τ ≥ {}", fmt_value(self.control.start))
            } else {
                String::new()
            };
            msg.info(format!(
                "control {} on{when}{defaulted} · exponents restart after {SETTLE_PERIODS} periods",
                scheme.name(),
            ));
        } else {
            msg.info("control off (none)");
        }
        edit
    }

    /// `t`: switch the selected scheme on or off.
    fn toggle_control(&mut self, msg: &mut MessageLine) -> Edit {
        if !self.control.is_active() {
            msg.error("no control scheme selected: press 2–6 to choose one");
            return Edit::None;
        }
        if !self.control_on {
            if let Err(e) = self.check_control(&self.control, &self.params) {
                msg.error(format!("{e}; control stays off"));
                return Edit::None;
            }
        }
        self.control_on = !self.control_on;
        let name = self.control.scheme.name();
        if self.control_on {
            msg.info(format!("control {name} on"));
        } else {
            msg.info(format!(
                "control {name} off (parameters kept; t to switch back on)"
            ));
        }
        Edit::Control
    }

    /// Apply `key = text` to a copy; on success keep it (the worker is told when the control
    /// is on).
    fn set_control_value(&mut self, key: &str, text: &str, msg: &mut MessageLine) -> Option<Edit> {
        let mut candidate = self.control.clone();
        let checked = candidate
            .set(key, text)
            .and_then(|()| self.check_control(&candidate, &self.params));
        if let Err(e) = checked {
            msg.error(format!("{e}; nothing changed"));
            return None;
        }
        let keys_before = self.control_keys();
        self.control = candidate;
        // the entries may change with the target: keep the cursor on the same key
        if keys_before != self.control_keys() {
            self.control_selected = self
                .control_keys()
                .iter()
                .position(|k| *k == key)
                .or(Some(0));
        }
        let shown = self
            .control
            .entries()
            .into_iter()
            .find(|(k, _)| *k == key)
            .map_or_else(|| text.to_string(), |(_, v)| v);
        msg.info(format!(
            "control.{key} = {shown}{}",
            if self.control_on {
                format!(" · the section and the exponents restart after {SETTLE_PERIODS} periods")
            } else {
                " (control off: t switches it on)".to_string()
            }
        ));
        Some(if self.control_on {
            Edit::Control
        } else {
            Edit::None
        })
    }

    /// ←/→ on a control parameter: numbers move by the step, τd in its own unit (T or τ),
    /// the word-valued keys cycle through their choices.
    fn nudge_control(&mut self, key: &'static str, steps: f64, msg: &mut MessageLine) -> Edit {
        let step = steps * self.control_step(key);
        let forward = steps > 0.0;
        let text = match key {
            "tau_d" => match self.control.tau_d {
                Delay::Periods(n) => format!("{}T", tidy(n + step)),
                Delay::Time(t) => format!("{}", tidy(t + step)),
            },
            "difference" => {
                let raw = self.control.difference == Difference::Raw;
                (if raw { "wrapped" } else { "raw" }).into()
            }
            "parameter" => {
                let c = self.control.parameter == AdaptedParam::C;
                (if c { "gamma" } else { "c" }).into()
            }
            "target" => {
                let choices: &[&str] = match self.control.scheme {
                    SchemeKind::Adaptive => &["level", "orbit"],
                    _ => &["sinusoid", "orbit"],
                };
                let now = self
                    .control
                    .entries()
                    .into_iter()
                    .find(|(k, _)| *k == "target")
                    .map(|(_, v)| v);
                let i = choices
                    .iter()
                    .position(|c| Some(c.to_string()) == now)
                    .unwrap_or(0);
                let j = if forward {
                    (i + 1) % choices.len()
                } else {
                    (i + choices.len() - 1) % choices.len()
                };
                choices[j].into()
            }
            "orbit_transient" => {
                let n =
                    self.control.orbit_transient as f64 + steps * self.control_step(key).max(1.0);
                format!("{}", n.max(0.0).round() as u64)
            }
            "orbit_set" => {
                msg.error(
                    "control.orbit_set: press Enter and type key=value pairs, e.g. gamma=1.9",
                );
                return Edit::None;
            }
            k => match self.control.get(k) {
                Some(v) => format!("{}", tidy(v + step)),
                None => {
                    msg.error(format!("control.{k}: press Enter to type a value"));
                    return Edit::None;
                }
            },
        };
        self.set_control_value(key, &text, msg)
            .unwrap_or(Edit::None)
    }

    /// Enter on a control parameter: apply the typed text (checked first); typing ends when
    /// it applied.
    pub(super) fn commit_control_typed(&mut self, text: &str, msg: &mut MessageLine) -> Edit {
        let Some(key) = self.selected_control_key() else {
            return Edit::None;
        };
        match self.set_control_value(key, text.trim(), msg) {
            Some(edit) => {
                self.typing = None;
                edit
            }
            None => Edit::None,
        }
    }
}
