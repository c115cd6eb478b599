//! What the dashboard shows of the chaos control (docs/model.md §5): the scheme's parameters under
//! the model parameters, the effort in the status bar, and in the Lyapunov pane the line
//! λ1 + λ2 must follow under control (−c + ⟨∂u/∂v⟩, the mean divergence of the controlled
//! flow), the moment the control came on, and which exponent is shown for the schemes whose
//! state is larger than (β, v).

use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;

use super::lyapunov::pm;
use crate::control::SchemeKind;
use crate::tui::app::{fmt_value, App, Mode};
use crate::tui::worker::ControlStatus;

/// "on", "off" or "armed (τ ≥ start)".
pub fn state_word(app: &App) -> String {
    if !app.control_on {
        return "off".into();
    }
    match &app.control_status {
        Some(s) if s.on => "on".into(),
        Some(_) => format!("armed, on at τ ≥ {}", fmt_value(app.control.start)),
        None => "on".into(),
    }
}

/// The control section of the parameters panel: a heading and the active scheme's keys.
pub fn panel_lines(app: &App, wide: bool) -> Vec<Line<'static>> {
    let dim = Style::default().fg(Color::Gray);
    if !app.control.is_active() {
        return vec![Line::styled("control: none (1-6)", dim)];
    }
    let mut lines = vec![Line::styled(
        format!("control: {} {}", app.control.scheme.name(), state_word(app)),
        Style::default().fg(if app.control_on {
            Color::LightGreen
        } else {
            Color::Gray
        }),
    )];
    let keys = app.control_keys();
    let entries = app.control.entries();
    for (i, key) in keys.iter().enumerate() {
        let selected = app.control_selected == Some(i);
        let value =
            entries
                .iter()
                .find(|(k, _)| k == key)
                .map_or_else(String::new, |(_, v)| match v.parse::<f64>() {
                    Ok(x) if *key != "orbit_transient" => fmt_value(x),
                    _ => v.clone(),
                });
        let value_text = match (&app.mode, selected) {
            (Mode::Input { buffer }, true) => format!("{buffer}_"),
            _ => value,
        };
        let numeric = app.control.get(key).is_some() || *key == "tau_d";
        let step = if numeric {
            format!(" ±{}", fmt_value(app.control_step(key)))
        } else {
            String::new()
        };
        let mark = if selected { "▶" } else { " " };
        let text = if wide {
            format!("{mark} {key:<12}{value_text:>10}{step}")
        } else {
            format!("{mark}{key:<9}{value_text:>8}{step}")
        };
        let mut style = Style::default().fg(Color::LightCyan);
        if selected {
            style = style.add_modifier(Modifier::REVERSED | Modifier::BOLD);
        }
        lines.push(Line::styled(text, style));
    }
    lines
}

/// The status-bar item: "torque on · u rms 0.690 max 0.690" (μ for adaptive control).
pub fn status_text(app: &App) -> Option<String> {
    if !app.control.is_active() {
        return None;
    }
    let name = app.control.scheme.name();
    let Some(s) = app.control_status.as_ref().filter(|_| app.control_on) else {
        return Some(format!("control {name} {}", state_word(app)));
    };
    let mut text = format!("{name} {}", state_word(app));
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

/// The line λ1 + λ2 follows and its label: −c, or −c + ⟨∂u/∂v⟩ with a Jacobian-carrying law.
pub fn reference_line(app: &App) -> (f64, &'static str) {
    match app.control_status.as_ref().and_then(|s| s.mean_divergence) {
        Some(d) => (d, "−c+⟨∂u/∂v⟩"),
        None => (-app.params.c, "−c"),
    }
}

/// Whether only λ1 is available (two trajectories: delayed, adaptive).
pub fn lambda1_only(status: &ControlStatus) -> bool {
    matches!(status.scheme, SchemeKind::Delayed | SchemeKind::Adaptive)
}

/// What λ1 is when it is the only exponent shown (drawn inside the Lyapunov pane, so narrow
/// panes keep it).
pub fn exponent_label(status: &ControlStatus) -> Option<[&'static str; 2]> {
    match status.scheme {
        SchemeKind::Delayed => Some(["λ1: largest exponent", "of the delay system"]),
        SchemeKind::Adaptive => Some(["λ1: largest exponent", "of (β, v, μ)"]),
        _ => None,
    }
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

/// Titles of the Lyapunov pane under control, longest first.
pub fn lyapunov_titles(app: &App, status: &ControlStatus) -> Vec<String> {
    let name = status.scheme.name();
    let on = match (status.on_at_period, status.on_at_tau) {
        (Some(p), Some(t)) => format!(" · on at period {p} (τ={t:.1})"),
        _ => String::new(),
    };
    let Some(e) = &app.estimate else {
        return vec![
            format!("Lyapunov exponents · {name} · settling {}", app.settling),
            format!("λ · {name}"),
        ];
    };
    let (l, er) = (e.exponents, e.error);
    if lambda1_only(status) {
        let what = if status.scheme == SchemeKind::Delayed {
            "largest exponent of the delay system"
        } else {
            "largest exponent (β, v, μ)"
        };
        vec![
            format!("λ1 {} · {what} · {name}{on}", pm(l[0], er[0], 4)),
            format!("λ1 {} · {what}", pm(l[0], er[0], 4)),
            format!("λ1 {} ({name})", pm(l[0], er[0], 3)),
        ]
    } else {
        let (r, label) = reference_line(app);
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
