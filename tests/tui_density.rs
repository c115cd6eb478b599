//! The phase portrait's density shading on chaotic motion: where the trajectory fills whole
//! cells, the glyph's weight says how often it passed there. The heavier glyphs must sit where
//! the trajectory samples (counted here, independently of the drawing) are denser, and the
//! shading must survive ASCII mode and the loss of colour.

mod common;

use common::{app_after, buffer_text, insta_settings};
use pendulab::tui::app::{App, AppOptions};
use pendulab::tui::live::RunState;
use pendulab::tui::orbit::OrbitState;
use pendulab::tui::panes::{phase, Look};
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;

const AREA: Rect = Rect::new(0, 0, 60, 20);

fn pane(app: &App, ascii: bool) -> Buffer {
    let mut buf = Buffer::empty(AREA);
    let look = Look {
        ascii,
        run_state: &RunState::Running,
        zoom: Default::default(),
    };
    phase::render(
        app.live().traces(),
        &OrbitState::default(),
        look,
        AREA,
        &mut buf,
    );
    buf
}

/// Mean number of trajectory samples per cell (counted from the buffers, not the drawing)
/// over the cells showing each of `glyphs`.
fn samples_under(app: &App, buf: &Buffer, glyphs: [char; 4]) -> [f64; 4] {
    let traces = app.live().traces();
    let f = phase::plot_frame(traces, &OrbitState::default(), AREA);
    let g = f.graph;
    let mut count = std::collections::HashMap::new();
    for &(b, v) in traces.phase.iter() {
        let fx = (b - f.x[0]) / (f.x[1] - f.x[0]);
        let fy = (f.y[1] - v) / (f.y[1] - f.y[0]);
        if (0.0..1.0).contains(&fx) && (0.0..1.0).contains(&fy) {
            let cell = (
                g.x + (fx * f64::from(g.width)) as u16,
                g.y + (fy * f64::from(g.height)) as u16,
            );
            *count.entry(cell).or_insert(0u32) += 1;
        }
    }
    let mut out = [f64::NAN; 4];
    for (k, glyph) in glyphs.iter().enumerate() {
        let cells: Vec<u32> = (g.x..g.right())
            .flat_map(|x| (g.y..g.bottom()).map(move |y| (x, y)))
            .filter(|&(x, y)| buf[(x, y)].symbol().starts_with(*glyph))
            .map(|c| count.get(&c).copied().unwrap_or(0))
            .collect();
        if !cells.is_empty() {
            out[k] = f64::from(cells.iter().sum::<u32>()) / cells.len() as f64;
        }
    }
    out
}

#[test]
fn chaos_is_shaded_by_density_not_a_solid_block() {
    let app = app_after("chaos", &[], 1500, AppOptions::default());
    for (ascii, glyphs) in [(false, ['⢁', '⢕', '⢷', '⣿']), (true, ['.', ':', '*', '#'])] {
        let buf = pane(&app, ascii);
        let under = samples_under(&app, &buf, glyphs);
        let shown: Vec<usize> = (0..4).filter(|&k| under[k].is_finite()).collect();
        assert!(shown.len() >= 3, "ascii {ascii}: levels shown {shown:?}");
        // heavier glyphs where the trajectory is denser
        for w in shown.windows(2) {
            assert!(
                under[w[1]] > under[w[0]],
                "ascii {ascii}: samples per cell by level {under:?}"
            );
        }
        if !ascii {
            insta_settings()
                .bind(|| insta::assert_snapshot!("phase_density_chaos_60x20", buffer_text(&buf)));
        }
    }
}
