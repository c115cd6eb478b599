//! The figures of `stability --chart` and `melnikov` in the shared style ([`crate::plot::style`]):
//! the stability chart's cells coloured by what their equilibria are (the stable, unstable and
//! degenerate colours of every other figure) with the closed-form boundaries, and the Melnikov
//! thresholds on a log axis with round ticks, against the simulated onsets. Both are
//! [`Figure`]s, written with their provenance by [`crate::plot::style::save`].

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{ChartCell, StabilityChart};
use super::melnikov::ThresholdCurves;
use super::onset::{OnsetScan, TransientOnsetScan};
use crate::error::{Error, Result};
use crate::plot::style::{
    self, draw_legend, draw_line, draw_side_legend, log_ticks, marker_element, plot_err,
    series_colour, series_dash, shade, split_for_legend, stability_style, tick, Dash, Figure, Key,
    LegendEntry, Marker, Stability, AXIS_SIZE, FONT, INVALID, REFERENCE, TICK_SIZE, TITLE_SIZE,
};

/// What a chart cell's equilibria are, for its colour: invalid parameters, a degenerate
/// equilibrium (the direct method undecided at fourth order or a quartic extremum), none
/// stable, or some stable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CellMeaning {
    Invalid,
    Degenerate,
    Unstable,
    Stable,
}

fn cell_meaning(c: &ChartCell) -> CellMeaning {
    if c.invalid.is_some() {
        CellMeaning::Invalid
    } else if c.n_degenerate > 0 {
        CellMeaning::Degenerate
    } else if c.n_stable == 0 {
        CellMeaning::Unstable
    } else {
        CellMeaning::Stable
    }
}

/// The chart's categories with their colours: the class colour of their meaning
/// ([`stability_style`]), in shades when several categories share a meaning (ordered by the
/// number of stable equilibria, then by a stable one above the horizontal).
fn category_colours(chart: &StabilityChart) -> Vec<(String, RGBColor)> {
    let mut cats: Vec<(String, CellMeaning, (usize, bool))> = Vec::new();
    for c in &chart.cells {
        let k = c.category();
        if !cats.iter().any(|(n, _, _)| *n == k) {
            cats.push((k, cell_meaning(c), (c.n_stable, c.stable_above_horizontal)));
        }
    }
    cats.sort_by_key(|(_, m, order)| (*m as u8, *order));
    let mut out = Vec::new();
    for (i, (name, meaning, _)) in cats.iter().enumerate() {
        let k = cats[..i].iter().filter(|(_, m, _)| m == meaning).count();
        let colour = match meaning {
            CellMeaning::Invalid => INVALID,
            CellMeaning::Degenerate => shade(stability_style(Stability::Degenerate).colour, k),
            CellMeaning::Unstable => shade(stability_style(Stability::Unstable).colour, k),
            CellMeaning::Stable => shade(stability_style(Stability::Stable).colour, k),
        };
        out.push((name.clone(), colour));
    }
    out
}

/// A descriptive axis title for a chart coordinate.
fn axis_title(name: &str) -> String {
    match name {
        "rho" => "ρ = ω0/ωn (spin rate, dimensionless)".into(),
        "a" => "a = (j22 − j33)/j11 (j33 varied, dimensionless)".into(),
        "j23" => "j23 = J23/J11 (product of inertia, dimensionless)".into(),
        other => {
            let symbol = crate::registry::paper_symbol(other);
            format!("{symbol} (dimensionless)")
        }
    }
}

/// The stability chart of `stability --chart`: cells coloured by category, the legend beside
/// the map; on (ρ, a) axes with j23 = 0 the closed-form boundaries −aρ² = 1 (upright, paper
/// (3.9)) and aρ² = 1 (hanging).
pub struct StabilityChartFigure<'a> {
    pub chart: &'a StabilityChart,
}

impl StabilityChartFigure<'_> {
    /// Whether the axes are (ρ, a) (`Some(false)`), (a, ρ) (`Some(true)`) with j23 = 0.
    fn rho_a(&self) -> Option<bool> {
        let (x, y) = (&self.chart.x, &self.chart.y);
        let swap = match (x.name.as_str(), y.name.as_str()) {
            ("rho", "a") => false,
            ("a", "rho") => true,
            _ => return None,
        };
        (self.chart.base.j23 == 0.0).then_some(swap)
    }
}

/// The two boundaries of the chart: sign of aρ², legend words, dash.
const BOUNDARIES: [(f64, &str, Dash); 2] = [
    (-1.0, "−aρ² = 1: upright stable above ρ* (3.9)", Dash::Solid),
    (
        1.0,
        "aρ² = 1: hanging position loses stability",
        Dash::Dashed,
    ),
];

impl Figure for StabilityChartFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let chart = self.chart;
        let colours = category_colours(chart);
        let mut entries: Vec<LegendEntry> = colours
            .iter()
            .map(|(name, c)| LegendEntry::new(Key::Swatch(*c), name.clone()))
            .collect();
        let rho_a = self.rho_a();
        if rho_a.is_some() {
            for (_, words, dash) in BOUNDARIES {
                entries.push(LegendEntry::new(Key::Line(REFERENCE, dash, 2), words));
            }
        }
        let title = "equilibria (d = 0, γ = 0)";
        let (plot, side) = split_for_legend(area, title, &entries);
        let (x, y) = (&chart.x, &chart.y);
        let (hx, hy) = (0.5 * x.step().abs(), 0.5 * y.step().abs());
        let xr = x.from.min(x.to) - hx..x.from.max(x.to) + hx;
        let yr = y.from.min(y.to) - hy..y.from.max(y.to) + hy;
        let symbol = |n: &str| match n {
            "a" => "a".to_string(),
            other => crate::registry::paper_symbol(other).to_string(),
        };
        let mut ch = ChartBuilder::on(&plot)
            .caption(
                format!(
                    "Relative equilibria and their stability over ({}, {})",
                    symbol(&x.name),
                    symbol(&y.name)
                ),
                (FONT, TITLE_SIZE),
            )
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(xr.clone(), yr.clone())
            .map_err(plot_err)?;
        ch.configure_mesh()
            .disable_mesh()
            .x_desc(axis_title(&x.name))
            .y_desc(axis_title(&y.name))
            .x_label_formatter(&|v| tick(*v, 3))
            .y_label_formatter(&|v| tick(*v, 3))
            .label_style((FONT, TICK_SIZE))
            .axis_desc_style((FONT, AXIS_SIZE))
            .draw()
            .map_err(plot_err)?;
        for (cat, colour) in &colours {
            ch.draw_series(
                chart
                    .cells
                    .iter()
                    .filter(|c| &c.category() == cat)
                    .map(|c| {
                        Rectangle::new(
                            [(c.x - hx, c.y - hy), (c.x + hx, c.y + hy)],
                            colour.filled(),
                        )
                    }),
            )
            .map_err(plot_err)?;
        }
        if let Some(swap) = rho_a {
            let (r, a) = if swap { (&yr, &xr) } else { (&xr, &yr) };
            let (rlo, rhi) = (r.start.max(1e-3), r.end);
            for (sign, _, dash) in BOUNDARIES {
                let pts: Vec<(f64, f64)> = (0..=400)
                    .map(|i| rlo + (rhi - rlo) * i as f64 / 400.0)
                    .map(|r| (r, sign / (r * r)))
                    .filter(|&(_, v)| v >= a.start && v <= a.end)
                    .map(|(r, v)| if swap { (v, r) } else { (r, v) })
                    .collect();
                ch.draw_series(LineSeries::new(pts.clone(), WHITE.stroke_width(5)))
                    .map_err(plot_err)?;
                draw_line(&mut ch, pts, REFERENCE, 2, dash, None)?;
            }
        }
        draw_side_legend(&side, title, &entries, 40)
    }
}

/// The stability chart as an image at `path` (PNG, or SVG by the name), 1000 × 700 pixels,
/// without provenance: for library use (`stability --chart --png` writes its provenance too).
pub fn stability_chart_png(chart: &StabilityChart, path: &str) -> Result<()> {
    style::save(
        &StabilityChartFigure { chart },
        std::path::Path::new(path),
        style::FIGURE_SIZE,
        &style::Meta::default(),
    )
}

/// The Melnikov thresholds (γ/c)_crit(η) of every orbit on a log axis (ticks 1, 2, 5 × 10^k);
/// with a comparison, the simulated onset of a chaotic attractor γ/c (circles), "no chaos up to
/// the largest scanned γ" (crosses at that γ) and the onset of transient chaos (squares).
pub struct MelnikovFigure<'a> {
    pub curves: &'a ThresholdCurves,
    pub compare: Option<(&'a [OnsetScan], &'a [TransientOnsetScan])>,
}

impl MelnikovFigure<'_> {
    /// The points of every series as (η, γ/c): the curves, onsets, misses and transient onsets.
    fn series(&self) -> [Vec<(f64, f64)>; 3] {
        let c = self.curves.c;
        let Some((scans, transient)) = self.compare.filter(|_| c > 0.0) else {
            return [vec![], vec![], vec![]];
        };
        let found = scans
            .iter()
            .filter_map(|s| s.onset.map(|g| (s.eta, g / c)))
            .collect();
        let missing = scans
            .iter()
            .filter(|s| s.onset.is_none())
            .filter_map(|s| s.gammas.last().map(|g| (s.eta, g / c)))
            .collect();
        let trans = transient
            .iter()
            .filter_map(|s| s.onset.map(|g| (s.eta, g / c)))
            .collect();
        [found, missing, trans]
    }

    fn curve_points(&self) -> Vec<Vec<(f64, f64)>> {
        self.curves
            .orbits
            .iter()
            .map(|o| {
                o.points
                    .iter()
                    .filter(|p| p.ratio.is_finite() && p.ratio > 0.0)
                    .map(|p| (p.eta, p.ratio))
                    .collect()
            })
            .collect()
    }

    /// Whether there is anything to draw (a B that does not vanish somewhere).
    pub fn check(&self) -> Result<()> {
        if self.curve_points().iter().all(Vec::is_empty) {
            return Err(Error::Input(
                "nothing to plot: every B vanishes on the η grid".into(),
            ));
        }
        Ok(())
    }
}

/// A series of marked points: the points (η, γ/c), marker, colour, legend words.
type Marks<'a> = (&'a Vec<(f64, f64)>, Marker, RGBColor, String);

impl Figure for MelnikovFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        self.check()?;
        let curves = self.curve_points();
        let [found, missing, trans] = self.series();
        let all = || {
            curves
                .iter()
                .flatten()
                .chain(&found)
                .chain(&missing)
                .chain(&trans)
                .copied()
        };
        let (ymin, ymax) = all().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
        let etas = &self.curves.etas;
        let xlo = etas.iter().copied().fold(f64::INFINITY, f64::min);
        let xhi = etas.iter().copied().fold(0.0, f64::max);
        let pad = 0.02 * (xhi - xlo).max(1e-3);
        let (x0, x1) = (xlo - pad, xhi + pad);
        // a little room around the data on the log axis, and the legend's corner; transient
        // onsets first, so that a simulated onset at the same γ stays visible on top
        let (l0, l1) = ((ymin / 1.3).log10(), (ymax * 1.3).log10());
        let fractions: Vec<(f64, f64)> = all()
            .map(|(x, y)| ((x - x0) / (x1 - x0), (y.log10() - l0) / (l1 - l0)))
            .collect();
        let (corner, (l0, l1)) = style::legend_room(&fractions, (l0, l1));
        let (y0, y1) = (10f64.powf(l0), 10f64.powf(l1));
        let mut ch = ChartBuilder::on(area)
            .caption(
                "Melnikov threshold (γ/c)_crit = A/√(Bs² + Bc²)",
                (FONT, TITLE_SIZE),
            )
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(
                x0..x1,
                (y0..y1).log_scale().with_key_points(log_ticks(y0, y1)),
            )
            .map_err(plot_err)?;
        ch.configure_mesh()
            .x_desc("η = ω/ωn (vibration frequency, dimensionless)")
            .y_desc("γ/c (log scale)")
            .x_label_formatter(&|x| tick(*x, 2))
            .y_label_formatter(&|y| tick(*y, 3))
            .label_style((FONT, TICK_SIZE))
            .axis_desc_style((FONT, AXIS_SIZE))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_err)?;
        for (i, (o, pts)) in self.curves.orbits.iter().zip(&curves).enumerate() {
            let label = format!("Melnikov: {}", o.label);
            draw_line(
                &mut ch,
                pts.clone(),
                series_colour(i),
                2,
                series_dash(i),
                Some(&label),
            )?;
        }
        let c = self.curves.c;
        let marks: [Marks; 3] = [
            (
                &trans,
                Marker::Square,
                stability_style(Stability::Unstable).colour,
                format!("transient chaos (finite-time λ1 > 0), c = {c}"),
            ),
            (
                &found,
                Marker::Circle,
                REFERENCE,
                format!("simulated onset (λ1 > 0), c = {c}"),
            ),
            (
                &missing,
                Marker::Cross,
                REFERENCE,
                "no chaos up to the largest scanned γ".into(),
            ),
        ];
        for (pts, m, colour, label) in marks {
            if pts.is_empty() {
                continue;
            }
            ch.draw_series(pts.iter().map(|p| marker_element(m, *p, 5, colour)))
                .map_err(plot_err)?
                .label(label)
                .legend(move |(x, y)| marker_element(m, (x + 11, y), 4, colour));
        }
        draw_legend(&mut ch, corner)
    }
}
