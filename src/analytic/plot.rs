//! PNG renderings of the stability chart and the Melnikov threshold curves (plotters, bitmap
//! backend). Text uses DejaVu Sans embedded from `assets/fonts/` (Bitstream Vera licence,
//! `assets/fonts/DejaVuSans-LICENSE.txt`), registered with plotters' ab_glyph font table.

use plotters::prelude::*;

use super::chart::StabilityChart;
use super::melnikov::ThresholdCurves;
use super::onset::{OnsetScan, TransientOnsetScan};
use crate::error::{Error, Result};

use crate::plot::{draw_error, register_font};

fn draw_err(path: &str, e: impl std::fmt::Display) -> Error {
    draw_error(format!("cannot draw {path}"), e)
}

/// Distinct colours for the chart's categories.
const PALETTE: [RGBColor; 8] = [
    RGBColor(66, 133, 244),
    RGBColor(234, 67, 53),
    RGBColor(52, 168, 83),
    RGBColor(251, 188, 5),
    RGBColor(142, 36, 170),
    RGBColor(0, 172, 193),
    RGBColor(255, 112, 67),
    RGBColor(124, 179, 66),
];

fn category_colour(name: &str, index: usize) -> RGBColor {
    if name == "invalid parameters" {
        RGBColor(200, 200, 200)
    } else {
        PALETTE[index % PALETTE.len()]
    }
}

/// The stability chart as a PNG: cells coloured by category; on (rho, a) axes with j23 = 0 the
/// closed-form boundaries −aρ² = 1 (upright, paper (3.9)) and aρ² = 1 (hanging) are drawn.
pub fn stability_chart_png(chart: &StabilityChart, path: &str) -> Result<()> {
    register_font()?;
    let root = BitMapBackend::new(path, (1000, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
    let (x, y) = (&chart.x, &chart.y);
    let (hx, hy) = (0.5 * x.step().abs(), 0.5 * y.step().abs());
    let xr = x.from.min(x.to) - hx..x.from.max(x.to) + hx;
    let yr = y.from.min(y.to) - hy..y.from.max(y.to) + hy;
    let mut ch = ChartBuilder::on(&root)
        .caption(
            format!(
                "Relative equilibria (d = 0, γ = 0): {} × {}",
                x.name, y.name
            ),
            ("sans-serif", 24),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(xr.clone(), yr.clone())
        .map_err(|e| draw_err(path, e))?;
    ch.configure_mesh()
        .x_desc(axis_title(&x.name))
        .y_desc(axis_title(&y.name))
        .label_style(("sans-serif", 15))
        .disable_mesh()
        .draw()
        .map_err(|e| draw_err(path, e))?;
    for (i, cat) in chart.categories().iter().enumerate() {
        let colour = category_colour(cat, i);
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
        .map_err(|e| draw_err(path, e))?
        .label(cat.as_str())
        .legend(move |(px, py)| Rectangle::new([(px, py - 6), (px + 14, py + 6)], colour.filled()));
    }
    let rho_a = match (x.name.as_str(), y.name.as_str()) {
        ("rho", "a") => Some(false),
        ("a", "rho") => Some(true),
        _ => None,
    };
    if let (Some(swap), true) = (rho_a, chart.base.j23 == 0.0) {
        let (rlo, rhi) = if swap {
            (yr.start.max(1e-3), yr.end)
        } else {
            (xr.start.max(1e-3), xr.end)
        };
        let (alo, ahi) = if swap {
            (xr.start, xr.end)
        } else {
            (yr.start, yr.end)
        };
        for (sign, label, colour) in [
            (-1.0, "−aρ² = 1: upright stable above ρ* (3.9)", BLACK),
            (
                1.0,
                "aρ² = 1: hanging position loses stability",
                RGBColor(90, 90, 90),
            ),
        ] {
            let pts: Vec<(f64, f64)> = (0..=400)
                .map(|i| rlo + (rhi - rlo) * i as f64 / 400.0)
                .map(|r| (r, sign / (r * r)))
                .filter(|&(_, a)| a >= alo && a <= ahi)
                .map(|(r, a)| if swap { (a, r) } else { (r, a) })
                .collect();
            ch.draw_series(LineSeries::new(pts, colour.stroke_width(3)))
                .map_err(|e| draw_err(path, e))?
                .label(label)
                .legend(move |(px, py)| {
                    PathElement::new(vec![(px, py), (px + 14, py)], colour.stroke_width(3))
                });
        }
    }
    ch.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .position(SeriesLabelPosition::MiddleLeft)
        .draw()
        .map_err(|e| draw_err(path, e))?;
    root.present().map_err(|e| draw_err(path, e))?;
    Ok(())
}

/// A number with about three significant digits, for log-axis labels.
fn three_digits(v: f64) -> String {
    if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// A descriptive axis title for a chart coordinate.
fn axis_title(name: &str) -> String {
    match name {
        "rho" => "ρ = ω0/ωn (spin rate)".into(),
        "a" => "a = (j22 − j33)/j11 (j33 varied)".into(),
        "j23" => "j23 (product of inertia)".into(),
        other => other.into(),
    }
}

/// The Melnikov thresholds (γ/c)_crit(η) of every orbit on a log axis; with a comparison, the
/// simulated onset of a chaotic attractor γ/c (dots), "no chaos up to the largest scanned γ"
/// (triangles at that γ) and the onset of transient chaos (open squares).
pub fn melnikov_png(
    curves: &ThresholdCurves,
    compare: Option<(&[OnsetScan], &[TransientOnsetScan])>,
    path: &str,
) -> Result<()> {
    let transient = compare.map(|(_, t)| t);
    let compare = compare.map(|(s, _)| s);
    register_font()?;
    let root = BitMapBackend::new(path, (1000, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
    let etas = &curves.etas;
    let c = curves.c;
    let mut ymin = f64::INFINITY;
    let mut ymax: f64 = 0.0;
    for o in &curves.orbits {
        for p in &o.points {
            if p.ratio.is_finite() && p.ratio > 0.0 {
                ymin = ymin.min(p.ratio);
                ymax = ymax.max(p.ratio);
            }
        }
    }
    if let Some(scans) = compare {
        for s in scans {
            for g in s.onset.iter().chain(s.gammas.last()) {
                if c > 0.0 {
                    ymin = ymin.min(g / c);
                    ymax = ymax.max(g / c);
                }
            }
        }
    }
    for s in transient.into_iter().flatten() {
        if let (Some(g), true) = (s.onset, c > 0.0) {
            ymin = ymin.min(g / c);
            ymax = ymax.max(g / c);
        }
    }
    if !ymin.is_finite() || ymax <= 0.0 {
        return Err(Error::Input(
            "nothing to plot: every B vanishes on the η grid".into(),
        ));
    }
    let (ylo, yhi) = (ymin / 1.5, ymax * 1.5);
    let xlo = etas.iter().copied().fold(f64::INFINITY, f64::min);
    let xhi = etas.iter().copied().fold(0.0, f64::max);
    let pad = 0.02 * (xhi - xlo).max(1e-3);
    let mut ch = ChartBuilder::on(&root)
        .caption(
            "Melnikov threshold (γ/c)_crit = A/√(Bs² + Bc²)",
            ("sans-serif", 24),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(xlo - pad..xhi + pad, ylo.log10()..yhi.log10())
        .map_err(|e| draw_err(path, e))?;
    ch.configure_mesh()
        .x_desc("η (vibration frequency ω/ωn)")
        .y_desc("γ / c (log scale)")
        .y_labels(15)
        .y_label_formatter(&|y| three_digits(10f64.powf(*y)))
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| draw_err(path, e))?;
    for (i, o) in curves.orbits.iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let pts: Vec<(f64, f64)> = o
            .points
            .iter()
            .filter(|p| p.ratio.is_finite() && p.ratio > 0.0)
            .map(|p| (p.eta, p.ratio.log10()))
            .collect();
        ch.draw_series(LineSeries::new(pts, colour.stroke_width(2)))
            .map_err(|e| draw_err(path, e))?
            .label(format!("Melnikov: {}", o.label))
            .legend(move |(px, py)| {
                PathElement::new(vec![(px, py), (px + 14, py)], colour.stroke_width(2))
            });
    }
    if let (Some(scans), true) = (compare, c > 0.0) {
        let found: Vec<(f64, f64)> = scans
            .iter()
            .filter_map(|s| s.onset.map(|g| (s.eta, (g / c).log10())))
            .collect();
        let missing: Vec<(f64, f64)> = scans
            .iter()
            .filter(|s| s.onset.is_none())
            .filter_map(|s| s.gammas.last().map(|g| (s.eta, (g / c).log10())))
            .collect();
        ch.draw_series(found.iter().map(|&p| Circle::new(p, 6, BLACK.filled())))
            .map_err(|e| draw_err(path, e))?
            .label(format!("simulated onset (λ1 > 0), c = {c}"))
            .legend(|(px, py)| Circle::new((px + 7, py), 5, BLACK.filled()));
        if !missing.is_empty() {
            ch.draw_series(
                missing
                    .iter()
                    .map(|&p| TriangleMarker::new(p, 7, BLACK.stroke_width(2))),
            )
            .map_err(|e| draw_err(path, e))?
            .label("no chaos up to the largest scanned γ")
            .legend(|(px, py)| TriangleMarker::new((px + 7, py), 6, BLACK.stroke_width(2)));
        }
    }
    if let (Some(scans), true) = (transient, c > 0.0) {
        let found: Vec<(f64, f64)> = scans
            .iter()
            .filter_map(|s| s.onset.map(|g| (s.eta, (g / c).log10())))
            .collect();
        let colour = RGBColor(200, 30, 30);
        ch.draw_series(found.iter().map(|&(x, y)| {
            EmptyElement::at((x, y)) + Rectangle::new([(-6, -6), (6, 6)], colour.stroke_width(2))
        }))
        .map_err(|e| draw_err(path, e))?
        .label(format!("transient chaos (finite-time λ1 > 0), c = {c}"))
        .legend(move |(px, py)| {
            Rectangle::new(
                [(px + 2, py - 5), (px + 12, py + 5)],
                colour.stroke_width(2),
            )
        });
    }
    ch.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(|e| draw_err(path, e))?;
    root.present().map_err(|e| draw_err(path, e))?;
    Ok(())
}
