//! Running Lyapunov exponents (Benettin, docs/model.md §4) against the periods averaged: λ1, λ2,
//! their sum and the line −c the sum must follow (the flow's divergence is −c everywhere).
//! Under control (docs/model.md §5) the sum follows −c + ⟨∂u/∂v⟩, the mean divergence of the
//! controlled flow, the moment the control came on is marked; under delayed feedback the pane
//! plots λ1, λ2 of the delay system and their sum (no divergence line: the history segment's
//! contraction is not a pointwise divergence) and lists all k exponents of its spectrum with
//! their error bars, and under adaptive control λ1 only, saying which exponent it is.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};

use super::axes::{Dash, DashedPath, Path};
use super::{axis_label, held_titles, plot, pm, Look};
use crate::analysis::lyapunov::SpectrumEstimate;
use crate::analysis::LyapunovEstimate;
use crate::control::SchemeKind;
use crate::tui::live::{Live, RunState};
use crate::tui::protocol::ControlStatus;
use crate::tui::traces::LyapunovSeries;
use crate::tui::worker::LYAPUNOV_CAP;

/// The curves of the pane, as the legend lists them: name, colour and a line style that tells
/// them apart without colour.
const CURVES: [(&str, Color, Dash); 4] = [
    ("λ1", Color::LightRed, Dash::Solid),
    ("λ2", Color::LightBlue, Dash::Dashed),
    ("Σλ", Color::Gray, Dash::Dotted),
    ("−c", Color::Magenta, Dash::DashDot),
];

/// The legend: each curve's line style and name in its colour (`reference` names the line
/// the sum follows: −c, or −c+⟨∂u/∂v⟩ under control; `None` when there is none).
fn legend(reference: Option<&'static str>) -> Line<'static> {
    let spans = CURVES.iter().flat_map(|&(name, color, dash)| {
        let name = if name == "−c" {
            reference
        } else {
            Some(name)
        };
        name.map(|name| {
            [
                Span::styled(dash.swatch(), Style::default().fg(color)),
                Span::styled(format!("{name} "), Style::default().fg(color)),
            ]
        })
        .into_iter()
        .flatten()
    });
    Line::from(spans.collect::<Vec<_>>())
}

/// y range covering the latter four fifths of the curves, 0 and the line λ1 + λ2 follows
/// (`reference`: −c, or −c + ⟨∂u/∂v⟩ under control), with a margin.
fn y_range(s: &LyapunovSeries, reference: f64) -> [f64; 2] {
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

/// The pane; `c` is the damping of the current parameters.
pub fn render(live: &Live, c: f64, look: Look, area: Rect, buf: &mut Buffer) {
    let s = &live.traces().lyapunov;
    let estimate = live.traces().estimate.as_ref();
    let status = live.control_status();
    let titles = match (status, estimate) {
        (Some(cs), e) if e.is_none_or(|e| e.periods < LYAPUNOV_CAP) => lyapunov_titles(live, c, cs),
        (_, e) => plain_titles(live, e, c),
    };
    let titles = held_titles(titles, live.traces().multi.on);
    let (reference, reference_label) = reference_line(status, c);
    let marker = status.and_then(|cs| cs.on_at_period).map(|p| p as f64);
    let two_trajectories = status.is_some_and(lambda1_only);
    let no_reference = two_trajectories || status.is_some_and(is_delay_system);
    let x_max = s.lambda1.last().map_or(1.0, |p| p.0.max(1.0));
    let minus_c = [(0.0, reference), (x_max, reference)];
    let zero = [(0.0, 0.0), (x_max, 0.0)];
    let [lo, hi] = y_range(s, reference);
    let marker_line = marker.map(|x| [(x, lo), (x, hi)]);
    let round = |x: f64| axis_label((x * 100.0).round() / 100.0);
    plot(
        look,
        area,
        buf,
        &titles,
        [0.0, x_max],
        [lo, hi],
        &["0".into(), format!("{} periods", x_max as u64)],
        &[round(lo), round(hi)],
        |ctx| {
            let reference_line: &[(f64, f64)] = if no_reference { &[] } else { &minus_c };
            ctx.draw(&Path {
                parts: [&zero[..], &[]],
                color: Color::DarkGray,
            });
            ctx.layer();
            for (data, (_, color, dash)) in
                [reference_line, &s.sum[..], &s.lambda2[..], &s.lambda1[..]]
                    .into_iter()
                    .zip(CURVES.iter().rev())
            {
                ctx.draw(&DashedPath {
                    parts: [data, &[]],
                    color: *color,
                    dash: *dash,
                });
                ctx.layer();
            }
            if !two_trajectories {
                let reference = (!no_reference).then_some(reference_label);
                ctx.print(0.0, lo, legend(reference));
            }
            if status.is_some() && !no_reference {
                ctx.print(
                    0.0,
                    reference,
                    Line::styled(reference_label, Style::default().fg(Color::Magenta)),
                );
            }
            if let Some(label) = status.and_then(exponent_label) {
                // above the legend when there is one
                let base = if two_trajectories {
                    lo
                } else {
                    lo + 0.2 * (hi - lo)
                };
                let top = base + 0.2 * (label.len() - 1) as f64 * (hi - lo);
                for (i, text) in label.into_iter().enumerate() {
                    let y = top - 0.2 * i as f64 * (hi - lo);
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
fn plain_titles(live: &Live, estimate: Option<&LyapunovEstimate>, c: f64) -> Vec<String> {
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
        None if live.settling() > 0 && matches!(live.run_state(), RunState::Running) => vec![
            format!("Lyapunov exponents · settling, {} periods", live.settling()),
            format!("λ · settling {}", live.settling()),
        ],
        None => vec!["Lyapunov exponents · waiting".into(), "λ".into()],
    }
}

/// The line λ1 + λ2 follows and its label: −c, or −c + ⟨∂u/∂v⟩ with a Jacobian-carrying law.
fn reference_line(status: Option<&ControlStatus>, c: f64) -> (f64, &'static str) {
    match status.and_then(|s| s.mean_divergence) {
        Some(d) => (d, "−c+⟨∂u/∂v⟩"),
        None => (-c, "−c"),
    }
}

/// Whether only λ1 is available (two trajectories: adaptive).
fn lambda1_only(status: &ControlStatus) -> bool {
    status.scheme == SchemeKind::Adaptive
}

/// Whether the exponents are the delay system's (delayed feedback).
fn is_delay_system(status: &ControlStatus) -> bool {
    status.scheme == SchemeKind::Delayed
}

/// What the exponents are when they are not the flow's in (β, v) (drawn inside the Lyapunov
/// pane, so narrow panes keep it); under delayed feedback with its spectrum, a third line with
/// the exponents past λ2.
fn exponent_label(status: &ControlStatus) -> Option<Vec<String>> {
    match status.scheme {
        SchemeKind::Delayed => {
            let mut lines: Vec<String> = status
                .spectrum
                .as_ref()
                .and_then(rest_of_spectrum)
                .into_iter()
                .collect();
            lines.extend([
                "λ1, λ2: largest exponents".into(),
                "of the delay system".into(),
            ]);
            Some(lines)
        }
        SchemeKind::Adaptive => Some(vec!["λ1: largest exponent".into(), "of (β, v, μ)".into()]),
        _ => None,
    }
}

/// The exponents of a spectrum past λ2 with their error bars (None when there are none).
fn rest_of_spectrum(s: &SpectrumEstimate) -> Option<String> {
    let rest: Vec<String> = (2..s.exponents.len())
        .map(|i| format!("λ{} {}", i + 1, pm(s.exponents[i], s.error[i], 3)))
        .collect();
    (!rest.is_empty()).then(|| rest.join("  "))
}

/// Every exponent of a spectrum with its error bar to `digits` decimals.
fn spectrum_text(s: &SpectrumEstimate, digits: usize) -> String {
    (0..s.exponents.len())
        .map(|i| format!("λ{} {}", i + 1, pm(s.exponents[i], s.error[i], digits)))
        .collect::<Vec<_>>()
        .join("  ")
}

/// Titles of the Lyapunov pane under control, longest first.
fn lyapunov_titles(live: &Live, c: f64, status: &ControlStatus) -> Vec<String> {
    let name = status.scheme.name();
    let on = match (status.on_at_period, status.on_at_tau) {
        (Some(p), Some(t)) => format!(" · on at period {p} (τ={t:.1})"),
        _ => String::new(),
    };
    let Some(e) = &live.traces().estimate else {
        return vec![
            format!("Lyapunov exponents · {name} · settling {}", live.settling()),
            format!("λ · {name}"),
        ];
    };
    let (l, er) = (e.exponents, e.error);
    if is_delay_system(status) {
        let what = "delay system";
        let all = status
            .spectrum
            .as_ref()
            .filter(|s| s.exponents.len() > 2)
            .map(|s| {
                [
                    format!("{} · {what} · {name}{on}", spectrum_text(s, 4)),
                    format!("{} · {what}", spectrum_text(s, 3)),
                ]
            });
        all.into_iter()
            .flatten()
            .chain([
                format!(
                    "λ1 {}  λ2 {}  Σ {:+.4} · {what} · {name}{on}",
                    pm(l[0], er[0], 4),
                    pm(l[1], er[1], 4),
                    l[0] + l[1],
                ),
                format!(
                    "λ1 {}  λ2 {} · {what} · {name}",
                    pm(l[0], er[0], 4),
                    pm(l[1], er[1], 4)
                ),
                format!(
                    "λ1 {} λ2 {} ({name})",
                    pm(l[0], er[0], 3),
                    pm(l[1], er[1], 3)
                ),
                format!("λ1 {}", pm(l[0], er[0], 3)),
            ])
            .collect()
    } else if lambda1_only(status) {
        let what = "largest exponent (β, v, μ)";
        vec![
            format!("λ1 {} · {what} · {name}{on}", pm(l[0], er[0], 4)),
            format!("λ1 {} · {what}", pm(l[0], er[0], 4)),
            format!("λ1 {} ({name})", pm(l[0], er[0], 3)),
        ]
    } else {
        let (r, label) = reference_line(Some(status), c);
        vec![
            format!(
                "λ1 {}  λ2 {}  Σ {:+.4} ({label} = {r:+.3}) · {name}{on}",
                pm(l[0], er[0], 4),
                pm(l[1], er[1], 4),
                l[0] + l[1],
            ),
            format!(
                "λ1 {}  λ2 {}  Σ {:+.4} ({label} = {r:+.3})",
                pm(l[0], er[0], 4),
                pm(l[1], er[1], 4),
                l[0] + l[1],
            ),
            format!(
                "λ1 {}  λ2 {} · {name}",
                pm(l[0], er[0], 4),
                pm(l[1], er[1], 4)
            ),
            format!("λ1 {} λ2 {}", pm(l[0], er[0], 3), pm(l[1], er[1], 3)),
            format!("λ1 {}", pm(l[0], er[0], 3)),
        ]
    }
}
