//! The analysis popup (key `a`) over the plots: the relative equilibria of the
//! autonomous system with their stability by Lyapunov's direct method and their linearised
//! eigenvalues (paper §3, docs/model.md §4), the upright condition −aρ² > 1 with ρ* (paper (3.9)),
//! and the Melnikov threshold γ_crit = c·(γ/c)_crit at the current η next to the current γ
//! (paper §5), or why it does not apply: [`analytic::summary`](crate::analytic::summary),
//! computed when the popup opens and once per parameter change while it is open; nothing is
//! computed per frame.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Clear, Paragraph, Widget};

use crate::analytic::{summary, upright_criterion, AnalysisSummary, EquilibriumLine};
use crate::model::Params;
use crate::tui::editor::fmt_value;
use crate::tui::panes::centered;

/// The popup's content and the parameters it was computed for.
#[derive(Debug, Clone)]
pub struct AnalysisView {
    pub params: Params,
    /// The summary, or why it could not be computed.
    pub summary: Result<AnalysisSummary, String>,
    /// Which side of the upright condition −aρ² > 1 (paper (3.9)) the parameters are on.
    pub upright: String,
}

impl AnalysisView {
    /// Compute the summary of `params` (a few milliseconds: called once per parameter change).
    pub fn of(params: &Params) -> Self {
        AnalysisView {
            params: *params,
            summary: summary(params).map_err(|e| e.to_string()),
            upright: upright_criterion(params).verdict,
        }
    }
}

/// The popup: open (with its content) or closed.
#[derive(Debug, Clone, Default)]
pub struct AnalysisPopup {
    view: Option<AnalysisView>,
}

impl AnalysisPopup {
    /// The content while open.
    pub fn view(&self) -> Option<&AnalysisView> {
        self.view.as_ref()
    }

    /// `a`: open on `params`, or close.
    pub fn toggle(&mut self, params: &Params) {
        self.view = match self.view {
            Some(_) => None,
            None => Some(AnalysisView::of(params)),
        }
    }

    /// Close; false if it was not open.
    pub fn close(&mut self) -> bool {
        self.view.take().is_some()
    }

    /// The parameters changed to `params`: the open popup is recomputed.
    pub fn params_changed(&mut self, params: &Params) {
        if self.view.as_ref().is_some_and(|a| a.params != *params) {
            self.view = Some(AnalysisView::of(params));
        }
    }

    /// Draw the popup centred over `area` (the plots), if it is open.
    pub fn render(&self, preset_name: &str, area: Rect, buf: &mut Buffer) {
        let Some(view) = &self.view else {
            return;
        };
        let width = area.width.min(MAX_WIDTH);
        let all: Vec<Line> = lines(view)
            .into_iter()
            .flat_map(|l| wrap(l, width.saturating_sub(2) as usize))
            .collect();
        let rect = centered(area, width, all.len() as u16 + 2);
        if rect.width < 10 || rect.height < 3 {
            return;
        }
        Clear.render(rect, buf);
        Paragraph::new(all)
            .block(
                Block::default()
                    .borders(Borders::ALL)
                    .border_style(Style::default().fg(Color::LightCyan))
                    .title(format!("Analysis · {preset_name} · a or Esc closes")),
            )
            .render(rect, buf);
    }
}

/// Widest the popup gets.
const MAX_WIDTH: u16 = 96;

fn heading(text: &str) -> Line<'static> {
    Line::styled(
        text.to_string(),
        Style::default()
            .fg(Color::LightCyan)
            .add_modifier(Modifier::BOLD),
    )
}

/// "+1.0200, −1.2200" for a real pair, "−0.1000 ± 0.8888i" for a complex one.
pub fn eigenvalues_label(e: &[[f64; 2]; 2]) -> String {
    let [[r0, i0], [r1, _]] = *e;
    if i0 != 0.0 {
        format!("{r0:+.4} ± {:.4}i", i0.abs())
    } else {
        format!("{r0:+.4}, {r1:+.4}")
    }
}

fn equilibrium_line(e: &EquilibriumLine) -> Line<'static> {
    let color = if e.stability.contains("unstable") || e.stability.contains("undecided") {
        Color::LightRed
    } else {
        Color::LightGreen
    };
    Line::from(vec![
        Span::raw(format!(
            "  {:>8}  {:<20}  ",
            format!("{:+.4}", e.beta),
            eigenvalues_label(&e.eigenvalues)
        )),
        Span::styled(e.stability.clone(), Style::default().fg(color)),
    ])
}

/// The Melnikov lines: threshold, the current γ against it, or why there is none.
fn melnikov_lines(s: &AnalysisSummary) -> Vec<Line<'static>> {
    let mut out = vec![heading(&format!(
        "Melnikov threshold at η = {}, c = {} (transverse homoclinic intersections)",
        fmt_value(s.eta),
        fmt_value(s.c)
    ))];
    match (s.gamma_crit, s.gamma_over_c_crit) {
        (Some(g), Some(r)) => {
            out.push(Line::raw(format!(
                "  (γ/c)_crit = {} → γ_crit = {}{}",
                fmt_value(r),
                fmt_value(g),
                s.critical_orbit
                    .as_ref()
                    .map_or(String::new(), |o| format!(" ({o})"))
            )));
            let (side, color) = if s.gamma > g {
                (
                    "> γ_crit: the manifolds intersect (to first order), chaos possible",
                    Color::LightRed,
                )
            } else if s.gamma < g {
                (
                    "< γ_crit: no transverse intersection (to first order)",
                    Color::LightGreen,
                )
            } else {
                ("= γ_crit: tangency", Color::Yellow)
            };
            out.push(Line::from(vec![
                Span::raw(format!("  current γ = {} ", fmt_value(s.gamma))),
                Span::styled(side, Style::default().fg(color)),
            ]));
        }
        _ => out.push(Line::styled(
            format!(
                "  not available (current γ = {}): see the note below",
                fmt_value(s.gamma)
            ),
            Style::default().fg(Color::Yellow),
        )),
    }
    out
}

/// The popup's lines.
pub fn lines(view: &AnalysisView) -> Vec<Line<'static>> {
    let s = match &view.summary {
        Ok(s) => s,
        Err(e) => {
            return vec![Line::styled(
                format!("analysis not available: {e}"),
                Style::default().fg(Color::LightRed),
            )]
        }
    };
    let mut out = vec![heading(
        "Relative equilibria of β'' = F(β) (d = γ = 0), Lyapunov's direct method",
    )];
    out.push(Line::styled(
        format!("  {:>8}  {:<20}  stability", "β", "eigenvalues"),
        Style::default().fg(Color::Gray),
    ));
    if s.equilibria.is_empty() {
        out.push(Line::raw("  none found in (−π, π]"));
    }
    out.extend(s.equilibria.iter().map(equilibrium_line));
    out.push(Line::raw(""));
    out.push(heading("Upright position β = 0 (paper (3.9))"));
    out.push(Line::raw(format!("  {}", view.upright)));
    out.push(Line::raw(""));
    out.extend(melnikov_lines(s));
    if !s.notes.is_empty() {
        out.push(Line::raw(""));
        for n in &s.notes {
            out.push(Line::styled(
                format!("note: {}", dashboard_advice(n)),
                Style::default().fg(Color::Yellow),
            ));
        }
    }
    out
}

/// The command-line advice of the analysis ("rerun with --set d=0") as the dashboard's key.
pub fn dashboard_advice(note: &str) -> String {
    match note.split_once("; rerun with --set d=0") {
        Some((before, after)) => format!("{before}{after} (z sets d = 0)"),
        None => note.to_string(),
    }
}

/// Word-wrap `line` to `width` columns, keeping the styles of its spans; continuation rows
/// are indented by two columns. Wrapping here (not in the Paragraph) makes the popup's height
/// exact.
pub fn wrap(line: Line<'static>, width: usize) -> Vec<Line<'static>> {
    let width = width.max(8);
    if line.width() <= width {
        return vec![line];
    }
    const INDENT: &str = "  ";
    let mut rows: Vec<Vec<Span<'static>>> = vec![Vec::new()];
    let mut used = 0usize;
    for span in line.spans {
        let style = span.style;
        // words with their trailing spaces
        let mut words: Vec<String> = Vec::new();
        for (i, part) in span.content.split(' ').enumerate() {
            if i > 0 {
                match words.last_mut() {
                    Some(w) => w.push(' '),
                    None => words.push(" ".into()),
                }
                words.push(String::new());
            }
            if let Some(w) = words.last_mut() {
                w.push_str(part);
            } else {
                words.push(part.to_string());
            }
        }
        for word in words.into_iter().filter(|w| !w.is_empty()) {
            let mut word = word;
            loop {
                let n = word.chars().count();
                let bare = word.trim_end().chars().count();
                if used + bare <= width {
                    used += n;
                    rows.last_mut().unwrap().push(Span::styled(word, style));
                    break;
                }
                if used > INDENT.len() || (used > 0 && rows.len() == 1) {
                    trim_row_end(rows.last_mut().unwrap());
                    rows.push(vec![Span::raw(INDENT)]);
                    used = INDENT.len();
                    continue;
                }
                // longer than a whole row: split it
                let head: String = word.chars().take(width - used).collect();
                word = word.chars().skip(width - used).collect();
                rows.last_mut().unwrap().push(Span::styled(head, style));
                rows.push(vec![Span::raw(INDENT)]);
                used = INDENT.len();
            }
        }
    }
    rows.into_iter().map(Line::from).collect()
}

/// Drop the spaces at the end of a finished row.
fn trim_row_end(row: &mut [Span<'static>]) {
    if let Some(last) = row.last_mut() {
        let trimmed = last.content.trim_end().to_string();
        last.content = trimmed.into();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(l: &Line) -> String {
        l.spans.iter().map(|s| s.content.as_ref()).collect()
    }

    #[test]
    fn command_line_advice_becomes_the_key() {
        let note =
            "Melnikov: d must be 0: the spin modulation is left out; rerun with --set d=0, got 0.2";
        let shown = dashboard_advice(note);
        assert!(!shown.contains("--set"), "{shown}");
        assert!(shown.ends_with("got 0.2 (z sets d = 0)"), "{shown}");
        assert_eq!(dashboard_advice("no advice"), "no advice");
    }

    #[test]
    fn wrapping_keeps_every_word_and_fits() {
        let line = Line::from(vec![
            Span::raw("note: the current γ = 1.9 "),
            Span::styled(
                "is above the threshold of a rather long orbit name",
                Style::default().fg(Color::Red),
            ),
        ]);
        let before = text(&line);
        let rows = wrap(line, 20);
        assert!(rows.len() > 2);
        for r in &rows {
            assert!(r.width() <= 20, "{:?} is {} wide", text(r), r.width());
        }
        let joined: Vec<String> = rows.iter().map(|r| text(r).trim().to_string()).collect();
        assert_eq!(joined.join(" "), before.trim());
        // a word longer than a row is split, not lost
        let long = wrap(Line::raw("x".repeat(30)), 12);
        assert_eq!(long.iter().map(|r| text(r).trim().len()).sum::<usize>(), 30);
        assert!(long.iter().all(|r| r.width() <= 12));
    }
}
