//! The App's side of control tuning (`tui::tuning`): a scheme key switches the preset's own
//! `[control]` values on when the preset has them for that scheme, else starts the scan that
//! tunes the scheme's main gain to the live state; `T` tunes again, `P` loads the paper's values.

use super::App;
use crate::control::SchemeKind;
use crate::tui::editor::{Edit, EditorAction, ParamEditor};
use crate::tui::job::{JobEvent, JobId};
use crate::tui::tuning::{self, TuneAction, TuneEvent, Tuning};

impl App {
    /// The control tuning (its scan while one runs).
    pub fn tuning(&self) -> &Tuning {
        &self.tuning
    }

    /// Scheme key `d` (1–6): the scheme comes on at once with the values in the panel; when
    /// the preset has no `[control]` values for it, the scan that tunes its main gain to the
    /// live state starts too, and its choice replaces the gain when it is done.
    pub(super) fn scheme_key(&mut self, d: u8) {
        let scheme = ParamEditor::scheme_of_key(d);
        let same = scheme == Some(self.editor.control().scheme) && self.editor.control_on();
        let from_preset = scheme == Some(self.preset.control.scheme);
        self.tuning.cancel();
        let edit = self
            .editor
            .action(EditorAction::Scheme(d), self.live.tau(), &mut self.message);
        if from_preset && !same && self.editor.control_on() {
            if let Some(m) = self.message.get().filter(|m| !m.error).cloned() {
                self.message.info(format!(
                    "{} · the values of the preset's [control] table (T tunes to the current state)",
                    m.text
                ));
            }
        }
        self.after_edit(edit);
        match scheme {
            Some(s) if edit == Edit::Control && s != SchemeKind::None && !same && !from_preset => {
                self.start_tuning(s)
            }
            _ => {}
        }
    }

    /// Start the scan of `scheme`'s main gain from the live state (the preset's before the
    /// first snapshot).
    fn start_tuning(&mut self, scheme: SchemeKind) {
        let (spec, _) = self.editor.scheme_candidate(scheme);
        let live = self.live.has_live_state();
        let (tau, x) = if live {
            (self.live.tau(), self.live.state())
        } else {
            (self.preset.run.tau0, self.preset.x0)
        };
        let setup = tuning::setup(&self.preset, *self.editor.params(), &spec, tau, x);
        match setup {
            Ok(Some(setup)) => match self.tuning.start(setup, self.inbox.sender()) {
                Ok(()) => {
                    let gauge = self.tuning.gauge(self.options.ascii).unwrap_or_default();
                    self.message.info(gauge);
                }
                Err(e) => self
                    .message
                    .error(format!("could not start the tuning scan: {e}")),
            },
            Ok(None) => self
                .message
                .error("no control scheme selected: press 2–6 first"),
            Err(e) => self.message.error(format!("tuning {}: {e}", scheme.name())),
        }
    }

    /// Stop a running scan because `why`; the message says so.
    pub(super) fn cancel_tuning(&mut self, why: &str) {
        if let Some(s) = self.tuning.scheme() {
            self.tuning.cancel();
            self.message.info(format!(
                "tuning {} cancelled: {why} (T tunes again)",
                s.name()
            ));
        }
    }

    /// `T` and `P`.
    pub(super) fn tune_action(&mut self, action: TuneAction) {
        let scheme = self.editor.control().scheme;
        if scheme == SchemeKind::None {
            self.message
                .error("no control scheme selected: press 2–6 to choose one");
            return;
        }
        match action {
            TuneAction::Retune => self.start_tuning(scheme),
            TuneAction::Paper => {
                self.tuning.cancel();
                let (spec, _) = self.editor.scheme_candidate(scheme);
                match tuning::paper_values(&spec) {
                    Ok((spec, text)) => {
                        if let Some(edit) = self.editor.apply_control(spec, &mut self.message) {
                            self.after_edit(edit);
                            self.message.info(text);
                        }
                    }
                    Err(e) => self.message.error(e.to_string()),
                }
            }
        }
    }

    /// A message of the tuning job; true when something on screen changed.
    pub(super) fn tune_event(&mut self, id: JobId, event: JobEvent) -> bool {
        match self.tuning.on_event(id, event) {
            None => false,
            Some(TuneEvent::Progress) => {
                if let Some(g) = self.tuning.gauge(self.options.ascii) {
                    self.message.info(g);
                }
                true
            }
            Some(TuneEvent::Tuned(spec, text)) => {
                if let Some(edit) = self.editor.apply_control(*spec, &mut self.message) {
                    self.after_edit(edit);
                    self.message.info(text);
                }
                true
            }
            Some(TuneEvent::Failed(text)) => {
                self.message.error(text);
                true
            }
        }
    }
}
