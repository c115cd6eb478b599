//! The figures of the analysis commands, each a plain data struct that draws itself in the
//! shared style ([`super::style`]): the phase portrait and time history of `simulate`, the
//! section points of `poincare`, the power spectrum of `spectrum`, the running exponents of
//! `lyapunov` and the λ1 / effort curves of `control-scan`. Write one with
//! [`super::style::save`].

use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::{
    attractor_style, draw_legend, draw_line, empty_corner, legend_room, log_ticks, marker_element,
    padded_range, plot_err, series_colour, series_marker, tick, AttractorClass, Dash, Figure,
    Marker, AXIS_SIZE, FONT, REFERENCE, TICK_SIZE, TITLE_SIZE, UNSTABLE,
};
use crate::error::Result;

/// The axis label of the angle.
pub const BETA_LABEL: &str = "β (rad)";
/// The axis label of the angular velocity.
pub const V_LABEL: &str = "v = dβ/dτ (rad per unit τ)";
/// The axis label of time.
pub const TAU_LABEL: &str = "τ (dimensionless time)";

/// The fraction of (lo, hi) at x.
fn fraction(x: f64, (lo, hi): (f64, f64)) -> f64 {
    (x - lo) / (hi - lo)
}

/// Split a polyline into pieces where β jumps by more than π (a wrap of the angle).
fn unwrap_pieces(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for (i, p) in points.iter().enumerate() {
        if i > 0 && (p.0 - points[i - 1].0).abs() > std::f64::consts::PI {
            out.push(Vec::new());
        }
        if let Some(last) = out.last_mut() {
            last.push(*p);
        }
    }
    out.retain(|p| p.len() > 1);
    out
}

/// The phase portrait (β wrapped to (−π, π], v) of `simulate --png`.
#[derive(Debug, Clone)]
pub struct PhasePortrait {
    pub title: String,
    /// (β wrapped, v) in time order.
    pub points: Vec<(f64, f64)>,
}

impl Figure for PhasePortrait {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let pi = std::f64::consts::PI;
        let (y0, y1) = padded_range(self.points.iter().map(|p| p.1));
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, (FONT, TITLE_SIZE))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(-pi..pi, y0..y1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(BETA_LABEL)
            .y_desc(V_LABEL)
            .x_label_formatter(&|x| tick(*x, 2))
            .y_label_formatter(&|y| tick(*y, 2))
            .label_style((FONT, TICK_SIZE))
            .axis_desc_style((FONT, AXIS_SIZE))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_err)?;
        let colour = series_colour(0);
        for (i, piece) in unwrap_pieces(&self.points).into_iter().enumerate() {
            let label = (i == 0).then_some("trajectory after the transient");
            draw_line(&mut chart, piece, colour, 1, Dash::Solid, label)?;
        }
        if let Some(first) = self.points.first() {
            chart
                .draw_series([marker_element(Marker::Circle, *first, 4, UNSTABLE)])
                .map_err(plot_err)?
                .label("first recorded state")
                .legend(|(x, y)| Circle::new((x + 11, y), 4, UNSTABLE.filled()));
        }
        let corner = empty_corner(
            self.points
                .iter()
                .map(|p| (fraction(p.0, (-pi, pi)), fraction(p.1, (y0, y1)))),
        );
        draw_legend(&mut chart, corner)
    }
}

/// The time history β(τ) and v(τ) of `simulate --time-history`, one panel each.
#[derive(Debug, Clone)]
pub struct TimeHistory {
    pub title: String,
    /// (τ, β, v) in time order, β as integrated (unwrapped).
    pub samples: Vec<[f64; 3]>,
}

impl Figure for TimeHistory {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let h = area.dim_in_pixel().1;
        let (top, bottom) = area.split_vertically(h / 2);
        let (t0, t1) = padded_range(self.samples.iter().map(|s| s[0]));
        for (i, (panel, label)) in [(&top, BETA_LABEL), (&bottom, V_LABEL)]
            .into_iter()
            .enumerate()
        {
            let (y0, y1) = padded_range(self.samples.iter().map(|s| s[i + 1]));
            let mut b = ChartBuilder::on(panel);
            if i == 0 {
                b.caption(&self.title, (FONT, TITLE_SIZE));
            }
            let mut chart = b
                .margin(14)
                .x_label_area_size(40)
                .y_label_area_size(64)
                .build_cartesian_2d(t0..t1, y0..y1)
                .map_err(plot_err)?;
            chart
                .configure_mesh()
                .x_desc(TAU_LABEL)
                .y_desc(label)
                .x_label_formatter(&|x| tick(*x, 1))
                .y_label_formatter(&|y| tick(*y, 2))
                .label_style((FONT, TICK_SIZE))
                .axis_desc_style((FONT, AXIS_SIZE))
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(plot_err)?;
            let pts = self.samples.iter().map(|s| (s[0], s[i + 1])).collect();
            let name = if i == 0 { "β(τ)" } else { "v(τ)" };
            draw_line(
                &mut chart,
                pts,
                series_colour(i),
                1,
                [Dash::Solid, Dash::Dashed][i],
                Some(name),
            )?;
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    }
}

/// The section points of `poincare --png`: one colour and marker per point of a period-p
/// orbit (in the order the section visits them), or one series for a non-periodic set.
#[derive(Debug, Clone)]
pub struct SectionFigure {
    pub title: String,
    /// (β, v) in order; β wrapped unless `unwrapped`.
    pub points: Vec<(f64, f64)>,
    pub unwrapped: bool,
    /// The period detected on the section (points coloured by k mod p), when p ≤ 8.
    pub period: Option<usize>,
}

impl Figure for SectionFigure {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let pi = std::f64::consts::PI;
        let (x0, x1) = if self.unwrapped {
            padded_range(self.points.iter().map(|p| p.0))
        } else {
            (-pi, pi)
        };
        let (y0, y1) = padded_range(self.points.iter().map(|p| p.1));
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, (FONT, TITLE_SIZE))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(if self.unwrapped {
                "β (rad, unwrapped)"
            } else {
                BETA_LABEL
            })
            .y_desc(V_LABEL)
            .x_label_formatter(&|x| tick(*x, 2))
            .y_label_formatter(&|y| tick(*y, 2))
            .label_style((FONT, TICK_SIZE))
            .axis_desc_style((FONT, AXIS_SIZE))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_err)?;
        let groups = self.period.filter(|p| *p <= 8).unwrap_or(1);
        let size = if self.points.len() > 2000 { 1 } else { 3 };
        for g in 0..groups {
            let (colour, m) = (series_colour(g), series_marker(g));
            let pts = self
                .points
                .iter()
                .enumerate()
                .filter(|(k, _)| k % groups == g)
                .map(|(_, p)| marker_element(m, *p, size, colour));
            let label = if groups == 1 {
                format!("section points ({})", self.points.len())
            } else {
                format!("point {} of the period-{groups} orbit", g + 1)
            };
            chart
                .draw_series(pts)
                .map_err(plot_err)?
                .label(label)
                .legend(move |(x, y)| marker_element(m, (x + 11, y), 4, colour));
        }
        let corner = empty_corner(
            self.points
                .iter()
                .map(|p| (fraction(p.0, (x0, x1)), fraction(p.1, (y0, y1)))),
        );
        draw_legend(&mut chart, corner)
    }
}

/// The power spectrum of `spectrum --png`: power in dB against ω/η, the drive harmonics
/// ω = kη marked by dashed lines.
#[derive(Debug, Clone)]
pub struct SpectrumFigure {
    pub title: String,
    /// The signal's name for the legend ("β" or "v").
    pub signal: String,
    pub freq_over_eta: Vec<f64>,
    pub power_db: Vec<f64>,
}

impl Figure for SpectrumFigure {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let f_max = self
            .freq_over_eta
            .iter()
            .copied()
            .fold(0.0f64, f64::max)
            .max(1e-9);
        // the floor of −300 dB would flatten the plot: show 120 dB below the peak
        let peak = self
            .power_db
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(f64::NEG_INFINITY, f64::max);
        let peak = if peak.is_finite() { peak } else { 0.0 };
        let (y0, y1) = (peak - 120.0, peak + 10.0);
        let fractions: Vec<(f64, f64)> = self
            .freq_over_eta
            .iter()
            .zip(&self.power_db)
            .map(|(f, p)| (f / f_max, fraction(p.max(y0), (y0, y1))))
            .collect();
        let (corner, (y0, y1)) = legend_room(&fractions, (y0, y1));
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, (FONT, TITLE_SIZE))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..f_max, y0..y1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("ω/η (angular frequency over the drive's η)")
            .y_desc("power (dB)")
            .x_label_formatter(&|x| tick(*x, 2))
            .y_label_formatter(&|y| tick(*y, 0))
            .label_style((FONT, TICK_SIZE))
            .axis_desc_style((FONT, AXIS_SIZE))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_err)?;
        let pts: Vec<(f64, f64)> = self
            .freq_over_eta
            .iter()
            .zip(&self.power_db)
            .map(|(f, p)| (*f, p.max(y0)))
            .collect();
        draw_line(
            &mut chart,
            pts,
            series_colour(0),
            1,
            Dash::Solid,
            Some(&format!("spectrum of {}", self.signal)),
        )?;
        let harmonics: Vec<f64> = (1..=8).map(f64::from).filter(|k| *k <= f_max).collect();
        for (i, k) in harmonics.iter().enumerate() {
            let label = (i == 0).then_some("drive harmonics ω = kη");
            draw_line(
                &mut chart,
                vec![(*k, y0), (*k, y1)],
                REFERENCE,
                1,
                Dash::Dashed,
                label,
            )?;
            let text = if *k == 1.0 {
                "η".to_string()
            } else {
                format!("{k}η")
            };
            chart
                .draw_series([Text::new(
                    text,
                    (*k, y1 - 0.01 * (y1 - y0)),
                    (FONT, TICK_SIZE),
                )])
                .map_err(plot_err)?;
        }
        draw_legend(&mut chart, corner)
    }
}

/// The running exponents of `lyapunov --png` against the section periods averaged (log
/// axis): λ1, λ2, their sum, −c, the two-trajectory λ1, and each final value's error band
/// over the last quarter of the run (where the error bar is measured).
#[derive(Debug, Clone)]
pub struct LyapunovFigure {
    pub title: String,
    /// The running (λ1, λ2) after each averaged period.
    pub running: Vec<[f64; 2]>,
    /// The running two-trajectory λ1, when computed.
    pub two_trajectory: Option<Vec<f64>>,
    /// The error bars of (λ1, λ2), when the run is long enough to have them.
    pub error: Option<[f64; 2]>,
    /// −c, what λ1 + λ2 must approach.
    pub expected_sum: f64,
}

impl Figure for LyapunovFigure {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let n = self.running.len().max(2) as f64;
        // the first periods swing widely: the range is that of the later half of the run, the
        // reference lines and the error bands
        let settled = self.running.len() / 2;
        let later = self.running[settled..]
            .iter()
            .flat_map(|r| [r[0], r[1], r[0] + r[1]]);
        let two = self
            .two_trajectory
            .iter()
            .flat_map(|t| t[t.len() / 2..].iter().copied());
        let bands = self
            .error
            .zip(self.running.last())
            .map(|(e, l)| [l[0] - e[0], l[0] + e[0], l[1] - e[1], l[1] + e[1]])
            .into_iter()
            .flatten();
        let (y0, y1) = padded_range(
            later
                .chain(two)
                .chain(bands)
                .chain([self.expected_sum, 0.0]),
        );
        // the legend's corner among every drawn line
        let fractions: Vec<(f64, f64)> = self
            .running
            .iter()
            .enumerate()
            .flat_map(|(k, r)| {
                let x = ((k + 1) as f64).ln() / n.ln();
                [r[0], r[1], r[0] + r[1], self.expected_sum]
                    .into_iter()
                    .chain(self.two_trajectory.as_ref().and_then(|t| t.get(k).copied()))
                    .map(move |y| (x, y))
            })
            .map(|(x, y)| (x, fraction(y, (y0, y1))))
            .collect();
        let (corner, (y0, y1)) = legend_room(&fractions, (y0, y1));
        let ticks = log_ticks(1.0, n);
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, (FONT, TITLE_SIZE))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d((1.0..n).log_scale().with_key_points(ticks), y0..y1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("section periods averaged (log scale)")
            .y_desc("λ (per unit τ)")
            .x_label_formatter(&|x| tick(*x, 0))
            .y_label_formatter(&|y| tick(*y, 3))
            .label_style((FONT, TICK_SIZE))
            .axis_desc_style((FONT, AXIS_SIZE))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_err)?;
        let len = self.running.len();
        if let (Some(e), Some(last)) = (self.error, self.running.last()) {
            let from = (len - (len / 4).max(1) + 1) as f64;
            for (i, colour) in [(0, series_colour(0)), (1, series_colour(1))] {
                let (lo, hi) = (last[i] - e[i], last[i] + e[i]);
                let anno = chart
                    .draw_series([Rectangle::new(
                        [(from, lo.max(y0)), (n, hi.min(y1))],
                        colour.mix(0.25).filled(),
                    )])
                    .map_err(plot_err)?;
                if i == 0 {
                    anno.label("final value ± error bar (last quarter)")
                        .legend(move |(x, y)| {
                            Rectangle::new([(x, y - 5), (x + 22, y + 5)], colour.mix(0.25).filled())
                        });
                }
            }
        }
        let line = |f: &dyn Fn(&[f64; 2]) -> f64| -> Vec<(f64, f64)> {
            self.running
                .iter()
                .enumerate()
                .map(|(k, r)| ((k + 1) as f64, f(r)))
                .filter(|p| p.1.is_finite())
                .map(|(x, y)| (x, y.clamp(y0, y1)))
                .collect()
        };
        draw_line(
            &mut chart,
            line(&|r| r[0]),
            series_colour(0),
            2,
            Dash::Solid,
            Some("λ1"),
        )?;
        draw_line(
            &mut chart,
            line(&|r| r[1]),
            series_colour(1),
            2,
            Dash::Dashed,
            Some("λ2"),
        )?;
        draw_line(
            &mut chart,
            line(&|r| r[0] + r[1]),
            series_colour(2),
            2,
            Dash::Dotted,
            Some("Σλ = λ1 + λ2"),
        )?;
        draw_line(
            &mut chart,
            vec![(1.0, self.expected_sum), (n, self.expected_sum)],
            REFERENCE,
            1,
            Dash::DashDot,
            Some("−c (the sum must approach it)"),
        )?;
        if let Some(two) = &self.two_trajectory {
            let pts: Vec<(f64, f64)> = two
                .iter()
                .enumerate()
                .map(|(k, l)| ((k + 1) as f64, l.clamp(y0, y1)))
                .filter(|p| p.1.is_finite())
                .collect();
            let colour = series_colour(3);
            draw_line(&mut chart, pts.clone(), colour, 1, Dash::Solid, None)?;
            let step = (pts.len() / 12).max(1);
            chart
                .draw_series(
                    pts.iter()
                        .step_by(step)
                        .map(|p| marker_element(Marker::Triangle, *p, 4, colour)),
                )
                .map_err(plot_err)?
                .label("λ1 by two trajectories")
                .legend(move |(x, y)| marker_element(Marker::Triangle, (x + 11, y), 4, colour));
        }
        draw_legend(&mut chart, corner)
    }
}

/// What a scan value's attractor means for its colour, marker and legend words: the class
/// table of [`super::style::attractor_style`] (periodic, chaotic, quasi-periodic, diverged,
/// unclassified).
pub fn class_meaning(classification: &str) -> (RGBColor, Marker, &'static str) {
    let s = attractor_style(AttractorClass::of_label(classification));
    (s.colour, s.marker, s.words)
}

/// The λ1 and effort curves of `control-scan --png` against the scanned parameter.
#[derive(Debug, Clone)]
pub struct ScanFigure {
    pub title: String,
    /// The scanned parameter's axis label (symbol and unit).
    pub param_label: String,
    pub values: Vec<f64>,
    pub classification: Vec<String>,
    pub lambda1: Vec<f64>,
    pub lambda1_error: Vec<f64>,
    pub rms_u: Vec<f64>,
    pub max_u: Vec<f64>,
}

impl Figure for ScanFigure {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let h = area.dim_in_pixel().1;
        let (top, bottom) = area.split_vertically(h * 3 / 5);
        let (x0, x1) = padded_range(self.values.iter().copied());
        let (l0, l1) = padded_range(
            self.lambda1
                .iter()
                .zip(&self.lambda1_error)
                .flat_map(|(l, e)| [l - e.max(0.0), l + e.max(0.0)])
                .chain([0.0]),
        );
        let mut chart = ChartBuilder::on(&top)
            .caption(&self.title, (FONT, TITLE_SIZE))
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, l0..l1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(&self.param_label)
            .y_desc("λ1 (per unit τ)")
            .x_label_formatter(&|x| tick(*x, 3))
            .y_label_formatter(&|y| tick(*y, 3))
            .label_style((FONT, TICK_SIZE))
            .axis_desc_style((FONT, AXIS_SIZE))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_err)?;
        draw_line(
            &mut chart,
            vec![(x0, 0.0), (x1, 0.0)],
            REFERENCE,
            1,
            Dash::Dashed,
            None,
        )?;
        let finite: Vec<usize> = (0..self.values.len())
            .filter(|&i| self.lambda1[i].is_finite())
            .collect();
        chart
            .draw_series(
                finite
                    .iter()
                    .filter(|&&i| self.lambda1_error[i].is_finite())
                    .map(|&i| {
                        let (x, l, e) = (self.values[i], self.lambda1[i], self.lambda1_error[i]);
                        PathElement::new(
                            vec![(x, l - e), (x, l + e)],
                            BLACK.mix(0.5).stroke_width(1),
                        )
                    }),
            )
            .map_err(plot_err)?;
        let mut shown: Vec<&str> = Vec::new();
        for &i in &finite {
            let (colour, m, label) = class_meaning(&self.classification[i]);
            let anno = chart
                .draw_series([marker_element(
                    m,
                    (self.values[i], self.lambda1[i]),
                    4,
                    colour,
                )])
                .map_err(plot_err)?;
            if !shown.contains(&label) {
                shown.push(label);
                anno.label(label)
                    .legend(move |(x, y)| marker_element(m, (x + 11, y), 4, colour));
            }
        }
        let frac: Vec<(f64, f64)> = finite
            .iter()
            .map(|&i| {
                (
                    fraction(self.values[i], (x0, x1)),
                    fraction(self.lambda1[i], (l0, l1)),
                )
            })
            .collect();
        draw_legend(&mut chart, empty_corner(frac.into_iter()))?;
        let (u0, u1) = padded_range(self.rms_u.iter().chain(&self.max_u).copied().chain([0.0]));
        let mut chart = ChartBuilder::on(&bottom)
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, u0.max(0.0)..u1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(&self.param_label)
            .y_desc("control effort |u|")
            .x_label_formatter(&|x| tick(*x, 3))
            .y_label_formatter(&|y| tick(*y, 3))
            .label_style((FONT, TICK_SIZE))
            .axis_desc_style((FONT, AXIS_SIZE))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_err)?;
        let series = |v: &[f64]| -> Vec<(f64, f64)> {
            self.values
                .iter()
                .zip(v)
                .filter(|(_, u)| u.is_finite())
                .map(|(x, u)| (*x, *u))
                .collect()
        };
        draw_line(
            &mut chart,
            series(&self.rms_u),
            series_colour(0),
            2,
            Dash::Solid,
            Some("rms |u|"),
        )?;
        draw_line(
            &mut chart,
            series(&self.max_u),
            series_colour(1),
            2,
            Dash::Dashed,
            Some("max |u|"),
        )?;
        let frac: Vec<(f64, f64)> = series(&self.max_u)
            .into_iter()
            .chain(series(&self.rms_u))
            .map(|(x, u)| (fraction(x, (x0, x1)), fraction(u, (u0.max(0.0), u1))))
            .collect();
        draw_legend(&mut chart, empty_corner(frac.into_iter()))
    }
}
