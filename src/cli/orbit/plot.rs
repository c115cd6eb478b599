//! Figures of `pendulab orbit --png/--svg`: the phase portrait with the IHB orbit as markers over
//! the RK4 solution started on it (the paper's Figure 2 "○ IHB, — RK4"), and the branch diagram
//! of a continuation with its Floquet stability and events. Both are drawn in the shared style
//! ([`crate::plot::style`]: stable / unstable / degenerate in the colours, markers and dashes
//! of every other figure, the legend in its own column beside the plot) and written with
//! their provenance by [`crate::cli::output::FigureArgs::save`].

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::Result;
use crate::integrate::{NoTorque, Rk4, Section};
use crate::model::Model;
use crate::periodic::{Branch, EventKind, Floquet, HbOrbit};
use crate::plot::figures::{BETA_LABEL, V_LABEL};
use crate::plot::style::{
    draw_label, draw_line, draw_side_legend, marker_element, padded_range, plot_err,
    split_for_legend, stability_style, tick, Dash, Figure, Key, LegendEntry, Marker, Stability,
    AXIS_SIZE, DEGENERATE, FONT, REFERENCE, TICK_SIZE, TITLE_SIZE,
};

/// The stability class of a Floquet result as the figures draw it.
fn class_of(f: &Floquet) -> Stability {
    if f.stability.is_stable() {
        Stability::Stable
    } else {
        Stability::Unstable
    }
}

/// The IHB orbit and RK4 started on it, in the phase plane (β unwrapped, v).
#[derive(Debug, Clone)]
pub struct OrbitFigure {
    pub title: String,
    /// RK4 from the orbit's x(0) over one orbit period.
    pub rk4: Vec<(f64, f64)>,
    /// The harmonic-balance series at evenly spaced times.
    pub ihb: Vec<(f64, f64)>,
    pub stability: Stability,
    /// The Floquet verdict in words (`stable`, `unstable (multiplier < -1)`).
    pub verdict: String,
}

impl OrbitFigure {
    /// The figure of `orbit`: RK4 over one orbit period from its x(0) at `steps_per_period`
    /// steps per drive period, the series at 72 times.
    pub fn new(
        model: &Model,
        orbit: &HbOrbit,
        floquet: &Floquet,
        steps_per_period: usize,
    ) -> OrbitFigure {
        let per = (orbit.period / model.drive_period()).round().max(1.0) as usize;
        let rk = Rk4::new(*model, Section::Eta, steps_per_period, 0.0);
        let mut x = orbit.state(0.0);
        let mut rk4 = vec![(x[0], x[1])];
        for k in 0..(steps_per_period * per) as u64 {
            x = rk.step(k, x, &NoTorque);
            rk4.push((x[0], x[1]));
        }
        OrbitFigure {
            title: format!(
                "IHB period-{} orbit (N = {} harmonics) and RK4 started on it",
                orbit.config.subharmonic, orbit.config.harmonics
            ),
            rk4,
            ihb: orbit.samples(72).iter().map(|s| (s[1], s[2])).collect(),
            stability: class_of(floquet),
            verdict: floquet.stability.label().to_string(),
        }
    }

    fn legend(&self) -> Vec<LegendEntry> {
        let s = stability_style(self.stability);
        vec![
            LegendEntry::new(
                Key::Line(REFERENCE, Dash::Solid, 1),
                "RK4 started on the orbit",
            ),
            LegendEntry::new(
                Key::Marker(s.marker, s.colour),
                format!("IHB orbit, {}", self.verdict),
            ),
        ]
    }
}

impl Figure for OrbitFigure {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let entries = self.legend();
        let (plot, side) = split_for_legend(area, "orbit", &entries);
        let (x0, x1) = padded_range(self.rk4.iter().chain(&self.ihb).map(|p| p.0));
        let (y0, y1) = padded_range(self.rk4.iter().chain(&self.ihb).map(|p| p.1));
        let mut chart = ChartBuilder::on(&plot)
            .caption(&self.title, (FONT, TITLE_SIZE))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(format!("{BETA_LABEL}, unwrapped"))
            .y_desc(V_LABEL)
            .x_label_formatter(&|x| tick(*x, 2))
            .y_label_formatter(&|y| tick(*y, 2))
            .label_style((FONT, TICK_SIZE))
            .axis_desc_style((FONT, AXIS_SIZE))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_err)?;
        draw_line(
            &mut chart,
            self.rk4.clone(),
            REFERENCE,
            1,
            Dash::Solid,
            None,
        )?;
        let s = stability_style(self.stability);
        chart
            .draw_series(
                self.ihb
                    .iter()
                    .map(|p| marker_element(s.marker, *p, 4, s.colour)),
            )
            .map_err(plot_err)?;
        draw_side_legend(&side, "orbit", &entries, 40)
    }
}

/// One stretch of a branch of one stability class.
#[derive(Debug, Clone)]
pub struct Stretch {
    pub stability: Stability,
    /// (parameter, amplitude).
    pub points: Vec<(f64, f64)>,
}

/// A located event on a branch: its kind's words, the point and its value.
#[derive(Debug, Clone)]
pub struct EventMark {
    pub kind: EventKind,
    pub at: (f64, f64),
}

/// The branches of a continuation: amplitude against the parameter, stable stretches solid
/// blue, unstable ones dashed vermilion, each branch's points marked by its own marker (the
/// period tells the branches apart in greyscale), folds and period doublings marked (grey: a
/// multiplier on the unit circle) and labelled beside the mark.
#[derive(Debug, Clone)]
pub struct BranchFigure {
    pub title: String,
    /// The continued parameter's axis label.
    pub param_label: String,
    /// Per branch: its period q and its stretches.
    pub branches: Vec<(usize, Vec<Stretch>)>,
    pub events: Vec<EventMark>,
}

/// The marker of the events of `kind`.
fn event_marker(kind: EventKind) -> Marker {
    match kind {
        EventKind::Fold => Marker::Square,
        EventKind::PeriodDoubling => Marker::Diamond,
        EventKind::NeimarkSacker => Marker::Plus,
    }
}

/// The marker of branch `i` (circles for the first, crosses, then triangles).
fn branch_marker(i: usize) -> Marker {
    [Marker::Circle, Marker::Cross, Marker::Triangle][i % 3]
}

impl BranchFigure {
    /// The figure of `branches` continued in the parameter `param_label` names.
    pub fn new(param_label: String, branches: &[Branch]) -> BranchFigure {
        let mut out = Vec::new();
        let mut events = Vec::new();
        for b in branches {
            let q = b.points[0].orbit.config.subharmonic;
            let mut stretches: Vec<Stretch> = Vec::new();
            for p in &b.points {
                let s = class_of(&p.floquet);
                let xy = (p.param, p.amplitude);
                match stretches.last_mut() {
                    Some(last) if last.stability == s => last.points.push(xy),
                    Some(last) => {
                        // the stretches meet: the new one starts where the last one ends
                        let joint = *last.points.last().unwrap_or(&xy);
                        stretches.push(Stretch {
                            stability: s,
                            points: vec![joint, xy],
                        });
                    }
                    None => stretches.push(Stretch {
                        stability: s,
                        points: vec![xy],
                    }),
                }
            }
            out.push((q, stretches));
            events.extend(b.events.iter().map(|e| EventMark {
                kind: e.kind,
                at: (e.param, e.orbit.amplitude()),
            }));
        }
        BranchFigure {
            title: "Harmonic-balance branches with their Floquet stability".into(),
            param_label,
            branches: out,
            events,
        }
    }

    fn legend(&self) -> Vec<LegendEntry> {
        let mut entries = Vec::new();
        for (i, (q, stretches)) in self.branches.iter().enumerate() {
            for s in [Stability::Stable, Stability::Unstable] {
                if stretches.iter().any(|t| t.stability == s) {
                    let st = stability_style(s);
                    entries.push(LegendEntry::new(
                        Key::LineMarker(st.colour, st.dash, branch_marker(i)),
                        format!("period-{q}, {}", st.words),
                    ));
                }
            }
        }
        for kind in [
            EventKind::Fold,
            EventKind::PeriodDoubling,
            EventKind::NeimarkSacker,
        ] {
            if self.events.iter().any(|e| e.kind == kind) {
                entries.push(LegendEntry::new(
                    Key::Marker(event_marker(kind), DEGENERATE),
                    kind.label(),
                ));
            }
        }
        entries
    }
}

impl Figure for BranchFigure {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let entries = self.legend();
        let (plot, side) = split_for_legend(area, "branch", &entries);
        let all = || {
            self.branches
                .iter()
                .flat_map(|(_, s)| s.iter().flat_map(|t| t.points.iter().copied()))
        };
        let (x0, x1) = padded_range(all().map(|p| p.0));
        let (y0, y1) = padded_range(all().map(|p| p.1));
        let mut chart = ChartBuilder::on(&plot)
            .caption(&self.title, (FONT, TITLE_SIZE))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(&self.param_label)
            .y_desc("amplitude of β (rad)")
            .x_label_formatter(&|x| tick(*x, 3))
            .y_label_formatter(&|y| tick(*y, 3))
            .label_style((FONT, TICK_SIZE))
            .axis_desc_style((FONT, AXIS_SIZE))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_err)?;
        for (i, (_, stretches)) in self.branches.iter().enumerate() {
            let m = branch_marker(i);
            for t in stretches {
                let st = stability_style(t.stability);
                draw_line(&mut chart, t.points.clone(), st.colour, 2, st.dash, None)?;
                // a marker every few points tells the branches apart
                let step = (t.points.len() / 8).max(1);
                chart
                    .draw_series(
                        t.points
                            .iter()
                            .skip(step / 2)
                            .step_by(step)
                            .map(|p| marker_element(m, *p, 3, st.colour)),
                    )
                    .map_err(plot_err)?;
            }
        }
        for e in &self.events {
            let m = event_marker(e.kind);
            chart
                .draw_series([
                    marker_element(m, e.at, 7, WHITE),
                    marker_element(m, e.at, 5, DEGENERATE),
                ])
                .map_err(plot_err)?;
            draw_label(
                &mut chart,
                e.at,
                &format!("{} at {}", e.kind.label(), tick(e.at.0, 4)),
                10,
            )?;
        }
        draw_side_legend(&side, "branch", &entries, 40)
    }
}
