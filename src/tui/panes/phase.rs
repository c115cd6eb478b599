//! Phase portrait: (β wrapped to (−π, π], v) of the recent trajectory as a polyline, drawn from
//! the App's ring buffer in four age bands, the newest brightest. The line breaks where β wraps
//! and where samples are missing (at unlimited speed only some periods are recorded).

use std::f64::consts::PI;

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::widgets::canvas::{Line as CanvasLine, Painter, Shape};

use super::{axis_label, max_abs_y, nice_ceil, plot};
use crate::tui::app::App;

/// Colours of the age bands, oldest first.
const BANDS: [Color; 4] = [Color::DarkGray, Color::Gray, Color::White, Color::LightCyan];

/// β axis labels.
pub fn beta_labels(ascii: bool) -> Vec<String> {
    let l: [&str; 3] = if ascii {
        ["-pi", "0", "pi"]
    } else {
        ["−π", "0", "π"]
    };
    l.iter().map(|s| s.to_string()).collect()
}

/// A stretch of the trajectory: consecutive samples joined unless β wrapped or time jumped.
struct Trajectory<'a> {
    points: [&'a [(f64, f64)]; 2],
    taus: [&'a [f64]; 2],
    /// Largest time step still drawn as a line.
    max_dt: f64,
    color: Color,
}

impl Shape for Trajectory<'_> {
    fn draw(&self, painter: &mut Painter) {
        let pts = self.points[0].iter().chain(self.points[1]);
        let taus = self.taus[0].iter().chain(self.taus[1]);
        let mut prev: Option<(f64, f64, f64)> = None;
        for (&(b, v), &t) in pts.zip(taus) {
            match prev {
                Some((pb, pv, pt)) if (b - pb).abs() < PI && t - pt <= self.max_dt => {
                    CanvasLine::new(pb, pv, b, v, self.color).draw(painter)
                }
                _ => {
                    if let Some((x, y)) = painter.get_point(b, v) {
                        painter.paint(x, y, self.color);
                    }
                }
            }
            prev = Some((b, v, t));
        }
    }
}

pub fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let n = app.phase.len();
    let (a, b) = app.phase.as_slices();
    let vmax = nice_ceil(max_abs_y([a, b]).max(0.5));
    let titles = [
        format!("Phase portrait (β, v) · {n} samples"),
        format!("Phase (β, v) · {n}"),
        "Phase".to_string(),
    ];
    let max_dt = 1.5 * app.sample_dt;
    plot(
        app,
        area,
        buf,
        &titles,
        [-PI, PI],
        [-vmax, vmax],
        &beta_labels(app.options.ascii),
        &[axis_label(-vmax), "0".into(), axis_label(vmax)],
        |ctx| {
            for (band, color) in BANDS.iter().enumerate() {
                // one sample of overlap so the bands join up
                let (from, to) = ((n * band / 4).saturating_sub(1), n * (band + 1) / 4);
                let (p1, p2) = app.phase.range(from, to);
                let (t1, t2) = app.phase_tau.range(from, to);
                ctx.draw(&Trajectory {
                    points: [p1, p2],
                    taus: [t1, t2],
                    max_dt,
                    color: *color,
                });
                ctx.layer();
            }
        },
    );
}
