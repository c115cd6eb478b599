//! The figure style every image of pendulab shares: the embedded font, one colour per meaning
//! (stable, unstable, degenerate, attractor labels, series), markers and dash patterns that
//! tell series apart in greyscale, tick labels (round values on log axes, never "-0.0"), the
//! caption strip, and writing a figure to PNG or SVG with its provenance in the metadata (a
//! PNG iTXt chunk, an SVG `<metadata>` element). Text uses DejaVu Sans (Bitstream Vera
//! licence, `assets/fonts/`), embedded in the binary and registered with plotters' ab_glyph
//! backend.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters::style::FontStyle;
use plotters_backend::{BackendCoord, DrawingErrorKind};

use crate::basins::SINK;
use crate::error::{Error, Result};

/// The embedded font.
static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// The family name the plots ask for.
pub const FONT: &str = "sans-serif";

/// Register the embedded DejaVu Sans as plotters' "sans-serif" (once per process); every
/// figure of pendulab calls this before drawing text.
pub fn register_font() -> Result<()> {
    static ONCE: Once = Once::new();
    let mut ok = true;
    ONCE.call_once(|| {
        ok = plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU_SANS).is_ok();
    });
    if ok {
        Ok(())
    } else {
        Err(draw_error(
            "the embedded DejaVu Sans font could not be loaded",
            "ab_glyph rejected the font data",
        ))
    }
}

/// Image format, from the file name.
pub fn is_svg(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
}

pub fn plot_err<E: std::fmt::Display>(e: E) -> Error {
    draw_error("drawing the image failed", e)
}

/// A drawing failure `e` (a plotters error) while doing `context`, with the cause as a user
/// reads it. plotters wraps the backend's error in "backend error: Drawing backend error: …",
/// and its bitmap backend (whose error type it does not export) prints its error in Rust's
/// debug form (`IOError(Os { code: 2, … message: "No such file or directory" })`): the
/// wrapping is dropped and a debug form is turned into the I/O error's own text.
pub fn draw_error(context: impl Into<String>, e: impl std::fmt::Display) -> Error {
    Error::draw(context, draw_cause(&e.to_string()))
}

/// The readable cause in a plotters error text (see [`draw_error`]).
fn draw_cause(text: &str) -> String {
    let mut t = text;
    for wrap in ["backend error: ", "Drawing backend error: "] {
        t = t.strip_prefix(wrap).unwrap_or(t);
    }
    let quoted = |key: &str| {
        let rest = &t[t.find(key)? + key.len()..];
        Some(rest[..rest.find('"')?].to_string())
    };
    let code = || {
        let rest = &t[t.find("code: ")? + "code: ".len()..];
        let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
        (!digits.is_empty()).then_some(digits)
    };
    if let Some(message) = quoted("message: \"") {
        match code() {
            Some(c) => format!("{message} (os error {c})"),
            None => message,
        }
    } else if let Some(error) = quoted("error: \"") {
        error
    } else if t.contains("Unsupported") {
        "the image format is not supported (a PNG image's name must end in .png)".into()
    } else if t.starts_with("InvalidBuffer") {
        "the pixel buffer has the wrong size".into()
    } else {
        t.to_string()
    }
}

/// A distinct colour per attractor label of a basin map; the sink is black (the PNG of
/// `pendulab basins` and the dashboard's basin view share it).
pub fn label_colour(label: u32) -> RGBColor {
    const PALETTE: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    if label == SINK {
        return RGBColor(0, 0, 0);
    }
    let (r, g, b) = PALETTE[label as usize % PALETTE.len()];
    RGBColor(r, g, b)
}

/// Blue: a stable orbit or equilibrium, an attractor with λ1 < 0 (Okabe–Ito palette, readable
/// by colour-blind readers; in greyscale the markers tell the meanings apart).
pub const STABLE: RGBColor = RGBColor(0, 114, 178);
/// Vermilion: an unstable orbit or equilibrium, a chaotic attractor (λ1 > 0).
pub const UNSTABLE: RGBColor = RGBColor(213, 94, 0);
/// Grey: degenerate (a multiplier or an exponent on the unit circle or at zero within its
/// error), quasi-periodic, diverged or unclassified.
pub const DEGENERATE: RGBColor = RGBColor(110, 110, 110);
/// Reference lines (zero, −c, drive harmonics): black, drawn thin or dashed.
pub const REFERENCE: RGBColor = RGBColor(0, 0, 0);

/// Black: a run that diverged (β or v left every bound).
pub const DIVERGED: RGBColor = RGBColor(0, 0, 0);
/// Light grey: a run left unclassified (too short for an error bar on λ1).
pub const UNCLASSIFIED: RGBColor = RGBColor(190, 190, 190);
/// Very light grey: parameters outside the model's rules (a cell with no motion to show).
pub const INVALID: RGBColor = RGBColor(228, 228, 228);

/// How a class is drawn wherever it appears: its colour, marker, dash and legend words.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClassStyle {
    pub colour: RGBColor,
    pub marker: Marker,
    pub dash: Dash,
    pub words: &'static str,
}

/// The stability of an orbit or an equilibrium (Floquet multipliers, the direct method).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stability {
    Stable,
    Unstable,
    /// A multiplier on the unit circle, a zero eigenvalue: the linear test says nothing.
    Degenerate,
}

/// What an attractor is, as the figures tell the classes apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AttractorClass {
    Periodic,
    Chaotic,
    QuasiPeriodic,
    Diverged,
    Unclassified,
}

impl AttractorClass {
    /// The class of a classification label (`period-4`, `chaotic`, `quasi-periodic`,
    /// `diverged` or `divergent`; anything else is unclassified).
    pub fn of_label(label: &str) -> AttractorClass {
        match label {
            l if l.starts_with("period-") => AttractorClass::Periodic,
            "chaotic" => AttractorClass::Chaotic,
            "quasi-periodic" => AttractorClass::QuasiPeriodic,
            "diverged" | "divergent" => AttractorClass::Diverged,
            _ => AttractorClass::Unclassified,
        }
    }
}

/// The one table of class styles: a stable orbit or equilibrium and a periodic attractor are
/// blue circles on solid lines, an unstable one and a chaotic attractor vermilion triangles on
/// dashed lines, a degenerate one and a quasi-periodic attractor grey squares on dotted lines;
/// a diverged run is a black cross, an unclassified one a light grey diamond.
pub fn stability_style(s: Stability) -> ClassStyle {
    match s {
        Stability::Stable => ClassStyle {
            colour: STABLE,
            marker: Marker::Circle,
            dash: Dash::Solid,
            words: "stable",
        },
        Stability::Unstable => ClassStyle {
            colour: UNSTABLE,
            marker: Marker::Triangle,
            dash: Dash::Dashed,
            words: "unstable",
        },
        Stability::Degenerate => ClassStyle {
            colour: DEGENERATE,
            marker: Marker::Square,
            dash: Dash::Dotted,
            words: "degenerate",
        },
    }
}

/// The style of an attractor class (see [`stability_style`], whose colours it shares).
pub fn attractor_style(c: AttractorClass) -> ClassStyle {
    let like = |s: Stability, words: &'static str| ClassStyle {
        words,
        ..stability_style(s)
    };
    match c {
        AttractorClass::Periodic => like(Stability::Stable, "periodic (λ1 < 0)"),
        AttractorClass::Chaotic => like(Stability::Unstable, "chaotic (λ1 > 0)"),
        AttractorClass::QuasiPeriodic => like(Stability::Degenerate, "quasi-periodic (λ1 ≈ 0)"),
        AttractorClass::Diverged => ClassStyle {
            colour: DIVERGED,
            marker: Marker::Cross,
            dash: Dash::DashDot,
            words: "diverged",
        },
        AttractorClass::Unclassified => ClassStyle {
            colour: UNCLASSIFIED,
            marker: Marker::Diamond,
            dash: Dash::Dotted,
            words: "unclassified",
        },
    }
}

/// Shade `k` of a class colour, for classes of one meaning that a map must still tell apart
/// (periods 1, 2, 4, … of the periodic class; stability categories with one, two … stable
/// equilibria): 0 is the colour itself, then darker and lighter in turn, so neighbouring
/// shades differ in lightness (and in greyscale).
pub fn shade(colour: RGBColor, k: usize) -> RGBColor {
    // fractions towards black (negative) or white (positive)
    const STEPS: [f64; 6] = [0.0, -0.45, 0.45, 0.7, -0.7, 0.85];
    let t = STEPS[k % STEPS.len()];
    let mix = |c: u8| {
        let c = f64::from(c);
        let target = if t < 0.0 { 0.0 } else { 255.0 };
        (c + (target - c) * t.abs()).round() as u8
    };
    RGBColor(mix(colour.0), mix(colour.1), mix(colour.2))
}

/// The colours of series that have no meaning of their own (λ1, λ2, Σλ; β, v; the orbit's
/// points in order), in the order they are used.
pub const SERIES: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(140, 86, 75),
];

/// The colour of series `i` ([`SERIES`], repeating).
pub fn series_colour(i: usize) -> RGBColor {
    SERIES[i % SERIES.len()]
}

/// What a marker looks like: series that share a colour in greyscale still differ by shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    Circle,
    Triangle,
    Square,
    Cross,
    Diamond,
    Plus,
}

/// The markers in the order series use them.
pub const MARKERS: [Marker; 6] = [
    Marker::Circle,
    Marker::Triangle,
    Marker::Square,
    Marker::Cross,
    Marker::Diamond,
    Marker::Plus,
];

/// The marker of series `i` ([`MARKERS`], repeating).
pub fn series_marker(i: usize) -> Marker {
    MARKERS[i % MARKERS.len()]
}

/// A marker of `size` pixels at `at` (data coordinates, or pixels in a legend): one element
/// type for every shape, so series of different shapes draw alike.
#[derive(Debug, Clone)]
pub struct MarkerGlyph<C> {
    pub at: C,
    pub marker: Marker,
    pub size: i32,
    pub colour: RGBColor,
}

/// A marker glyph (see [`MarkerGlyph`]).
pub fn marker_element<C>(marker: Marker, at: C, size: i32, colour: RGBColor) -> MarkerGlyph<C> {
    MarkerGlyph {
        at,
        marker,
        size: size.max(1),
        colour,
    }
}

impl<'a, C> PointCollection<'a, C> for &'a MarkerGlyph<C> {
    type Point = &'a C;
    type IntoIter = std::iter::Once<&'a C>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<C, DB: DrawingBackend> Drawable<DB> for MarkerGlyph<C> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> std::result::Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = pos.next() else {
            return Ok(());
        };
        let s = self.size;
        let fill = self.colour.filled();
        let line = self.colour.stroke_width(2);
        match self.marker {
            Marker::Circle => backend.draw_circle((x, y), s as u32, &fill, true),
            Marker::Triangle => backend.fill_polygon(
                vec![(x, y - s - 1), (x + s + 1, y + s), (x - s - 1, y + s)],
                &fill,
            ),
            Marker::Square => backend.draw_rect((x - s, y - s), (x + s, y + s), &fill, true),
            Marker::Diamond => backend.fill_polygon(
                vec![
                    (x, y - s - 1),
                    (x + s + 1, y),
                    (x, y + s + 1),
                    (x - s - 1, y),
                ],
                &fill,
            ),
            Marker::Cross => {
                backend.draw_line((x - s, y - s), (x + s, y + s), &line)?;
                backend.draw_line((x - s, y + s), (x + s, y - s), &line)
            }
            Marker::Plus => {
                backend.draw_line((x - s - 1, y), (x + s + 1, y), &line)?;
                backend.draw_line((x, y - s - 1), (x, y + s + 1), &line)
            }
        }
    }
}

/// How a line series is drawn: solid, dashed or dotted (greyscale tells them apart).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    Solid,
    Dashed,
    Dotted,
    DashDot,
}

/// The dash patterns in the order line series use them.
pub const DASHES: [Dash; 4] = [Dash::Solid, Dash::Dashed, Dash::Dotted, Dash::DashDot];

/// The dash of line series `i` ([`DASHES`], repeating).
pub fn series_dash(i: usize) -> Dash {
    DASHES[i % DASHES.len()]
}

/// The dash and gap lengths (pixels) of a pattern; `None` for a solid line.
pub fn dash_lengths(d: Dash) -> Option<(u32, u32)> {
    match d {
        Dash::Solid => None,
        Dash::Dashed => Some((9, 5)),
        Dash::Dotted => Some((2, 4)),
        Dash::DashDot => Some((12, 4)),
    }
}

/// Draw a polyline on `chart` with dash `d`: the line (solid or dashed) and its legend entry
/// `label` (a short line in the same dash).
pub fn draw_line<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    points: Vec<(X::ValueType, Y::ValueType)>,
    colour: RGBColor,
    width: u32,
    d: Dash,
    label: Option<&str>,
) -> Result<()>
where
    DB::ErrorType: 'static,
    X: Ranged,
    Y: Ranged,
    X::ValueType: Clone + 'static,
    Y::ValueType: Clone + 'static,
{
    let style = colour.stroke_width(width);
    let anno = match dash_lengths(d) {
        None => chart.draw_series(LineSeries::new(points, style)),
        Some((on, off)) => chart.draw_series(DashedLineSeries::new(points, on, off, style)),
    }
    .map_err(plot_err)?;
    if let Some(text) = label {
        // a solid line is three touching segments, a dashed one three apart
        let (on, gap) = dash_lengths(d).map_or((8, 0), |(on, _)| (on.min(7) as i32, 4));
        anno.label(text).legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (on, 0)], style)
                + PathElement::new(vec![(on + gap, 0), (2 * on + gap, 0)], style)
                + PathElement::new(vec![(2 * (on + gap), 0), (3 * on + 2 * gap, 0)], style)
        });
    }
    Ok(())
}

/// A tick value as text: the fewest decimals (at most `max_decimals`) that show it, no
/// trailing zeros, never "-0" ("-0.0" is shown as "0").
pub fn tick(x: f64, max_decimals: usize) -> String {
    if !x.is_finite() {
        return String::new();
    }
    // a tick at zero computed with round-off (−2.8e-17) is zero
    let x = if x.abs() < 1e-12 { 0.0 } else { x };
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        let t = format!("{x:.1e}");
        return t.replace(".0e", "e");
    }
    let mut t = format!("{x:.max_decimals$}");
    if t.contains('.') {
        while t.ends_with('0') {
            t.pop();
        }
        if t.ends_with('.') {
            t.pop();
        }
    }
    if t.chars().all(|c| c == '-' || c == '0') {
        "0".into()
    } else {
        t.replace('-', "−")
    }
}

/// The ticks of an angle axis over [lo, hi] (radians): the multiples of π/2 in it (of π/4 when
/// fewer than three fit, of π when more than nine would).
pub fn pi_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Vec::new();
    }
    let count = |step: f64| ((hi / step).floor() - (lo / step).ceil() + 1.0).max(0.0);
    let step = [
        std::f64::consts::FRAC_PI_2,
        std::f64::consts::FRAC_PI_4,
        std::f64::consts::PI,
    ]
    .into_iter()
    .find(|&s| (3.0..=9.0).contains(&count(s)))
    .unwrap_or(std::f64::consts::FRAC_PI_2);
    let (k0, k1) = (
        (lo / step - 1e-9).ceil() as i64,
        (hi / step + 1e-9).floor() as i64,
    );
    (k0..=k1).map(|k| k as f64 * step).collect()
}

/// An angle axis over [lo, hi] radians: a linear axis whose ticks are the multiples of π of
/// [`pi_ticks`], labelled by [`pi_label`] (`−π`, `−π/2`, `0`, …).
#[derive(Debug, Clone, Copy)]
pub struct AngleAxis {
    pub lo: f64,
    pub hi: f64,
}

impl Ranged for AngleAxis {
    type FormatOption = plotters::coord::ranged1d::NoDefaultFormatting;
    type ValueType = f64;
    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        plotters::coord::types::RangedCoordf64::from(self.lo..self.hi).map(value, limit)
    }
    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, _: Hint) -> Vec<f64> {
        pi_ticks(self.lo, self.hi)
    }
    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

impl plotters::coord::ranged1d::ValueFormatter<f64> for AngleAxis {
    fn format(value: &f64) -> String {
        pi_label(*value)
    }
}

/// An angle tick as a multiple of π: `0`, `π/4`, `π/2`, `−π`, `3π/2`, `2π` (other values by
/// [`tick`]).
pub fn pi_label(x: f64) -> String {
    let q = x / std::f64::consts::FRAC_PI_4;
    let k = q.round();
    if (q - k).abs() > 1e-6 {
        return tick(x, 2);
    }
    let k = k as i64;
    if k == 0 {
        return "0".into();
    }
    // k quarters of π in lowest terms
    let g = [4i64, 2, 1].into_iter().find(|d| k % d == 0).unwrap_or(1);
    let (num, den) = (k / g, 4 / g);
    let sign = if num < 0 { "−" } else { "" };
    let n = num.abs();
    let top = if n == 1 {
        "π".to_string()
    } else {
        format!("{n}π")
    };
    if den == 1 {
        format!("{sign}{top}")
    } else {
        format!("{sign}{top}/{den}")
    }
}

/// The tick values of a log axis over [lo, hi] (both > 0): 1, 2, 5 in every decade (only the
/// powers of ten when the range spans more than four decades), always round.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Vec::new();
    }
    let (d0, d1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let mantissas: &[f64] = if d1 - d0 > 4 {
        &[1.0]
    } else {
        &[1.0, 2.0, 5.0]
    };
    let mut out = Vec::new();
    for d in d0..=d1 {
        for m in mantissas {
            let x = m * 10f64.powi(d);
            // within the range, allowing for round-off at the ends
            if x >= lo * (1.0 - 1e-9) && x <= hi * (1.0 + 1e-9) {
                out.push(x);
            }
        }
    }
    out
}

/// The range of the finite values, padded by 4 % (a single value or none gets a unit range).
pub fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    if hi - lo < 1e-12 * (1.0 + lo.abs()) {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = (hi - lo) * 0.04;
    (lo - pad, hi + pad)
}

/// The size of every analysis figure the command line writes, pixels.
pub const FIGURE_SIZE: (u32, u32) = (1000, 700);

/// Text sizes: title, axis description, tick labels, legend.
pub const TITLE_SIZE: u32 = 20;
pub const AXIS_SIZE: u32 = 16;
pub const TICK_SIZE: u32 = 13;
pub const LEGEND_SIZE: u32 = 13;

/// Where a legend goes: the corner of the plot the data leave empty (the corner whose quarter
/// of the plot holds the fewest points), given the points in axis fractions (0..1, 0..1).
pub fn empty_corner(fractions: impl Iterator<Item = (f64, f64)>) -> SeriesLabelPosition {
    let mut counts = [0usize; 4];
    for (x, y) in fractions {
        if !(x.is_finite() && y.is_finite()) {
            continue;
        }
        let right = usize::from(x > 0.55);
        let top = usize::from(y > 0.55);
        // points on the middle lines belong to no corner
        let middle = 0.45..=0.55;
        if !middle.contains(&x) && !middle.contains(&y) {
            counts[top * 2 + right] += 1;
        }
    }
    let corners = [
        SeriesLabelPosition::LowerLeft,
        SeriesLabelPosition::LowerRight,
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::UpperRight,
    ];
    // ties go to the upper right, then upper left
    let order = [3, 2, 1, 0];
    let best = order.into_iter().min_by_key(|&i| counts[i]).unwrap_or(3);
    corners[best].clone()
}

/// How many of the points (axis fractions) fall in the corner quarter `position`.
fn corner_count(fractions: &[(f64, f64)], position: &SeriesLabelPosition) -> usize {
    let (right, top) = match position {
        SeriesLabelPosition::UpperRight => (true, true),
        SeriesLabelPosition::UpperLeft => (false, true),
        SeriesLabelPosition::LowerRight => (true, false),
        _ => (false, false),
    };
    fractions
        .iter()
        .filter(|(x, y)| {
            let in_x = if right { *x > 0.55 } else { *x < 0.45 };
            let in_y = if top { *y > 0.55 } else { *y < 0.45 };
            in_x && in_y
        })
        .count()
}

/// Where the legend of a plot with points at `fractions` (axis fractions of the range
/// (lo, hi)) goes, and the range that makes room for it: the empty corner when there is one,
/// otherwise the upper right above the data, the range raised by 45 %.
pub fn legend_room(
    fractions: &[(f64, f64)],
    (lo, hi): (f64, f64),
) -> (SeriesLabelPosition, (f64, f64)) {
    let corner = empty_corner(fractions.iter().copied());
    if corner_count(fractions, &corner) == 0 {
        (corner, (lo, hi))
    } else {
        (SeriesLabelPosition::UpperRight, (lo, hi + 0.45 * (hi - lo)))
    }
}

/// Draw the legend of `chart`'s labelled series at `position`.
pub fn draw_legend<'a, DB: DrawingBackend + 'a, X: Ranged, Y: Ranged>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    position: SeriesLabelPosition,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT, LEGEND_SIZE))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.6))
        .margin(8)
        .draw()
        .map_err(plot_err)
}

/// The key of a legend entry drawn by [`draw_side_legend`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Key {
    /// A filled square (a map's cell colour).
    Swatch(RGBColor),
    /// A short line in a dash pattern, `width` pixels wide.
    Line(RGBColor, Dash, u32),
    /// A marker.
    Marker(Marker, RGBColor),
    /// A line with a marker on it.
    LineMarker(RGBColor, Dash, Marker),
}

/// One entry of a legend beside the plot.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendEntry {
    pub key: Key,
    pub label: String,
}

impl LegendEntry {
    pub fn new(key: Key, label: impl Into<String>) -> LegendEntry {
        LegendEntry {
            key,
            label: label.into(),
        }
    }
}

/// The width (pixels) of the column [`draw_side_legend`] needs for `title` and `entries`, at
/// most 40 % of `total`.
pub fn side_legend_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    entries: &[LegendEntry],
    total: u32,
) -> u32 {
    let font = TextStyle::from((FONT, LEGEND_SIZE).into_font());
    let title_font = TextStyle::from((FONT, AXIS_SIZE).into_font());
    let widest = entries
        .iter()
        .map(|e| {
            area.estimate_text_size(&e.label, &font)
                .map_or(200, |s| s.0)
                + 44
        })
        .chain([area
            .estimate_text_size(title, &title_font)
            .map_or(200, |s| s.0)])
        .max()
        .unwrap_or(0);
    (widest + 24).min(total * 2 / 5)
}

/// Split `area` into the plot (left) and a legend column (right) wide enough for the entries.
pub fn split_for_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    entries: &[LegendEntry],
) -> (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>) {
    let w = area.dim_in_pixel().0;
    let width = side_legend_width(area, title, entries, w);
    area.split_horizontally(w.saturating_sub(width))
}

/// Draw a legend in its own column beside the plot (outside the data): a title, then one line
/// per entry, its key and its label, from `top` pixels down.
pub fn draw_side_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    entries: &[LegendEntry],
    top: i32,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let text = (FONT, LEGEND_SIZE).into_font().color(&BLACK);
    area.draw(&Text::new(
        title.to_string(),
        (6, top),
        (FONT, AXIS_SIZE).into_font().color(&BLACK),
    ))
    .map_err(plot_err)?;
    let mut y = top + 28;
    for e in entries {
        let mid = y + 8;
        match e.key {
            Key::Swatch(c) => {
                area.draw(&Rectangle::new([(8, y), (30, y + 16)], c.filled()))
                    .map_err(plot_err)?;
                area.draw(&Rectangle::new([(8, y), (30, y + 16)], BLACK.mix(0.6)))
                    .map_err(plot_err)?;
            }
            Key::Line(c, d, width) => legend_line(area, c, d, width, mid)?,
            Key::Marker(m, c) => area
                .draw(&marker_element(m, (19, mid), 4, c))
                .map_err(plot_err)?,
            Key::LineMarker(c, d, m) => {
                legend_line(area, c, d, 2, mid)?;
                area.draw(&marker_element(m, (19, mid), 4, c))
                    .map_err(plot_err)?;
            }
        }
        area.draw(&Text::new(e.label.clone(), (38, y + 1), text.clone()))
            .map_err(plot_err)?;
        y += 22;
    }
    Ok(())
}

/// A legend's short line (30 pixels) in dash `d` at height `y`.
fn legend_line<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    colour: RGBColor,
    d: Dash,
    width: u32,
    y: i32,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let style = colour.stroke_width(width);
    let (on, off) = dash_lengths(d).map_or((22, 0), |(on, off)| (on as i32, off as i32));
    let mut x = 6;
    while x < 32 {
        let end = (x + on).min(32);
        area.draw(&PathElement::new(vec![(x, y), (end, y)], style))
            .map_err(plot_err)?;
        x = end + off.max(1);
        if off == 0 {
            break;
        }
    }
    Ok(())
}

/// Draw `text` next to the data point `at` of `chart` on a white box, up and to the right of
/// it by `gap` pixels so that it never covers the marker there (to the left when it would
/// leave the plot, below when it would leave the top).
pub fn draw_label<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    at: (X::ValueType, Y::ValueType),
    text: &str,
    gap: i32,
) -> Result<()>
where
    DB::ErrorType: 'static,
    X: Ranged,
    Y: Ranged,
    X::ValueType: Clone + 'static,
    Y::ValueType: Clone + 'static,
{
    let font = TextStyle::from((FONT, LEGEND_SIZE).into_font());
    let (w, h) = chart
        .plotting_area()
        .estimate_text_size(text, &font)
        .unwrap_or((100, 14));
    let (w, h) = (w as i32, h as i32);
    let (px, py) = chart.backend_coord(&at);
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    let dx = if px + gap + w + 4 < xs.end {
        gap
    } else {
        -gap - w
    };
    let dy = if py - gap - h > ys.start {
        -gap - h
    } else {
        gap
    };
    let element = EmptyElement::at(at)
        + Rectangle::new(
            [(dx - 2, dy - 1), (dx + w + 2, dy + h + 1)],
            WHITE.mix(0.85).filled(),
        )
        + Text::new(text.to_string(), (dx, dy), font.color(&BLACK));
    chart.draw_series([element]).map_err(plot_err)?;
    Ok(())
}

/// What a figure carries besides its drawing: the provenance (a JSON text, written into the
/// file's metadata) and an optional one-line caption (drawn under the plot and written into
/// the metadata too).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Meta {
    pub provenance: String,
    pub caption: Option<String>,
}

impl Meta {
    /// The metadata of a figure without a caption: its provenance JSON.
    pub fn of(provenance: &serde_json::Value) -> Meta {
        Meta {
            provenance: provenance.to_string(),
            caption: None,
        }
    }
}

/// The keyword of the PNG text chunk (and the id of the SVG metadata element) holding the
/// provenance.
pub const PROVENANCE_KEY: &str = "pendulab-provenance";
/// The height of the caption strip, pixels.
const CAPTION_HEIGHT: u32 = 30;

/// Something that draws itself on a drawing area of any backend.
pub trait Figure {
    /// Draw the whole figure on `area` (already white).
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static;
}

/// Fill `root` white, draw the caption strip (when there is one) and the figure above it.
fn draw_with_caption<DB: DrawingBackend, F: Figure>(
    root: &DrawingArea<DB, Shift>,
    figure: &F,
    meta: &Meta,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(plot_err)?;
    match &meta.caption {
        None => figure.draw(root),
        Some(text) => {
            let h = root.dim_in_pixel().1;
            let (plot, strip) = root.split_vertically(h.saturating_sub(CAPTION_HEIGHT));
            figure.draw(&plot)?;
            let style = TextStyle::from((FONT, 15).into_font()).color(&BLACK).pos(
                plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                ),
            );
            let w = strip.dim_in_pixel().0 as i32;
            strip
                .draw(&Text::new(
                    text.clone(),
                    (w / 2, CAPTION_HEIGHT as i32 / 2),
                    style,
                ))
                .map_err(plot_err)
        }
    }
}

/// `text` with every non-ASCII character written as a JSON `\uXXXX` escape (the provenance
/// is JSON, where they only occur inside strings), so it fits a Latin-1 PNG tEXt chunk.
fn ascii_json(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_ascii() {
            out.push(c);
        } else {
            let mut buf = [0u16; 2];
            for u in c.encode_utf16(&mut buf) {
                out.push_str(&format!("\\u{u:04x}"));
            }
        }
    }
    out
}

/// `text` escaped for XML character data.
fn xml_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Write `figure` to `path` (PNG, or SVG when the name ends in `.svg`) at `size` pixels, with
/// `meta`'s provenance in the file's metadata (PNG tEXt chunk `pendulab-provenance`, the
/// caption in an iTXt `Description`; SVG `<metadata id="pendulab-provenance">` and `<desc>`).
pub fn save<F: Figure>(figure: &F, path: &Path, size: (u32, u32), meta: &Meta) -> Result<()> {
    register_font()?;
    let shown = path.display().to_string();
    let context = || format!("cannot draw {shown}");
    if is_svg(path) {
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
            draw_with_caption(&root, figure, meta)?;
            root.present().map_err(|e| draw_error(context(), e))?;
        }
        let mut extra = format!(
            "<metadata id=\"{PROVENANCE_KEY}\">{}</metadata>\n",
            xml_escape(&meta.provenance)
        );
        if let Some(c) = &meta.caption {
            extra.push_str(&format!("<desc>{}</desc>\n", xml_escape(c)));
        }
        let at = text
            .find("<svg")
            .and_then(|i| text[i..].find('>').map(|j| i + j + 1))
            .ok_or_else(|| draw_error(context(), "the SVG text has no <svg> element"))?;
        text.insert_str(at, &format!("\n{extra}"));
        std::fs::write(path, text).map_err(|e| Error::io(context(), e))
    } else {
        let (w, h) = size;
        let mut buf = vec![0u8; w as usize * h as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
            draw_with_caption(&root, figure, meta)?;
            root.present().map_err(|e| draw_error(context(), e))?;
        }
        let file = std::fs::File::create(path).map_err(|e| Error::io(context(), e))?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        let png_err = |e: png::EncodingError| draw_error(context(), e);
        enc.add_text_chunk(PROVENANCE_KEY.into(), ascii_json(&meta.provenance))
            .map_err(png_err)?;
        if let Some(c) = &meta.caption {
            enc.add_itxt_chunk("Description".into(), c.clone())
                .map_err(png_err)?;
        }
        let mut writer = enc.write_header().map_err(png_err)?;
        writer.write_image_data(&buf).map_err(png_err)?;
        writer.finish().map_err(png_err)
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
    fn angle_ticks_are_multiples_of_pi() {
        let pi = std::f64::consts::PI;
        assert_eq!(
            pi_ticks(-pi, pi)
                .into_iter()
                .map(pi_label)
                .collect::<Vec<_>>(),
            ["−π", "−π/2", "0", "π/2", "π"]
        );
        assert_eq!(
            pi_ticks(0.0, 2.0 * pi)
                .into_iter()
                .map(pi_label)
                .collect::<Vec<_>>(),
            ["0", "π/2", "π", "3π/2", "2π"]
        );
        assert_eq!(pi_label(-0.75 * pi), "−3π/4");
        assert_eq!(pi_label(1.0), "1");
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
