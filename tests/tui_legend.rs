//! The Lyapunov pane's legend: λ1, λ2, Σλ and −c are told apart by their line styles when the
//! colours are lost (the text snapshot) and by their colours when kept (the colour snapshot).

mod common;

use common::{app_after, buffer_text as symbols, insta_settings};
use pendulab::tui::app::AppOptions;
use pendulab::tui::live::RunState;
use pendulab::tui::panes::{lyapunov, Look};
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;

/// The pane drawn alone at 60×16 after 600 periods of the chaotic preset.
fn pane() -> Buffer {
    let app = app_after("chaos", &[], 600, AppOptions::default());
    let area = Rect::new(0, 0, 60, 16);
    let mut buf = Buffer::empty(area);
    let look = Look {
        ascii: false,
        run_state: &RunState::Running,
        zoom: Default::default(),
    };
    lyapunov::render(app.live(), app.params().c, look, area, &mut buf);
    buf
}

/// The foreground colour of each cell: R λ1, B λ2, g Σλ, M −c, d the zero line, . other.
fn colours(buf: &Buffer) -> String {
    let mut out = String::new();
    for y in 0..buf.area.height {
        for x in 0..buf.area.width {
            out.push(match buf[(x, y)].fg {
                Color::LightRed => 'R',
                Color::LightBlue => 'B',
                Color::Gray => 'g',
                Color::Magenta => 'M',
                Color::DarkGray => 'd',
                _ => '.',
            });
        }
        out.push('\n');
    }
    out
}

#[test]
fn legend_with_and_without_colour() {
    let buf = pane();
    let text = symbols(&buf);
    // without colour the legend pairs each name with its own line style
    assert!(text.contains("━━λ1 ╍╍λ2 ┈┈Σλ ─·−c"), "{text}");
    let colour = colours(&buf);
    for c in ['R', 'B', 'g', 'M'] {
        assert!(colour.contains(c), "no {c} in\n{colour}");
    }
    insta_settings().bind(|| {
        insta::assert_snapshot!("lyapunov_legend_60x16", text);
        insta::assert_snapshot!("lyapunov_legend_colours_60x16", colour);
    });
}
