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

/// The braille dots of a cell as (column 0–1, row 0–3) pairs (none for any other glyph).
fn dots(symbol: &str) -> Vec<(u16, u16)> {
    const AT: [(u16, u16); 8] = [
        (0, 0),
        (0, 1),
        (0, 2),
        (1, 0),
        (1, 1),
        (1, 2),
        (0, 3),
        (1, 3),
    ];
    let bits = symbol
        .chars()
        .next()
        .map(|c| c as u32)
        .filter(|c| (0x2800..=0x28ff).contains(c))
        .map_or(0, |c| c - 0x2800);
    (0..8)
        .filter(|b| bits >> b & 1 == 1)
        .map(|b| AT[b])
        .collect()
}

/// The line style of the curve drawn in `colour` over the right half of the pane (where the
/// running values have settled and the curves run level), read from its glyphs alone: the
/// longest run of painted dots along a row of braille dots.
fn longest_run(buf: &Buffer, colour: Color) -> usize {
    let (w, h) = (buf.area.width, buf.area.height);
    let mut painted = std::collections::HashSet::new();
    for y in 0..h {
        for x in w / 2..w {
            let cell = &buf[(x, y)];
            if cell.fg == colour {
                for (dx, dy) in dots(cell.symbol()) {
                    painted.insert((2 * x + dx, 4 * y + dy));
                }
            }
        }
    }
    assert!(!painted.is_empty(), "no dot of {colour:?}");
    let mut longest = 0;
    for y in 0..4 * h {
        let mut run = 0;
        for x in 0..2 * w {
            run = if painted.contains(&(x, y)) {
                run + 1
            } else {
                0
            };
            longest = longest.max(run);
        }
    }
    longest
}

#[test]
fn without_colour_the_body_tells_the_curves_apart_by_line_style() {
    let buf = pane();
    // the colours only say which curve a cell belongs to; the checks read the glyphs
    let l1 = longest_run(&buf, Color::LightRed);
    let l2 = longest_run(&buf, Color::LightBlue);
    let sum = longest_run(&buf, Color::Gray);
    // λ1 solid: long unbroken runs of dots; λ2 dashed: four dots on, two off; Σλ dotted: one
    // dot in three (λ1 + λ2 = −c: the sum lies on the −c line, drawn under it, and the legend
    // names both)
    assert!(l1 >= 8, "λ1: runs of {l1} dots");
    assert!((2..=4).contains(&l2), "λ2: runs of {l2} dots");
    assert_eq!(sum, 1, "Σλ: runs of {sum} dots");
    let text = symbols(&buf);
    assert!(text.contains("━━λ1 ╍╍λ2 ┈┈Σλ ─·−c"), "{text}");
}
