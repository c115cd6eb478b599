//! The dashboard view: phase portrait (with the IHB orbit overlay), Poincaré map, power
//! spectrum, running Lyapunov exponents, the time history (`b`), the parameter panel, the status
//! bar and the analysis popup (`a`). [`KEYS`] is every key the dashboard takes, in the order the
//! help lists them: editing keys go to the parameter editor, the others to the components they
//! name.

use ratatui::buffer::Buffer;
use ratatui::crossterm::event::KeyCode;
use ratatui::layout::{Constraint, Layout, Rect};

use crate::preset::Preset;
use crate::tui::analysis_popup::AnalysisPopup;
use crate::tui::editor::{EditorAction, PanelInfo, ParamEditor};
use crate::tui::fullscreen::{FullPane, Fullscreen};
use crate::tui::keys::{bind, bind_labelled, ch, ctrl, hint, hint_keys, key, shift, KeyTable};
use crate::tui::live::Live;
use crate::tui::message::Message;
use crate::tui::orbit::OrbitState;
use crate::tui::panes::status::StatusBar;
use crate::tui::panes::zoom::Zoom;
use crate::tui::panes::{history, lyapunov, phase, poincare, spectrum, status, Look};
use crate::tui::traces::Traces;

/// What a dashboard key does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DashboardAction {
    Quit,
    Help,
    /// Close the analysis popup, else dismiss the message.
    Cancel,
    /// A key of the parameter editor.
    Edit(EditorAction),
    /// Type an exact value for the selection.
    EditValue,
    TogglePause,
    Reset,
    Clear,
    NextPreset,
    PrevPreset,
    PresetPicker,
    Save,
    /// Export the panes (figures, CSV, the preset) into a new folder.
    Export,
    Faster,
    Slower,
    ToggleHistory,
    /// Open the full-screen basin map.
    Basins,
    /// Show / hide the IHB periodic orbit on the phase portrait.
    ToggleOrbit,
    /// Compute the IHB orbit of the next subharmonic order (1, 2, 4, 8).
    CycleOrbitOrder,
    ToggleAnalysis,
    /// Open the bifurcation view.
    Bifurcation,
    /// Set d = 0 (a constant spin rate: Melnikov's method applies).
    ZeroSpinModulation,
    /// Undo / redo the last parameter change.
    Undo,
    Redo,
    /// Many trajectories side by side on / off.
    ToggleMulti,
    /// Add a trajectory from a random start in the portrait's box (the mode comes on).
    AddTrajectory,
    /// Forget every trajectory of the many-trajectories mode.
    ClearTrajectories,
    /// Show pane F`n` (1 phase, 2 Poincaré, 3 spectrum, 4 exponents) full screen.
    Fullscreen(u8),
}

use DashboardAction as A;
use EditorAction as E;

/// Every key of the dashboard.
pub const KEYS: KeyTable<DashboardAction> = KeyTable {
    title: "dashboard",
    bindings: &[
        bind(&[ch('q')], "quit", A::Quit, hint(0, "quit")),
        bind(&[ch('?')], "show this help", A::Help, hint(1, "help")),
        bind(
            &[key(KeyCode::Esc)],
            "close the analysis popup, else dismiss the message",
            A::Cancel,
            None,
        ),
        bind(
            &[key(KeyCode::Up), ch('k')],
            "select the previous parameter",
            A::Edit(E::SelectPrev),
            hint_keys(3, "↑↓", "select"),
        ),
        bind(
            &[key(KeyCode::Down), ch('j')],
            "select the next parameter",
            A::Edit(E::SelectNext),
            None,
        ),
        bind(
            &[key(KeyCode::Left), ch('h')],
            "decrease the selected parameter by its step",
            A::Edit(E::Decrease),
            hint_keys(4, "←→", "adjust"),
        ),
        bind(
            &[key(KeyCode::Right), ch('l')],
            "increase the selected parameter by its step",
            A::Edit(E::Increase),
            None,
        ),
        bind(
            &[shift(KeyCode::Left), ch('H')],
            "decrease by 10 steps",
            A::Edit(E::DecreaseBig),
            None,
        ),
        bind(
            &[shift(KeyCode::Right), ch('L')],
            "increase by 10 steps",
            A::Edit(E::IncreaseBig),
            None,
        ),
        bind(
            &[ch('[')],
            "make the step 10× smaller",
            A::Edit(E::StepSmaller),
            hint_keys(8, "[]", "step"),
        ),
        bind(
            &[ch(']')],
            "make the step 10× larger",
            A::Edit(E::StepLarger),
            None,
        ),
        bind(
            &[key(KeyCode::Enter)],
            "type an exact value for the selected parameter",
            A::EditValue,
            hint(5, "type"),
        ),
        bind(
            &[ch(' ')],
            "pause / resume the integration",
            A::TogglePause,
            hint(2, "pause"),
        ),
        bind(
            &[ch('r')],
            "reset the state to the preset's initial condition",
            A::Reset,
            hint(9, "reset"),
        ),
        bind(
            &[ch('c')],
            "clear the Poincaré points and the Lyapunov estimates",
            A::Clear,
            hint(10, "clear"),
        ),
        bind(
            &[ch('n')],
            "next preset",
            A::NextPreset,
            hint_keys(7, "n/N", "preset"),
        ),
        bind(&[ch('N')], "previous preset", A::PrevPreset, None),
        bind(
            &[ch('p')],
            "pick a preset from a list",
            A::PresetPicker,
            hint(12, "presets"),
        ),
        bind_labelled(
            &[ch('1'), ch('2'), ch('3'), ch('4'), ch('5'), ch('6')],
            "1-6",
            "scheme 1 none 2 torque 3 periodic 4 delayed 5 adaptive 6 sliding",
            A::Edit(E::Scheme(0)),
            hint_keys(14, "1-6", "control"),
        ),
        bind(
            &[ch('t')],
            "switch the selected control scheme on/off",
            A::Edit(E::ToggleControl),
            None,
        ),
        bind(
            &[ch('s')],
            "save the parameters to ./<preset>-saved.toml (never overwrites)",
            A::Save,
            hint(11, "save"),
        ),
        bind(
            &[ch('E')],
            "export the panes: figures, CSV and the preset, into a new folder",
            A::Export,
            hint(17, "export"),
        ),
        bind(
            &[ch('+'), ch('=')],
            "faster (periods per second, up to as fast as possible)",
            A::Faster,
            hint_keys(6, "+-", "speed"),
        ),
        bind(&[ch('-')], "slower", A::Slower, None),
        bind(
            &[ch('b')],
            "show / hide the time history β(τ)",
            A::ToggleHistory,
            hint(13, "β(τ)"),
        ),
        bind(
            &[ch('B')],
            "basins of attraction of the current parameters (full screen)",
            A::Basins,
            hint(14, "basins"),
        ),
        bind(
            &[ch('o')],
            "show / hide the IHB periodic orbit as ○ on the phase portrait",
            A::ToggleOrbit,
            hint(14, "IHB orbit"),
        ),
        bind(
            &[ch('O')],
            "IHB orbit of the next order q = 1, 2, 4, 8 (o: the period seen)",
            A::CycleOrbitOrder,
            None,
        ),
        bind(
            &[ch('a')],
            "analysis: equilibria, stability, −aρ², ρ*, Melnikov γ_crit",
            A::ToggleAnalysis,
            hint(15, "analysis"),
        ),
        bind(
            &[ch('D')],
            "bifurcation view: sweep the selected parameter around its value",
            A::Bifurcation,
            hint(14, "bifurcation"),
        ),
        bind(
            &[ch('z')],
            "set d = 0: a constant spin rate, as Melnikov's method assumes",
            A::ZeroSpinModulation,
            None,
        ),
        bind(
            &[ch('u')],
            "undo the last parameter change (the message shows the last few)",
            A::Undo,
            None,
        ),
        bind(
            &[ctrl('r')],
            "redo the parameter change undone last",
            A::Redo,
            None,
        ),
        bind(
            &[ch('m')],
            "many trajectories side by side (SIMD lanes) on / off; a click adds one",
            A::ToggleMulti,
            hint(16, "many"),
        ),
        bind(
            &[ch('M')],
            "add a trajectory from a random start in the portrait's box",
            A::AddTrajectory,
            None,
        ),
        bind(
            &[ch('X')],
            "forget every trajectory of the many-trajectories mode",
            A::ClearTrajectories,
            None,
        ),
        bind_labelled(
            &[
                key(KeyCode::F(1)),
                key(KeyCode::F(2)),
                key(KeyCode::F(3)),
                key(KeyCode::F(4)),
            ],
            "F1-F4",
            "a pane full screen: F1 phase, F2 Poincaré, F3 spectrum, F4 exponents",
            A::Fullscreen(1),
            hint_keys(16, "F1-F4", "full screen"),
        ),
    ],
};

/// The action of key event `ev` on the dashboard (the scheme keys carry their digit).
pub fn action_for(ev: &ratatui::crossterm::event::KeyEvent) -> Option<DashboardAction> {
    KEYS.lookup(ev).map(|(a, k)| match (a, k.code) {
        (A::Edit(E::Scheme(_)), KeyCode::Char(c)) => {
            A::Edit(E::Scheme(c.to_digit(10).unwrap_or(0) as u8))
        }
        (A::Fullscreen(_), KeyCode::F(n)) => A::Fullscreen(n),
        (a, _) => a,
    })
}

/// The side of the dashboard: the parameter panel, or one line above the plots on narrow
/// terminals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Panel(Rect),
    Line(Rect),
}

/// Where the parts of the dashboard go ([`Dashboard::layout`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DashboardLayout {
    pub side: Side,
    /// The four panes (and the history strip) together; the analysis popup covers it.
    pub plots: Rect,
    pub history: Option<Rect>,
    pub phase: Rect,
    pub section: Rect,
    pub spectrum: Rect,
    pub lyapunov: Rect,
    pub status: Rect,
}

/// What the dashboard draws besides its own state.
#[derive(Debug, Clone, Copy)]
pub struct DashboardFrame<'a> {
    pub preset: &'a Preset,
    pub editor: &'a ParamEditor,
    pub live: &'a Live,
    pub message: Option<&'a Message>,
    /// Ts of the current parameters.
    pub section_period: f64,
    pub ascii: bool,
    /// The hints of the component that has the keyboard (the dashboard's, the typing
    /// line's, the help's or the picker's).
    pub hints: &'a [String],
}

impl DashboardFrame<'_> {
    fn look(&self) -> Look<'_> {
        Look {
            ascii: self.ascii,
            run_state: self.live.run_state(),
            zoom: Zoom::default(),
        }
    }

    fn panel(&self) -> PanelInfo<'_> {
        PanelInfo {
            preset: self.preset,
            section_period: self.section_period,
            speed: self.live.speed(),
            control_status: self.live.control_status(),
            summary: crate::tui::panes::status::attractor_summary(self.live),
        }
    }
}

/// The dashboard's own state: the time history shown or not, the IHB orbit over the phase
/// portrait and the analysis popup.
#[derive(Debug, Default)]
pub struct Dashboard {
    show_history: bool,
    orbit: OrbitState,
    analysis: AnalysisPopup,
    /// The many-trajectories mode asked for (clicks add trajectories instead of restarting).
    multi: bool,
    /// The state of the generator of random starts.
    rng: u64,
    /// The pane shown full screen and the zoom of each.
    fullscreen: Fullscreen,
}

impl Dashboard {
    pub fn show_history(&self) -> bool {
        self.show_history
    }

    /// `b`.
    pub fn toggle_history(&mut self) {
        self.show_history = !self.show_history;
    }

    pub fn orbit(&self) -> &OrbitState {
        &self.orbit
    }

    pub fn orbit_mut(&mut self) -> &mut OrbitState {
        &mut self.orbit
    }

    pub fn analysis(&self) -> &AnalysisPopup {
        &self.analysis
    }

    pub fn analysis_mut(&mut self) -> &mut AnalysisPopup {
        &mut self.analysis
    }

    pub fn fullscreen(&self) -> &Fullscreen {
        &self.fullscreen
    }

    pub fn fullscreen_mut(&mut self) -> &mut Fullscreen {
        &mut self.fullscreen
    }

    /// Draw the pane shown full screen over `area` (with the status bar and `hints` below).
    pub fn render_fullscreen(&self, frame: &DashboardFrame, area: Rect, buf: &mut Buffer) {
        let [body, bar] = Layout::vertical([Constraint::Min(0), Constraint::Length(2)]).areas(area);
        let look = Look {
            zoom: self.fullscreen.zoom(),
            ..frame.look()
        };
        let traces = frame.live.traces();
        match self.fullscreen.pane() {
            FullPane::Phase => phase::render(traces, &self.orbit, look, body, buf),
            FullPane::Section => poincare::render(traces, frame.live.settling(), look, body, buf),
            FullPane::Spectrum => {
                spectrum::render(traces.spectrum.as_ref(), traces.multi.on, look, body, buf)
            }
            FullPane::Lyapunov => {
                lyapunov::render(frame.live, frame.editor.params().c, look, body, buf)
            }
        }
        self.render_status(frame, frame.hints, bar, buf);
    }

    /// The many-trajectories mode is asked for.
    pub fn multi(&self) -> bool {
        self.multi
    }

    /// `m` (and `M`, which switches it on): the new setting.
    pub fn set_multi(&mut self, on: bool) {
        self.multi = on;
    }

    /// A random start in the box the phase portrait drawn over `area` shows.
    pub fn random_start(&mut self, traces: &Traces, area: Rect) -> [f64; 2] {
        if self.rng == 0 {
            self.rng = 0x9e37_79b9_7f4a_7c15;
        }
        let l = self.layout(area);
        let frame = phase::plot_frame(traces, &self.orbit, l.phase);
        crate::tui::multi::random_start(&mut self.rng, frame.y[1])
    }

    /// Where each part of the dashboard goes in `area` (drawing and mouse clicks both use it).
    pub fn layout(&self, area: Rect) -> DashboardLayout {
        let [body, status] =
            Layout::vertical([Constraint::Min(0), Constraint::Length(2)]).areas(area);
        let side_width = if area.width >= 110 {
            34
        } else if area.width >= 76 {
            26
        } else {
            0
        };
        let (plots, side) = if side_width > 0 {
            let [plots, side] =
                Layout::horizontal([Constraint::Min(0), Constraint::Length(side_width)])
                    .areas(body);
            (plots, Side::Panel(side))
        } else {
            let [line, plots] =
                Layout::vertical([Constraint::Length(1), Constraint::Min(0)]).areas(body);
            (plots, Side::Line(line))
        };
        let (grid, history) = if self.show_history {
            let [grid, hist] =
                Layout::vertical([Constraint::Percentage(72), Constraint::Percentage(28)])
                    .areas(plots);
            (grid, Some(hist))
        } else {
            (plots, None)
        };
        let [top, bottom] =
            Layout::vertical([Constraint::Ratio(1, 2), Constraint::Ratio(1, 2)]).areas(grid);
        let halves = Layout::horizontal([Constraint::Ratio(1, 2), Constraint::Ratio(1, 2)]);
        let [phase, section] = halves.areas(top);
        let [spectrum, lyapunov] = halves.areas(bottom);
        DashboardLayout {
            side,
            plots,
            history,
            phase,
            section,
            spectrum,
            lyapunov,
            status,
        }
    }

    /// The state (β, v) under the screen cell (`col`, `row`) of the phase portrait or the
    /// Poincaré pane, and which of the two, for the dashboard drawn over `area`.
    pub fn state_at(
        &self,
        traces: &Traces,
        area: Rect,
        col: u16,
        row: u16,
    ) -> Option<([f64; 2], &'static str)> {
        let l = self.layout(area);
        let portrait = phase::plot_frame(traces, &self.orbit, l.phase);
        let section = poincare::plot_frame(traces, l.section);
        portrait
            .at(col, row)
            .map(|x| (x, "the phase portrait"))
            .or_else(|| section.at(col, row).map(|x| (x, "the Poincaré section")))
    }

    /// Draw the dashboard over the whole of `area`.
    pub fn render(&self, frame: &DashboardFrame, area: Rect, buf: &mut Buffer) {
        let l = self.layout(area);
        match l.side {
            Side::Panel(side) => frame.editor.render_panel(&frame.panel(), side, buf),
            Side::Line(line) => frame.editor.render_line(&frame.panel(), line, buf),
        }
        let look = frame.look();
        let traces = frame.live.traces();
        if let Some(hist) = l.history {
            history::render(traces, frame.section_period, look, hist, buf);
        }
        phase::render(traces, &self.orbit, look, l.phase, buf);
        poincare::render(traces, frame.live.settling(), look, l.section, buf);
        spectrum::render(
            traces.spectrum.as_ref(),
            traces.multi.on,
            look,
            l.spectrum,
            buf,
        );
        lyapunov::render(frame.live, frame.editor.params().c, look, l.lyapunov, buf);
        self.render_status(frame, frame.hints, l.status, buf);
        self.analysis.render(&frame.preset.name, l.plots, buf);
    }

    /// The status bar with `hints` (the dashboard's, or the view's shown above it).
    pub fn render_status(
        &self,
        frame: &DashboardFrame,
        hints: &[String],
        area: Rect,
        buf: &mut Buffer,
    ) {
        let bar = StatusBar {
            preset_name: &frame.preset.name,
            live: frame.live,
            orbit: &self.orbit,
            editor: frame.editor,
            message: frame.message,
            hints,
        };
        status::render(&bar, area, buf);
    }
}
