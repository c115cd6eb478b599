//! What a key does: Ctrl-C everywhere, then the key table of the component that has the
//! keyboard; what the component cannot do alone (load a preset, start a sweep, tell the
//! worker) is done here.

use ratatui::crossterm::event::{
    KeyCode, KeyEvent, KeyEventKind, MouseButton, MouseEvent, MouseEventKind,
};
use ratatui::layout::Rect;

use super::{save_new_file, App, Mode};
use crate::analysis::Observable;
use crate::preset::Preset;
use crate::tui::basins_view::{self, BasinsOutcome};
use crate::tui::bifurcation::{self, default_half_width, BifurcationOutcome, BifurcationView};
use crate::tui::dashboard::{self, DashboardAction};
use crate::tui::editor::{fmt_value, InputAction, INPUT_KEYS};
use crate::tui::fullscreen::{self, FullPane, FullscreenOutcome};
use crate::tui::help::{self, HelpOutcome};
use crate::tui::keys::{GlobalAction, GLOBAL_KEYS};
use crate::tui::orbit::OrbitSeed;
use crate::tui::panes::{MIN_HEIGHT, MIN_WIDTH};
use crate::tui::picker::{self, PickerOutcome};
use crate::tui::protocol::Command;
use crate::tui::speed::Speed;
use crate::tui::tuning;

impl App {
    /// Handle one mouse event: a left click on the dashboard's phase portrait or Poincaré pane
    /// starts a trajectory from the state under it (rounded to 3 decimals, about a tenth of a
    /// cell); elsewhere, in the other views and under a popup, nothing happens.
    pub fn handle_mouse(&mut self, ev: MouseEvent) {
        if self.mode == Mode::Fullscreen {
            let zoom_in = match ev.kind {
                MouseEventKind::ScrollUp => true,
                MouseEventKind::ScrollDown => false,
                _ => return,
            };
            let (width, height) = self.screen;
            let body = Rect::new(0, 0, width, height.saturating_sub(2));
            self.dashboard
                .fullscreen_mut()
                .wheel(zoom_in, ev.column, ev.row, body);
            self.dirty = true;
            return;
        }
        let covered = self.dashboard.analysis().view().is_some();
        if ev.kind != MouseEventKind::Down(MouseButton::Left)
            || self.mode != Mode::Dashboard
            || covered
        {
            return;
        }
        let (width, height) = self.screen;
        if width < MIN_WIDTH || height < MIN_HEIGHT {
            return;
        }
        let area = Rect::new(0, 0, width, height);
        let traces = self.live.traces();
        if let Some((x, pane)) = self.dashboard.state_at(traces, area, ev.column, ev.row) {
            let x = x.map(|c| (c * 1e3).round() / 1e3);
            self.dirty = true;
            if self.dashboard.multi() {
                self.add_trajectory(x, &format!("a click on {pane}"));
            } else {
                self.start_from(x, &format!("a click on {pane}"));
            }
        }
    }

    /// Add a trajectory from `x` to the many-trajectories mode (switching it on).
    fn add_trajectory(&mut self, x: [f64; 2], from: &str) {
        self.dashboard.set_multi(true);
        self.outbox.push(Command::MultiAdd(x));
        self.message.info(format!(
            "added a trajectory from {from} (β0 = {}, v0 = {}); X forgets them, m leaves",
            fmt_value(x[0]),
            fmt_value(x[1])
        ));
    }

    /// Handle one key event (releases are ignored).
    pub fn handle_key(&mut self, ev: KeyEvent) {
        if ev.kind == KeyEventKind::Release {
            return;
        }
        self.dirty = true;
        if GLOBAL_KEYS.action_for(&ev) == Some(GlobalAction::Quit) {
            self.quit = true;
            return;
        }
        match self.mode {
            Mode::Dashboard => {
                if let Some(a) = dashboard::action_for(&ev) {
                    self.dashboard_action(a);
                } else if let Some(a) = tuning::KEYS.action_for(&ev) {
                    self.tune_action(a);
                }
            }
            Mode::Input => self.input_key(&ev),
            Mode::Help if self.help.search().is_some() => match help::SEARCH_KEYS.action_for(&ev) {
                Some(a) => self.help.search_action(a),
                None => {
                    if let KeyCode::Char(c) = ev.code {
                        self.help.type_char(c);
                    }
                }
            },
            Mode::Help => {
                if let Some(a) = help::KEYS.action_for(&ev) {
                    match self.help.action(a) {
                        HelpOutcome::Stay => {}
                        HelpOutcome::Close => self.mode = Mode::Dashboard,
                        HelpOutcome::Quit => self.quit = true,
                    }
                }
            }
            Mode::Picker => {
                if let Some(a) = picker::KEYS.action_for(&ev) {
                    match self.picker.action(a) {
                        PickerOutcome::Stay => {}
                        PickerOutcome::Close => self.mode = Mode::Dashboard,
                        PickerOutcome::Load(i) => {
                            self.mode = Mode::Dashboard;
                            self.load_preset(i);
                        }
                        PickerOutcome::Quit => self.quit = true,
                    }
                }
            }
            Mode::Basins => {
                if let Some(a) = basins_view::KEYS.action_for(&ev) {
                    let outcome = self.basins.action(a, self.inbox.sender());
                    self.basins_outcome(outcome);
                }
            }
            Mode::Bifurcation => {
                if let Some(a) = bifurcation::KEYS.action_for(&ev) {
                    self.bifurcation_action(a);
                }
            }
            Mode::Fullscreen => {
                if let Some(a) = fullscreen::KEYS.action_for(&ev) {
                    match self.dashboard.fullscreen_mut().action(a) {
                        FullscreenOutcome::Stay => {}
                        FullscreenOutcome::Leave => self.mode = Mode::Dashboard,
                        FullscreenOutcome::Quit => self.quit = true,
                        FullscreenOutcome::Help => {
                            self.help.open();
                            self.mode = Mode::Help;
                        }
                    }
                }
            }
        }
    }

    /// A key while typing a value: Enter applies it (checked first), Backspace, Esc; other
    /// characters are typed.
    fn input_key(&mut self, ev: &KeyEvent) {
        match INPUT_KEYS.action_for(ev) {
            Some(InputAction::Confirm) => {
                let edit = self.editor.commit_typed(&mut self.message);
                if self.editor.typing().is_none() {
                    self.mode = Mode::Dashboard;
                }
                if edit == crate::tui::editor::Edit::Control {
                    self.cancel_tuning("the control was changed by hand");
                }
                self.after_edit(edit);
            }
            Some(InputAction::DeleteChar) => self.editor.delete_char(),
            Some(InputAction::Cancel) => {
                self.editor.stop_typing();
                self.message.info("typing cancelled; nothing changed");
                self.mode = Mode::Dashboard;
            }
            None => {
                if let KeyCode::Char(c) = ev.code {
                    self.editor.type_char(c);
                }
            }
        }
    }

    fn dashboard_action(&mut self, action: DashboardAction) {
        use DashboardAction as A;
        match action {
            A::Quit => self.quit = true,
            A::Help => {
                self.help.open();
                self.mode = Mode::Help;
            }
            A::Cancel => {
                if !self.dashboard.analysis_mut().close() {
                    self.message.clear();
                }
            }
            A::Edit(crate::tui::editor::EditorAction::Scheme(d)) => self.scheme_key(d),
            A::Edit(e) => {
                let edit = self.editor.action(e, self.live.tau(), &mut self.message);
                if edit == crate::tui::editor::Edit::Control {
                    self.cancel_tuning("the control was changed by hand");
                }
                self.after_edit(edit);
            }
            A::EditValue => {
                self.editor.start_typing();
                self.mode = Mode::Input;
            }
            A::TogglePause => {
                let paused = self.live.toggle_pause();
                self.outbox.push(Command::SetPaused(paused));
            }
            A::Reset => {
                self.dashboard.set_multi(false);
                self.outbox.push(Command::Reset);
                self.editor.set_start(self.preset.x0);
                let [b, v] = self.preset.x0;
                self.message.info(format!(
                    "reset to the initial condition of {} (β0 = {}, v0 = {})",
                    self.preset.name,
                    fmt_value(b),
                    fmt_value(v)
                ));
            }
            A::Clear => {
                self.outbox.push(Command::Clear);
                self.message
                    .info("cleared the Poincaré points and the Lyapunov estimates");
            }
            A::NextPreset => self.load_preset(self.picker.neighbour(1)),
            A::PrevPreset => self.load_preset(self.picker.neighbour(-1)),
            A::PresetPicker => {
                self.picker.open();
                self.mode = Mode::Picker;
            }
            A::Save => self.save(),
            A::Export => self.export(),
            A::Faster => self.set_speed(self.live.speed().faster()),
            A::Slower => self.set_speed(self.live.speed().slower()),
            A::ToggleHistory => self.dashboard.toggle_history(),
            A::Basins => {
                self.basins
                    .open(&self.preset, *self.editor.params(), self.inbox.sender());
                self.mode = Mode::Basins;
            }
            A::ToggleOrbit | A::CycleOrbitOrder => {
                // the orbit is looked for near the live state (the preset's before there is one)
                let state = self.live.state();
                let x0 = if state.iter().all(|x| x.is_finite()) {
                    state
                } else {
                    self.preset.x0
                };
                let seed = OrbitSeed {
                    params: *self.editor.params(),
                    x0,
                    attractor: self.live.traces().attractor.as_ref(),
                };
                let orbit = self.dashboard.orbit_mut();
                let (events, msg) = (self.inbox.sender(), &mut self.message);
                if action == A::ToggleOrbit {
                    orbit.toggle(seed, events, msg);
                } else {
                    orbit.cycle(seed, events, msg);
                }
            }
            A::ToggleAnalysis => {
                let params = *self.editor.params();
                self.dashboard.analysis_mut().toggle(&params);
            }
            A::ZeroSpinModulation => self.set_param("d", 0.0),
            A::Undo => self.undo_redo(false),
            A::Redo => self.undo_redo(true),
            A::ToggleMulti => {
                let on = !self.dashboard.multi();
                self.dashboard.set_multi(on);
                self.outbox.push(Command::SetMulti(on));
                self.message.info(if on {
                    "many trajectories: the current state is the first; a click on the portrait \
                     or the section adds one, M a random one, X forgets them, m leaves"
                } else {
                    "back to the single trajectory"
                });
            }
            A::AddTrajectory => {
                let area = Rect::new(
                    0,
                    0,
                    self.screen.0.max(MIN_WIDTH),
                    self.screen.1.max(MIN_HEIGHT),
                );
                let x = self.dashboard.random_start(self.live.traces(), area);
                if !self.dashboard.multi() {
                    self.dashboard.set_multi(true);
                    self.outbox.push(Command::SetMulti(true));
                }
                self.add_trajectory(x, "a random start");
            }
            A::Fullscreen(n) => {
                if let Some(pane) = FullPane::of_key(n) {
                    self.dashboard.fullscreen_mut().open(pane);
                    self.mode = Mode::Fullscreen;
                }
            }
            A::ClearTrajectories => {
                self.outbox.push(Command::MultiClear);
                self.message
                    .info("forgot every trajectory; a click or M adds new ones");
            }
            A::Bifurcation => {
                let name = self.editor.selected_name();
                let current = self.editor.params().get(name).unwrap_or(f64::NAN);
                let observable = self
                    .bifurcation
                    .as_ref()
                    .map(BifurcationView::observable)
                    .unwrap_or_default();
                self.start_sweep(name, default_half_width(current), observable);
                self.mode = Mode::Bifurcation;
            }
        }
    }

    fn basins_outcome(&mut self, outcome: BasinsOutcome) {
        match outcome {
            BasinsOutcome::Stay => {}
            BasinsOutcome::Leave => self.mode = Mode::Dashboard,
            BasinsOutcome::Quit => self.quit = true,
            BasinsOutcome::Export => self.export(),
            BasinsOutcome::Start(x) => {
                self.mode = Mode::Dashboard;
                self.start_from(x, "the basin map's cell");
            }
        }
    }

    fn bifurcation_action(&mut self, action: bifurcation::BifurcationAction) {
        let Some(view) = self.bifurcation.as_mut() else {
            self.mode = Mode::Dashboard;
            return;
        };
        match view.action(action) {
            BifurcationOutcome::Stay => {}
            BifurcationOutcome::Quit => self.quit = true,
            BifurcationOutcome::Export => self.export(),
            BifurcationOutcome::Leave => {
                self.stop_sweep();
                self.mode = Mode::Dashboard;
            }
            BifurcationOutcome::Sweep {
                param,
                half_width,
                observable,
            } => self.start_sweep(param, half_width, observable),
            BifurcationOutcome::Branches => match view.start_branches(self.inbox.sender()) {
                Ok(m) => self.message.info(m),
                Err(e) => self.message.error(e),
            },
            BifurcationOutcome::Jump { param, value } => {
                self.stop_sweep();
                self.mode = Mode::Dashboard;
                if let Some(v) = value {
                    self.editor.select_param(param);
                    self.set_param(param, v);
                }
            }
        }
    }

    /// Start a sweep of `name` around its current value (stopping any running one).
    fn start_sweep(&mut self, name: &'static str, half_width: f64, observable: Observable) {
        self.stop_sweep();
        // every value starts from the live state (on the attractor the dashboard shows), or
        // from the preset's initial state before the first snapshot / after a divergence
        let mut base = self.preset.clone();
        let live = self.live.has_live_state();
        if live {
            base.x0 = self.live.state();
        }
        let events = self
            .options
            .background_sweeps
            .then_some(self.inbox.sender());
        let view = BifurcationView::start(
            &base,
            self.editor.params(),
            name,
            half_width,
            observable,
            live,
            events,
        );
        match view.status() {
            bifurcation::SweepStatus::Failed(e) => self.message.error(e.clone()),
            _ => self.message.clear(),
        }
        self.bifurcation = Some(view);
    }

    fn set_speed(&mut self, speed: Speed) {
        self.live.set_speed(speed);
        self.outbox.push(Command::SetSpeed(speed));
        let label = match speed {
            Speed::Unlimited => "as fast as possible".to_string(),
            Speed::PeriodsPerSecond(p) => format!("{p} periods per second"),
        };
        self.message.info(format!("speed: {label}"));
    }

    /// Load entry `i` of the preset list.
    fn load_preset(&mut self, i: usize) {
        match Preset::load(self.picker.name(i)) {
            Ok(p) => {
                self.stop_sweep();
                self.cancel_tuning("another preset was loaded");
                self.picker.set_current(i);
                self.editor.load(&p);
                self.undo.clear();
                self.recorded = p.params;
                self.params_changed();
                self.message
                    .info(format!("loaded preset {}: {}", p.name, p.description));
                self.live.forget_control_status();
                self.dashboard.set_multi(false);
                self.preset = p.clone();
                self.outbox.push(Command::LoadPreset(Box::new(p)));
            }
            Err(e) => self.message.error(e.to_string()),
        }
    }

    fn save(&mut self) {
        let p = self.preset_to_save();
        match save_new_file(&self.options.save_dir, &p.name, &p.to_toml()) {
            Ok(path) => self.message.info(format!(
                "saved the current parameters to {} (load with --preset {})",
                path.display(),
                path.display()
            )),
            Err(e) => self
                .message
                .error(format!("could not save the preset: {e}")),
        }
    }
}
