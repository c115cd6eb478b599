//! Status bar: preset, τ, integrator throughput, render rate, the attractor's classification,
//! paused/running; below it the message, the input prompt or the key hints (as many as fit).

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use super::pm;
use crate::analysis::Attractor;
use crate::tui::editor::{fmt_value, ParamEditor};
use crate::tui::keys::hint_line;
use crate::tui::live::{Live, RunState};
use crate::tui::message::Message;
use crate::tui::orbit::OrbitState;

/// What the status bar shows.
#[derive(Debug, Clone, Copy)]
pub struct StatusBar<'a> {
    pub preset_name: &'a str,
    pub live: &'a Live,
    pub orbit: &'a OrbitState,
    /// The control and, while typing, the selection and the typed text.
    pub editor: &'a ParamEditor,
    pub message: Option<&'a Message>,
    /// The key hints of the view shown, in priority order.
    pub hints: &'a [String],
}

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
pub fn classification(live: &Live) -> String {
    if !matches!(live.run_state(), RunState::Running | RunState::Paused) {
        return "—".into();
    }
    let Some(a) = &live.traces().attractor else {
        return if live.settling() > 0 {
            format!("settling {}", live.settling())
        } else {
            "classifying…".into()
        };
    };
    let est = live.traces().estimate.as_ref();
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

/// The attractor summary of the parameter column's free rows: the class, the exponents with
/// their error bars and D_KY, the rotation number, the section points gathered, the control
/// effort and the current state.
pub fn attractor_summary(live: &Live) -> Vec<String> {
    if !matches!(live.run_state(), RunState::Running | RunState::Paused) {
        return Vec::new();
    }
    let t = live.traces();
    let mut out = vec!["attractor".to_string(), classification(live)];
    if let Some(e) = &t.estimate {
        out.push(format!("λ1 {}", pm(e.exponents[0], e.error[0], 4)));
        if e.exponents[1].is_finite() {
            out.push(format!("λ2 {}", pm(e.exponents[1], e.error[1], 4)));
            out.push(format!("D_KY {:.3}", e.kaplan_yorke_flow()));
        }
    }
    if let Some(Attractor::Periodic { rotation, .. }) = &t.attractor {
        out.push(format!("rotation number {rotation:+} per Ts"));
    }
    out.push(format!("section points {}", t.section.len()));
    if let Some(c) = live.control_status().filter(|c| c.on) {
        out.push(format!(
            "|u| rms {:.3e}, max {:.3e}",
            c.effort.rms, c.effort.max
        ));
    }
    let [b, v] = live.state();
    out.push(format!("β {:+.4}  v {v:+.4}", crate::model::wrap_angle(b)));
    out.push(format!("τ {:.1}", live.tau()));
    out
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

/// The classification of the single run; in the many-trajectories mode, whose legend
/// classifies each lane, the count of trajectories and that the single run is held.
fn scoped_classification(live: &Live) -> String {
    let m = &live.traces().multi;
    if m.on {
        format!("{} trajectories · single run held", m.lanes.len())
    } else {
        classification(live)
    }
}

pub fn render(bar: &StatusBar, area: Rect, buf: &mut Buffer) {
    if area.height == 0 {
        return;
    }
    let live = bar.live;
    let dash = "–".to_string();
    let (pps, sps) = match live.rates() {
        Some(r) => (si(r.periods_per_second), si(r.steps_per_second)),
        None => (dash.clone(), dash.clone()),
    };
    let fps = live.fps().map_or(dash, |f| format!("{f:.0}"));
    let (state_text, state_style) = match live.run_state() {
        RunState::Running => (
            format!("▶ running {}", live.speed().label()),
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
            Span::styled(bar.preset_name.to_string(), bold.fg(Color::LightCyan)),
        ),
        (2, Span::raw(format!("τ {:.1}", live.tau()))),
        (3, Span::raw(format!("{pps} periods/s"))),
        (4, Span::raw(format!("{sps} steps/s"))),
        (5, Span::raw(format!("{fps} fps"))),
        (1, Span::styled(scoped_classification(live), bold)),
        (0, Span::styled(state_text, state_style)),
    ];
    if let Some(orbit) = bar.orbit.status_item() {
        let color = match bar.orbit.overlay() {
            Some(o) if o.stability.is_stable() => Color::LightYellow,
            None if bar.orbit.failure().is_none() => Color::Gray,
            _ => Color::LightRed,
        };
        items.insert(6, (1, Span::styled(orbit, bold.fg(color))));
    }
    if let Some(text) = control_text(bar.editor, live) {
        items.insert(
            2,
            (
                1,
                Span::styled(text, Style::default().fg(Color::LightGreen)),
            ),
        );
    }
    let line1 = fit(items, area.width as usize);
    let line2 = match (bar.editor.typing(), bar.message) {
        (Some(buffer), msg) => {
            let mut spans = vec![Span::styled(
                format!(" {} = {buffer}_", bar.editor.selected_label()),
                Style::default().add_modifier(Modifier::REVERSED),
            )];
            spans.push(Span::raw(format!("  {}", bar.hints.join(" · "))));
            if let Some(m) = msg.filter(|m| m.error) {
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
        _ => Line::styled(
            hint_line(bar.hints.to_vec(), area.width as usize),
            Style::default().fg(Color::DarkGray),
        ),
    };
    let style = Style::default().bg(Color::Black);
    Paragraph::new(vec![line1, line2])
        .style(style)
        .render(area, buf);
}

/// The status-bar item: "torque on · u rms 0.690 max 0.690" (μ for adaptive control).
fn control_text(editor: &ParamEditor, live: &Live) -> Option<String> {
    if !editor.control().is_active() {
        return None;
    }
    let name = editor.control().scheme.name();
    let word = editor.control_state_word(live.control_status());
    let Some(s) = live.control_status().filter(|_| editor.control_on()) else {
        return Some(format!("control {name} {word}"));
    };
    let mut text = format!("{name} {word}");
    if s.on {
        text.push_str(&format!(
            " · |u| rms {} max {}",
            sig3(s.effort.rms),
            sig3(s.effort.max)
        ));
    }
    if let Some(mu) = s.mu {
        text.push_str(&format!(" · μ={}", fmt_value((mu * 1e4).round() / 1e4)));
    }
    Some(text)
}

/// 3 significant figures: 0.69, 0.0316, 2.41e-6.
fn sig3(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        format!("{x}")
    } else if x.abs() >= 0.01 {
        fmt_value(format!("{x:.3}").parse().unwrap_or(x))
    } else {
        format!("{x:.2e}")
    }
}
