//! Images of bifurcation and regime diagrams (PNG and SVG) with plotters, labelled in the paper's
//! notation (γ, β, v, λ1). Text uses DejaVu Sans (Bitstream Vera licence, `assets/fonts/`),
//! embedded in the binary and registered with plotters' ab_glyph backend. The palette of basin
//! maps ([`label_colour`]) is shared with the dashboard.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::analysis::bifurcation::{paper_symbol, Diagram, Direction, Seeding, SweptParameter};
use crate::analysis::regime::{CellClass, Colouring, RegimeMap};
use crate::error::Result;

pub mod basins;
pub mod figures;
pub mod style;

pub use style::{draw_error, label_colour, register_font};
use style::{is_svg, plot_err, AttractorClass, Key, LegendEntry, Marker, FONT};

pub use crate::analysis::Observable;

/// The axis label of a section coordinate.
fn observable_label(o: Observable) -> &'static str {
    match o {
        Observable::Beta => "β (section, wrapped to (−π, π])",
        Observable::V => "v = β′ (section)",
    }
}

/// Write a bifurcation diagram (with a λ1 panel when the columns carry λ1) to a PNG or SVG file
/// of `size` pixels.
pub fn bifurcation_image(
    d: &Diagram,
    observable: Observable,
    path: &Path,
    size: (u32, u32),
) -> Result<()> {
    register_font()?;
    if is_svg(path) {
        let root = SVGBackend::new(path, size).into_drawing_area();
        draw_bifurcation(&root, d, observable)?;
        root.present().map_err(plot_err)
    } else {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        draw_bifurcation(&root, d, observable)?;
        root.present().map_err(plot_err)
    }
}

fn range_of(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.04).max(1e-9);
    (lo - pad, hi + pad)
}

fn draw_bifurcation<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    d: &Diagram,
    obs: Observable,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(plot_err)?;
    let values: Vec<f64> = d.columns.iter().map(|c| c.value).collect();
    let (x0, x1) = range_of(values.iter().copied());
    let (x0, x1) = (
        values
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .min(x0 + (x1 - x0) * 0.04),
        values
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
            .max(x1 - (x1 - x0) * 0.04),
    );
    let has_lambda = d.columns.iter().any(|c| c.lambda1.is_some());
    let (top, bottom) = if has_lambda {
        let h = root.dim_in_pixel().1;
        let (a, b) = root.split_vertically(h * 2 / 3);
        (a, Some(b))
    } else {
        (root.clone(), None)
    };
    let symbol = paper_symbol(d.param);
    let (y0, y1) = match obs {
        Observable::Beta => (-std::f64::consts::PI, std::f64::consts::PI),
        Observable::V => range_of(d.columns.iter().flat_map(|c| c.points.iter().map(|p| p[1]))),
    };
    let mut chart = ChartBuilder::on(&top)
        .caption(
            format!(
                "Bifurcation diagram over {symbol} ({})",
                match d.seeding {
                    Seeding::Fresh => "fresh initial state for every value",
                    Seeding::Follow => "attractor followed from value to value",
                }
            ),
            (FONT, 22),
        )
        .margin(12)
        .x_label_area_size(if has_lambda { 20 } else { 42 })
        .y_label_area_size(62)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc(if has_lambda {
            String::new()
        } else {
            symbol.to_string()
        })
        .y_desc(observable_label(obs))
        .x_label_formatter(&|x| style::tick(*x, 3))
        .y_label_formatter(&|y| style::tick(*y, 2))
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 17))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(plot_err)?;
    let both = d.columns.iter().any(|c| c.direction == Direction::Down);
    for dir in [Direction::Up, Direction::Down] {
        let colour = match dir {
            Direction::Up => RGBColor(20, 60, 160).mix(0.55),
            Direction::Down => RGBColor(200, 40, 30).mix(0.45),
        };
        let series = d
            .columns
            .iter()
            .filter(|c| c.direction == dir)
            .flat_map(|c| c.points.iter().map(move |p| (c.value, obs.of(*p))))
            .map(|xy| Circle::new(xy, 1, colour.filled()));
        let s = chart.draw_series(series).map_err(plot_err)?;
        if both {
            s.label(match dir {
                Direction::Up => format!("{symbol} increasing"),
                Direction::Down => format!("{symbol} decreasing"),
            })
            .legend(move |(x, y)| Circle::new((x + 8, y), 4, colour.filled()));
        }
    }
    if both {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(plot_err)?;
    }
    if let Some(area) = bottom {
        let lambdas = d.columns.iter().filter_map(|c| c.lambda1);
        let (l0, l1) = range_of(lambdas.chain([0.0]));
        let mut chart = ChartBuilder::on(&area)
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(62)
            .build_cartesian_2d(x0..x1, l0..l1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(symbol)
            .y_desc("λ1 (per unit τ)")
            .x_label_formatter(&|x| style::tick(*x, 3))
            .y_label_formatter(&|l| style::tick(*l, 2))
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 17))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_err)?;
        chart
            .draw_series(LineSeries::new([(x0, 0.0), (x1, 0.0)], BLACK.mix(0.4)))
            .map_err(plot_err)?;
        for dir in [Direction::Up, Direction::Down] {
            let colour = match dir {
                Direction::Up => RGBColor(20, 60, 160),
                Direction::Down => RGBColor(200, 40, 30),
            };
            let pts: Vec<(f64, f64)> = d
                .columns
                .iter()
                .filter(|c| c.direction == dir)
                .filter_map(|c| c.lambda1.map(|l| (c.value, l)))
                .collect();
            chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                .map_err(plot_err)?;
        }
    }
    Ok(())
}

/// The axis label of a swept parameter: its symbol and what it is, e.g. "γ (vibration
/// amplitude, dimensionless)" (model parameters are dimensionless, docs/model.md §1).
pub fn param_axis_label(p: SweptParameter) -> String {
    let (entry, unit) = match p {
        SweptParameter::Model(m) => (m.entry(), ", dimensionless"),
        SweptParameter::Control(c) => (c.entry(), ""),
    };
    // the meaning's first clause ("vibration amplitude: support acceleration …")
    let meaning = entry
        .meaning
        .split(':')
        .next()
        .unwrap_or(entry.meaning)
        .trim();
    format!("{} ({meaning}{unit})", p.symbol())
}

/// The colour of a cell class from the one class table ([`style::attractor_style`]): the
/// periodic class in shades of its blue, darkest for period 1 and lighter along the doubling
/// cascade (2, 4, 8, 16+), other periods bluish green; chaotic vermilion, quasi-periodic grey,
/// diverged black.
pub fn class_colour(c: &CellClass) -> RGBColor {
    let periodic = style::attractor_style(AttractorClass::Periodic).colour;
    match c {
        CellClass::Periodic { period: 1 } => style::shade(periodic, 1),
        CellClass::Periodic { period: 2 } => periodic,
        CellClass::Periodic { period: 4 } => style::shade(periodic, 2),
        CellClass::Periodic { period: 8 } => style::shade(periodic, 3),
        CellClass::Periodic { period } if period.is_power_of_two() => style::shade(periodic, 5),
        CellClass::Periodic { .. } => style::SERIES[2],
        CellClass::Chaotic => style::attractor_style(AttractorClass::Chaotic).colour,
        CellClass::QuasiPeriodic => style::attractor_style(AttractorClass::QuasiPeriodic).colour,
        CellClass::Divergent => style::attractor_style(AttractorClass::Diverged).colour,
    }
}

/// The legend entry of a class: period-16 and above, other periods grouped.
fn class_legend(c: &CellClass) -> String {
    match c {
        CellClass::Periodic { period } if *period <= 8 && period.is_power_of_two() => {
            format!("period {period}")
        }
        CellClass::Periodic { period } if period.is_power_of_two() => "period 16, 32, …".into(),
        CellClass::Periodic { .. } => "other period (3, 5, 6, …)".into(),
        CellClass::Chaotic => style::attractor_style(AttractorClass::Chaotic).words.into(),
        CellClass::QuasiPeriodic => style::attractor_style(AttractorClass::QuasiPeriodic)
            .words
            .into(),
        CellClass::Divergent => style::attractor_style(AttractorClass::Diverged)
            .words
            .into(),
    }
}

/// Blue (λ1 < 0) – white (0) – vermilion (λ1 > 0), saturating at ±`scale`: the stable and
/// unstable colours of the class table; grey for a cell without λ1 (diverged).
fn lambda_colour(l: Option<f64>, scale: f64) -> RGBColor {
    let Some(l) = l else {
        return style::DEGENERATE;
    };
    let t = (l / scale).clamp(-1.0, 1.0);
    let mix = |a: u8, b: u8, t: f64| (a as f64 + (b as f64 - a as f64) * t).round() as u8;
    let end = if t < 0.0 {
        style::STABLE
    } else {
        style::UNSTABLE
    };
    let t = t.abs();
    RGBColor(mix(255, end.0, t), mix(255, end.1, t), mix(255, end.2, t))
}

/// Write a regime map to a PNG or SVG file of `size` pixels, with its legend (or colour scale).
pub fn regime_image(map: &RegimeMap, path: &Path, size: (u32, u32)) -> Result<()> {
    regime_image_with_curves(map, &[], path, size)
}

/// Cell edges around sorted cell centres.
fn edges(v: &[f64]) -> Vec<f64> {
    let n = v.len();
    if n == 1 {
        return vec![v[0] - 0.5, v[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(v[0] - 0.5 * (v[1] - v[0]));
    for i in 0..n - 1 {
        e.push(0.5 * (v[i] + v[i + 1]));
    }
    e.push(v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]));
    e
}

/// The legend of a regime map: one swatch per class present (or the λ1 scale), then the
/// curves drawn over it and their marked points.
fn regime_legend(map: &RegimeMap, curves: &[CurveOverlay], lambda_scale: f64) -> Vec<LegendEntry> {
    let mut entries = Vec::new();
    match map.colouring {
        Colouring::Period => {
            let mut classes: Vec<CellClass> = map.cells.iter().map(|c| c.class).collect();
            classes.sort_by_key(|c| match c {
                CellClass::Periodic { period } if period.is_power_of_two() => (0, *period),
                CellClass::Periodic { period } => (1, *period),
                CellClass::QuasiPeriodic => (2, 0),
                CellClass::Chaotic => (3, 0),
                CellClass::Divergent => (4, 0),
            });
            for c in classes {
                let label = class_legend(&c);
                if !entries.iter().any(|e: &LegendEntry| e.label == label) {
                    entries.push(LegendEntry::new(Key::Swatch(class_colour(&c)), label));
                }
            }
        }
        Colouring::Lyapunov => {
            for t in [1.0, 0.5, 0.0, -0.5, -1.0] {
                let l = t * lambda_scale;
                entries.push(LegendEntry::new(
                    Key::Swatch(lambda_colour(Some(l), lambda_scale)),
                    style::tick(l, 3),
                ));
            }
            if map.cells.iter().any(|c| c.lambda1.is_none()) {
                entries.push(LegendEntry::new(
                    Key::Swatch(lambda_colour(None, 1.0)),
                    "diverged (no λ1)",
                ));
            }
        }
    }
    for (i, c) in curves.iter().enumerate() {
        entries.push(LegendEntry::new(
            Key::Line(style::REFERENCE, style::series_dash(i), 3),
            c.label.clone(),
        ));
    }
    if curves.iter().any(|c| !c.marks.is_empty()) {
        entries.push(LegendEntry::new(
            Key::Marker(Marker::Cross, style::REFERENCE),
            "codimension-two point",
        ));
    }
    entries
}

fn draw_regime<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    map: &RegimeMap,
    curves: &[CurveOverlay],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let lambda_scale = map
        .cells
        .iter()
        .filter_map(|c| c.lambda1)
        .map(f64::abs)
        .fold(0.0f64, f64::max)
        .max(1e-3);
    let legend_title = match map.colouring {
        Colouring::Period => "attractor",
        Colouring::Lyapunov => "λ1 (per unit τ)",
    };
    let entries = regime_legend(map, curves, lambda_scale);
    let (plot_area, legend_area) = style::split_for_legend(root, legend_title, &entries);
    let (ex, ey) = (edges(&map.x.values), edges(&map.y.values));
    let span = |e: &[f64]| {
        let (a, b) = (e[0], e[e.len() - 1]);
        (a.min(b), a.max(b))
    };
    let ((x0, x1), (y0, y1)) = (span(&ex), span(&ey));
    let (sx, sy) = (map.x.param.symbol(), map.y.param.symbol());
    let what = match map.colouring {
        Colouring::Period => "attractor",
        Colouring::Lyapunov => "λ1",
    };
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(
            format!("Regime map: {what} over ({sx}, {sy})"),
            (FONT, style::TITLE_SIZE),
        )
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(param_axis_label(map.x.param))
        .y_desc(param_axis_label(map.y.param))
        .x_label_formatter(&|x| style::tick(*x, 3))
        .y_label_formatter(&|y| style::tick(*y, 3))
        .label_style((FONT, style::TICK_SIZE))
        .axis_desc_style((FONT, style::AXIS_SIZE))
        .draw()
        .map_err(plot_err)?;
    let nx = map.x.values.len();
    let rects = map.cells.iter().enumerate().map(|(k, c)| {
        let (i, j) = (k % nx, k / nx);
        let colour = match map.colouring {
            Colouring::Period => class_colour(&c.class),
            Colouring::Lyapunov => lambda_colour(c.lambda1, lambda_scale),
        };
        Rectangle::new([(ex[i], ey[j]), (ex[i + 1], ey[j + 1])], colour.filled())
    });
    chart.draw_series(rects).map_err(plot_err)?;
    // the curves over the cells: black in its dash on a white casing, visible on any cell
    for (i, c) in curves.iter().enumerate() {
        chart
            .draw_series(LineSeries::new(c.points.clone(), WHITE.stroke_width(6)))
            .map_err(plot_err)?;
        style::draw_line(
            &mut chart,
            c.points.clone(),
            style::REFERENCE,
            3,
            style::series_dash(i),
            None,
        )?;
    }
    for c in curves {
        for (x, y, text) in &c.marks {
            chart
                .draw_series([
                    style::marker_element(Marker::Cross, (*x, *y), 8, WHITE),
                    style::marker_element(Marker::Cross, (*x, *y), 6, style::REFERENCE),
                ])
                .map_err(plot_err)?;
            style::draw_label(&mut chart, (*x, *y), text, 9)?;
        }
    }
    style::draw_side_legend(&legend_area, legend_title, &entries, 40)
}

/// A regime map with the curves drawn over it, as a [`style::Figure`] (saved with its
/// provenance and caption by [`style::save`]).
pub struct RegimeFigure<'a> {
    pub map: &'a RegimeMap,
    pub curves: &'a [CurveOverlay],
}

impl style::Figure for RegimeFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        draw_regime(area, self.map, self.curves)
    }
}

/// A bifurcation diagram, as a [`style::Figure`].
pub struct BifurcationFigure<'a> {
    pub diagram: &'a Diagram,
    pub observable: Observable,
}

impl style::Figure for BifurcationFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        draw_bifurcation(area, self.diagram, self.observable)
    }
}

/// A curve drawn over a figure, in the figure's axes: a polyline with a legend label and
/// marked points (each with its label), e.g. a period-doubling curve and its codimension-two
/// points over a regime map.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveOverlay {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub marks: Vec<(f64, f64, String)>,
}

/// [`regime_image`] with `curves` drawn over the cells (PNG or SVG by the file name).
pub fn regime_image_with_curves(
    map: &RegimeMap,
    curves: &[CurveOverlay],
    path: &Path,
    size: (u32, u32),
) -> Result<()> {
    register_font()?;
    if is_svg(path) {
        let root = SVGBackend::new(path, size).into_drawing_area();
        draw_regime(&root, map, curves)?;
        root.present().map_err(plot_err)
    } else {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        draw_regime(&root, map, curves)?;
        root.present().map_err(plot_err)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bitmap_error(path: &str) -> String {
        let root = BitMapBackend::new(path, (10, 10)).into_drawing_area();
        root.fill(&WHITE).expect("drawing in memory");
        let e = root.present().expect_err("the file cannot be written");
        draw_error(format!("cannot draw {path}"), e).to_string()
    }

    #[test]
    fn a_class_has_one_colour_in_every_figure() {
        use style::{attractor_style, stability_style, Stability};
        // the regime map's cells and the control scan's markers
        for (cell, label) in [
            (CellClass::Chaotic, "chaotic"),
            (CellClass::QuasiPeriodic, "quasi-periodic"),
            (CellClass::Divergent, "diverged"),
            (CellClass::Periodic { period: 2 }, "period-2"),
        ] {
            assert_eq!(
                class_colour(&cell),
                figures::class_meaning(label).0,
                "{label}"
            );
        }
        // attractor classes share the stability colours
        for (a, s) in [
            (AttractorClass::Periodic, Stability::Stable),
            (AttractorClass::Chaotic, Stability::Unstable),
            (AttractorClass::QuasiPeriodic, Stability::Degenerate),
        ] {
            assert_eq!(attractor_style(a).colour, stability_style(s).colour);
        }
        // shades of one class differ from each other
        let shades: Vec<_> = (0..6).map(|k| style::shade(style::STABLE, k)).collect();
        for (i, a) in shades.iter().enumerate() {
            assert!(shades[i + 1..].iter().all(|b| b != a), "{shades:?}");
        }
    }

    #[test]
    fn a_bitmap_error_reads_as_its_cause_not_as_debug_text() {
        assert_eq!(
            bitmap_error("/no/such/dir/a.png"),
            "cannot draw /no/such/dir/a.png: No such file or directory (os error 2)"
        );
        assert_eq!(
            bitmap_error("/no/such/dir/a.txt"),
            "cannot draw /no/such/dir/a.txt: the image format is not supported (a PNG image's \
             name must end in .png)"
        );
    }

    #[test]
    fn an_svg_error_keeps_the_io_text() {
        let root = SVGBackend::new("/no/such/dir/a.svg", (10, 10)).into_drawing_area();
        root.fill(&WHITE).expect("drawing in memory");
        let e = root.present().expect_err("the file cannot be written");
        assert_eq!(
            draw_error("cannot draw a.svg", e).to_string(),
            "cannot draw a.svg: No such file or directory (os error 2)"
        );
    }
}
