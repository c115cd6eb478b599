//! Power spectrum of β (v for rotating motion) over a recent contiguous window, in dB against
//! ω/η on a log2 axis, so the subharmonics η/2, η/4, η/8 of a period-doubling cascade sit at
//! evenly spaced ticks (½, 1, 2 among them).

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;

use super::axes::Path;
use super::{axis_label, held_titles, plot, Look};
use crate::tui::traces::{SpectrumPlot, SPECTRUM_LOG2_RANGE};

/// Tick labels over log2(ω/η) ∈ [−4, 2], evenly spaced: all seven when there is room.
fn labels(graph_width: u16) -> Vec<String> {
    let l: &[&str] = if graph_width >= 40 {
        &["1/16", "1/8", "1/4", "1/2", "1", "2", "4"]
    } else {
        &["1/16", "1/4", "1", "4"]
    };
    l.iter().map(|s| s.to_string()).collect()
}

/// The pane (waiting until the first spectrum arrives); `multi`: the many-trajectories mode is
/// on, so the title says the single run's spectrum is held.
pub fn render(
    spectrum: Option<&SpectrumPlot>,
    multi: bool,
    look: Look,
    area: Rect,
    buf: &mut Buffer,
) {
    let labels = labels(area.width.saturating_sub(7));
    let Some(sp) = spectrum else {
        plot(
            look,
            area,
            buf,
            &held_titles(
                vec![
                    "Power spectrum · waiting for a window".into(),
                    "Spectrum".into(),
                ],
                multi,
            ),
            SPECTRUM_LOG2_RANGE,
            [-80.0, 0.0],
            &labels,
            &[],
            |_| {},
        );
        return;
    };
    let peak = sp
        .peak
        .map(|p| format!(" · peak {}η", axis_label((p * 1000.0).round() / 1000.0)))
        .unwrap_or_default();
    let titles = if sp.flat {
        [
            format!(
                "Spectrum of {}: constant signal (a fixed point)",
                sp.observable
            ),
            format!("Spectrum of {}: constant", sp.observable),
            "Spectrum: flat".to_string(),
        ]
    } else {
        [
            format!("Spectrum of {} (dB) vs ω/η{peak}", sp.observable),
            format!("Spectrum of {}{peak}", sp.observable),
            format!("Spectrum of {}", sp.observable),
        ]
    };
    let titles = held_titles(titles.to_vec(), multi);
    let [lo, hi] = sp.db_range;
    plot(
        look,
        area,
        buf,
        &titles,
        SPECTRUM_LOG2_RANGE,
        [lo, hi],
        &labels,
        &[axis_label(lo), axis_label(hi)],
        |ctx| {
            ctx.draw(&Path {
                parts: [&sp.points, &[]],
                color: Color::LightGreen,
            })
        },
    );
}
