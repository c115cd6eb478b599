//! Running Lyapunov exponents (Benettin, docs/model.md §4) against the periods averaged: λ1, λ2,
//! their sum and the line −c the sum must follow (the flow's divergence is −c everywhere).

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::text::Line;

use super::axes::Path;
use super::{axis_label, plot};
use crate::analysis::LyapunovEstimate;
use crate::tui::app::{App, RunState};
use crate::tui::worker::LYAPUNOV_CAP;

/// y range covering the latter four fifths of the curves, 0 and the line λ1 + λ2 follows
/// (`reference`: −c, or −c + ⟨∂u/∂v⟩ under control), with a margin.
fn y_range(app: &App, reference: f64) -> [f64; 2] {
    let s = &app.lyapunov;
    let (from1, from2) = (s.lambda1.len() / 5, s.lambda2.len() / 5);
    let mut lo: f64 = reference.min(0.0);
    let mut hi: f64 = reference.max(0.0);
    for (_, y) in s.lambda1[from1..].iter().chain(&s.lambda2[from2..]) {
        lo = lo.min(*y);
        hi = hi.max(*y);
    }
    let pad = 0.15 * (hi - lo).max(0.05);
    [lo - pad, hi + pad]
}

/// "+0.2170±0.0040" with `d` decimals.
pub fn pm(value: f64, error: f64, d: usize) -> String {
    if error.is_finite() {
        format!("{value:+.d$}±{error:.d$}")
    } else {
        format!("{value:+.d$}")
    }
}

pub fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let c = app.params.c;
    let s = &app.lyapunov;
    let titles = match (&app.control_status, &app.estimate) {
        (Some(cs), e) if e.as_ref().is_none_or(|e| e.periods < LYAPUNOV_CAP) => {
            super::control::lyapunov_titles(app, cs)
        }
        (_, e) => plain_titles(app, e.as_ref(), c),
    };
    let (reference, reference_label) = super::control::reference_line(app);
    let marker = app
        .control_status
        .as_ref()
        .and_then(|cs| cs.on_at_period)
        .map(|p| p as f64);
    let two_trajectories = app
        .control_status
        .as_ref()
        .is_some_and(super::control::lambda1_only);
    let x_max = s.lambda1.last().map_or(1.0, |p| p.0.max(1.0));
    let minus_c = [(0.0, reference), (x_max, reference)];
    let zero = [(0.0, 0.0), (x_max, 0.0)];
    let [lo, hi] = y_range(app, reference);
    let marker_line = marker.map(|x| [(x, lo), (x, hi)]);
    let round = |x: f64| axis_label((x * 100.0).round() / 100.0);
    plot(
        app,
        area,
        buf,
        &titles,
        [0.0, x_max],
        [lo, hi],
        &["0".into(), format!("{} periods", x_max as u64)],
        &[round(lo), round(hi)],
        |ctx| {
            let reference_line: &[(f64, f64)] = if two_trajectories { &[] } else { &minus_c };
            for (data, color) in [
                (&zero[..], Color::DarkGray),
                (reference_line, Color::Magenta),
                (&s.sum[..], Color::Gray),
                (&s.lambda2[..], Color::LightBlue),
                (&s.lambda1[..], Color::LightRed),
            ] {
                ctx.draw(&Path {
                    parts: [data, &[]],
                    color,
                });
                ctx.layer();
            }
            if app.control_status.is_some() && !two_trajectories {
                ctx.print(
                    0.0,
                    reference,
                    Line::styled(reference_label, Style::default().fg(Color::Magenta)),
                );
            }
            if let Some(label) = app
                .control_status
                .as_ref()
                .and_then(super::control::exponent_label)
            {
                for (y, text) in [(lo + 0.2 * (hi - lo), label[0]), (lo, label[1])] {
                    ctx.print(
                        0.0,
                        y,
                        Line::styled(text, Style::default().fg(Color::LightRed)),
                    );
                }
            }
            if let (Some(line), Some(x)) = (&marker_line, marker) {
                ctx.draw(&Path {
                    parts: [&line[..], &[]],
                    color: Color::Yellow,
                });
                ctx.print(
                    x,
                    hi,
                    Line::styled("control on", Style::default().fg(Color::Yellow)),
                );
            }
        },
    );
}

/// Titles without control (the uncontrolled Benettin estimate), longest first.
fn plain_titles(app: &App, estimate: Option<&LyapunovEstimate>, c: f64) -> Vec<String> {
    match estimate {
        Some(e) if e.periods >= LYAPUNOV_CAP => vec![
            format!(
                "λ1 {}  λ2 {} · held after {} periods",
                pm(e.exponents[0], e.error[0], 4),
                pm(e.exponents[1], e.error[1], 4),
                e.periods
            ),
            format!("λ1 {} (held)", pm(e.exponents[0], e.error[0], 3)),
        ],
        Some(e) => {
            let (l, er) = (e.exponents, e.error);
            vec![
                format!(
                    "λ1 {}  λ2 {}  Σ {:+.4} (−c = {:+.3})",
                    pm(l[0], er[0], 4),
                    pm(l[1], er[1], 4),
                    l[0] + l[1],
                    -c
                ),
                format!("λ1 {}  λ2 {}", pm(l[0], er[0], 4), pm(l[1], er[1], 4)),
                format!("λ1 {} λ2 {}", pm(l[0], er[0], 3), pm(l[1], er[1], 3)),
                format!("λ1 {}", pm(l[0], er[0], 3)),
            ]
        }
        None if app.settling > 0 && matches!(app.run_state, RunState::Running) => vec![
            format!("Lyapunov exponents · settling, {} periods", app.settling),
            format!("λ · settling {}", app.settling),
        ],
        None => vec!["Lyapunov exponents · waiting".into(), "λ".into()],
    }
}
