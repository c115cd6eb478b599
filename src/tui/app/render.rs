//! `&App` drawn: the component that has the screen (the dashboard with the help or the picker
//! over it, the basin view, or the bifurcation view above the status bar), from the
//! components' state alone — drawing changes nothing. Below [`MIN_WIDTH`] × [`MIN_HEIGHT`] a
//! "terminal too small" message; with `--ascii` every glyph is replaced by an ASCII one.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::widgets::Widget;

use super::{App, Mode};
use crate::tui::basins_view::render::BasinsFrame;
use crate::tui::dashboard::{self, DashboardFrame};
use crate::tui::editor::INPUT_KEYS;
use crate::tui::glyphs;
use crate::tui::panes::{too_small, MIN_HEIGHT, MIN_WIDTH};
use crate::tui::tuning;
use crate::tui::{basins_view, bifurcation, picker};

impl App {
    fn dashboard_frame<'a>(&'a self, hints: &'a [String]) -> DashboardFrame<'a> {
        DashboardFrame {
            preset: &self.preset,
            editor: &self.editor,
            live: &self.live,
            message: self.message.get(),
            section_period: self.section_period(),
            ascii: self.options.ascii,
            hints,
        }
    }
}

impl App {
    /// The status-bar hints of the component that has the keyboard, from its key table.
    pub fn hints(&self) -> Vec<String> {
        match self.mode {
            Mode::Dashboard => [dashboard::KEYS.hints(), tuning::KEYS.hints()].concat(),
            Mode::Input => INPUT_KEYS.hints(),
            Mode::Help => self.help.hints(),
            Mode::Picker => picker::KEYS.hints(),
            Mode::Basins => basins_view::KEYS.hints(),
            Mode::Bifurcation => bifurcation::KEYS.hints(),
            Mode::Fullscreen => crate::tui::fullscreen::KEYS.hints(),
        }
    }
}

impl Widget for &App {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let ascii = self.options.ascii;
        if area.width < MIN_WIDTH || area.height < MIN_HEIGHT {
            too_small(area, buf);
        } else {
            match self.mode {
                Mode::Basins => {
                    let frame = BasinsFrame {
                        preset_name: &self.preset.name,
                        params: self.editor.params(),
                        ascii,
                    };
                    self.basins.render(&frame, area, buf);
                }
                Mode::Bifurcation => {
                    let [body, status] =
                        Layout::vertical([Constraint::Min(0), Constraint::Length(2)]).areas(area);
                    if let Some(view) = &self.bifurcation {
                        view.render(ascii, body, buf);
                    }
                    let hints = self.hints();
                    self.dashboard.render_status(
                        &self.dashboard_frame(&hints),
                        &hints,
                        status,
                        buf,
                    );
                }
                Mode::Fullscreen => {
                    let hints = self.hints();
                    self.dashboard
                        .render_fullscreen(&self.dashboard_frame(&hints), area, buf);
                }
                Mode::Dashboard | Mode::Input | Mode::Help | Mode::Picker => {
                    let hints = self.hints();
                    self.dashboard
                        .render(&self.dashboard_frame(&hints), area, buf);
                    match self.mode {
                        Mode::Help => self.help.render(area, buf),
                        Mode::Picker => self.picker.render(area, buf),
                        _ => {}
                    }
                }
            }
        }
        if ascii {
            glyphs::asciify(area, buf);
        }
        if !self.options.colours {
            for y in area.top()..area.bottom() {
                for x in area.left()..area.right() {
                    buf[(x, y)]
                        .set_fg(ratatui::style::Color::Reset)
                        .set_bg(ratatui::style::Color::Reset);
                }
            }
        }
    }
}
