//! Status bar: preset, τ, integrator throughput, render rate, the attractor's classification,
//! paused/running; below it the message, the input prompt or the key hints (as many as fit).

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use super::lyapunov::pm;
use crate::analysis::Attractor;
use crate::tui::app::{App, Mode, RunState};
use crate::tui::keys::{hints, hints_for, Context};

/// 1234 → "1.23k", 2.4e6 → "2.40M".
pub fn si(x: f64) -> String {
    let a = x.abs();
    if a >= 1e9 {
        format!("{:.2}G", x / 1e9)
    } else if a >= 1e6 {
        format!("{:.2}M", x / 1e6)
    } else if a >= 1e3 {
        format!("{:.2}k", x / 1e3)
    } else {
        format!("{x:.0}")
    }
}

/// `period-4`, `chaotic λ1=0.2170±0.0040 D_KY=2.52`, `settling 12`.
pub fn classification(app: &App) -> String {
    if !matches!(app.run_state, RunState::Running | RunState::Paused) {
        return "—".into();
    }
    let Some(a) = &app.attractor else {
        return if app.settling > 0 {
            format!("settling {}", app.settling)
        } else {
            "classifying…".into()
        };
    };
    let est = app.estimate.as_ref();
    match a {
        Attractor::Periodic { period, rotation } if *rotation != 0.0 => {
            format!("period-{period} (rotating {rotation:+})")
        }
        Attractor::Periodic { period, .. } => format!("period-{period}"),
        Attractor::Chaotic => match est {
            Some(e) if e.exponents[1].is_finite() => format!(
                "chaotic λ1={} D_KY={:.2}",
                pm(e.exponents[0], e.error[0], 3),
                e.kaplan_yorke_flow()
            ),
            Some(e) => format!("chaotic λ1={}", pm(e.exponents[0], e.error[0], 3)),
            None => "chaotic".into(),
        },
        Attractor::QuasiPeriodic => match est {
            Some(e) => format!("quasi-periodic λ1={}", pm(e.exponents[0], e.error[0], 3)),
            None => "quasi-periodic".into(),
        },
    }
}

/// Items in display order with a priority (0 kept longest); dropped by priority to fit.
fn fit(items: Vec<(u8, Span<'static>)>, width: usize) -> Line<'static> {
    let sep = " │ ";
    let mut keep: Vec<bool> = vec![true; items.len()];
    let total = |keep: &[bool]| -> usize {
        let n = keep.iter().filter(|k| **k).count();
        items
            .iter()
            .zip(keep)
            .filter(|(_, k)| **k)
            .map(|(s, _)| s.1.width())
            .sum::<usize>()
            + n.saturating_sub(1) * sep.chars().count()
            + 1
    };
    let mut order: Vec<usize> = (0..items.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(items[i].0));
    for i in order {
        if total(&keep) <= width {
            break;
        }
        keep[i] = false;
    }
    let mut spans = vec![Span::raw(" ")];
    for (i, (_, s)) in items.into_iter().enumerate().filter(|(i, _)| keep[*i]) {
        if spans.len() > 1 {
            spans.push(Span::styled(sep, Style::default().fg(Color::DarkGray)));
        }
        let _ = i;
        spans.push(s);
    }
    Line::from(spans)
}

pub fn render(app: &App, area: Rect, buf: &mut Buffer) {
    if area.height == 0 {
        return;
    }
    let dash = "–".to_string();
    let (pps, sps) = match app.rates {
        Some(r) => (si(r.periods_per_second), si(r.steps_per_second)),
        None => (dash.clone(), dash.clone()),
    };
    let fps = app.fps.map_or(dash, |f| format!("{f:.0}"));
    let (state_text, state_style) = match &app.run_state {
        RunState::Running => (
            format!("▶ running {}", app.speed.label()),
            Style::default().fg(Color::LightGreen),
        ),
        RunState::Paused => ("paused".to_string(), Style::default().fg(Color::Yellow)),
        RunState::Diverged(_) => ("diverged".to_string(), Style::default().fg(Color::LightRed)),
        RunState::Panicked(_) => (
            "integrator panicked".to_string(),
            Style::default().fg(Color::LightRed),
        ),
    };
    let bold = Style::default().add_modifier(Modifier::BOLD);
    let mut items = vec![
        (
            0,
            Span::styled(app.preset.name.clone(), bold.fg(Color::LightCyan)),
        ),
        (2, Span::raw(format!("τ {:.1}", app.tau))),
        (3, Span::raw(format!("{pps} periods/s"))),
        (4, Span::raw(format!("{sps} steps/s"))),
        (5, Span::raw(format!("{fps} fps"))),
        (1, Span::styled(classification(app), bold)),
        (0, Span::styled(state_text, state_style)),
    ];
    if let Some(orbit) = app.orbit.status_item() {
        let color = match app.orbit.overlay() {
            Some(o) if o.stability.is_stable() => Color::LightYellow,
            None if app.orbit.failure().is_none() => Color::Gray,
            _ => Color::LightRed,
        };
        items.insert(6, (1, Span::styled(orbit, bold.fg(color))));
    }
    if let Some(text) = super::control::status_text(app) {
        items.insert(
            2,
            (
                1,
                Span::styled(text, Style::default().fg(Color::LightGreen)),
            ),
        );
    }
    let line1 = fit(items, area.width as usize);
    let line2 = match (&app.mode, &app.message) {
        (Mode::Input { buffer }, msg) => {
            let mut spans = vec![Span::styled(
                format!(" {} = {buffer}_", app.selected_label()),
                Style::default().add_modifier(Modifier::REVERSED),
            )];
            spans.push(Span::raw("  Enter apply · Esc cancel"));
            if let Some(m) = msg.as_ref().filter(|m| m.error) {
                spans.push(Span::styled(
                    format!("  {}", m.text),
                    Style::default().fg(Color::LightRed),
                ));
            }
            Line::from(spans)
        }
        (_, Some(m)) => Line::styled(
            format!(" {}", m.text),
            Style::default().fg(if m.error {
                Color::LightRed
            } else {
                Color::Gray
            }),
        ),
        _ => {
            let mut text = String::from(" ");
            let hs = if app.mode == Mode::Bifurcation {
                hints_for(Context::Bifurcation)
            } else {
                hints()
            };
            for h in hs {
                let add = if text.len() > 1 {
                    format!(" · {h}")
                } else {
                    h
                };
                if text.chars().count() + add.chars().count() > area.width as usize {
                    break;
                }
                text.push_str(&add);
            }
            Line::styled(text, Style::default().fg(Color::DarkGray))
        }
    };
    let bar = Style::default().bg(Color::Black);
    Paragraph::new(vec![line1, line2])
        .style(bar)
        .render(area, buf);
}
