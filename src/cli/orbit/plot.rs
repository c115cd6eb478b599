//! Figures of `pendulab orbit --png`: the phase portrait with the IHB orbit as circles over the
//! RK4 solution started on it (the paper's Figure 2 "○ IHB, — RK4"), and the branch diagram of
//! a continuation. PNG through the bitmap backend, SVG when the file name ends in `.svg`. Text
//! uses the embedded DejaVu Sans (assets/fonts, licence alongside).

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::integrate::{NoTorque, Rk4, Section};
use crate::model::Model;
use crate::periodic::{Branch, EventKind, Floquet, HbOrbit};

use crate::plot::{draw_error, register_font};

fn plot_err(path: &str, e: impl std::fmt::Display) -> Error {
    draw_error(format!("cannot draw {path}"), e)
}

fn with_backend(
    path: &str,
    draw: impl Fn(&DrawingArea<SVGBackend, Shift>) -> Result<()>,
    draw_png: impl Fn(&DrawingArea<BitMapBackend, Shift>) -> Result<()>,
) -> Result<()> {
    register_font()?;
    let size = (900, 650);
    if path.to_ascii_lowercase().ends_with(".svg") {
        let root = SVGBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
        draw(&root)?;
        root.present().map_err(|e| plot_err(path, e))
    } else {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
        draw_png(&root)?;
        root.present().map_err(|e| plot_err(path, e))
    }
}

fn bounds(pts: impl Iterator<Item = (f64, f64)>) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in pts.filter(|(x, y)| x.is_finite() && y.is_finite()) {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let pad = |a: f64, b: f64| {
        let d = ((b - a) * 0.05).max(1e-6);
        (a - d, b + d)
    };
    (pad(x0, x1), pad(y0, y1))
}

/// Phase portrait (β unwrapped, v) over one orbit period: RK4 from the orbit's x(0) as a line,
/// the harmonic-balance series as circles.
pub fn phase_portrait(
    path: &str,
    model: &Model,
    orbit: &HbOrbit,
    floquet: &Floquet,
    steps_per_period: usize,
) -> Result<()> {
    let per = (orbit.period / model.drive_period()).round().max(1.0) as usize;
    let rk = Rk4::new(*model, Section::Eta, steps_per_period, 0.0);
    let mut x = orbit.state(0.0);
    let mut line = vec![(x[0], x[1])];
    for k in 0..(steps_per_period * per) as u64 {
        x = rk.step(k, x, &NoTorque);
        line.push((x[0], x[1]));
    }
    let circles: Vec<(f64, f64)> = orbit.samples(72).iter().map(|s| (s[1], s[2])).collect();
    let ((xa, xb), (ya, yb)) = bounds(line.iter().chain(&circles).copied());
    let title = format!(
        "IHB period-{} orbit (N = {}): {}",
        orbit.config.subharmonic,
        orbit.config.harmonics,
        floquet.stability.label()
    );
    macro_rules! draw {
        ($root:expr) => {{
            let root = $root;
            let mut chart = ChartBuilder::on(root)
                .caption(&title, ("sans-serif", 24))
                .margin(15)
                .x_label_area_size(45)
                .y_label_area_size(60)
                .build_cartesian_2d(xa..xb, ya..yb)
                .map_err(|e| plot_err(path, e))?;
            chart
                .configure_mesh()
                .x_desc("beta (rad)")
                .y_desc("v = beta'")
                .label_style(("sans-serif", 16))
                .draw()
                .map_err(|e| plot_err(path, e))?;
            chart
                .draw_series(LineSeries::new(line.iter().copied(), BLACK.stroke_width(2)))
                .map_err(|e| plot_err(path, e))?
                .label("RK4 started on the orbit")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
            chart
                .draw_series(
                    circles
                        .iter()
                        .map(|&p| Circle::new(p, 5, RED.stroke_width(2))),
                )
                .map_err(|e| plot_err(path, e))?
                .label("IHB")
                .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.stroke_width(2)));
            chart
                .configure_series_labels()
                .label_font(("sans-serif", 16))
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| plot_err(path, e))?;
            Ok(())
        }};
    }
    with_backend(path, |r| draw!(r), |r| draw!(r))
}

/// Branch diagram: amplitude against the parameter, stable points as a solid line, unstable as
/// small dots; folds marked by crosses, period doublings by triangles.
pub fn branch_diagram(path: &str, param: &str, branches: &[Branch]) -> Result<()> {
    let all = branches
        .iter()
        .flat_map(|b| b.points.iter().map(|p| (p.param, p.amplitude)));
    let ((xa, xb), (ya, yb)) = bounds(all);
    let colours = [BLUE, GREEN];
    macro_rules! draw {
        ($root:expr) => {{
            let root = $root;
            let mut chart = ChartBuilder::on(root)
                .caption(
                    format!("Harmonic-balance branch in {param}"),
                    ("sans-serif", 24),
                )
                .margin(15)
                .x_label_area_size(45)
                .y_label_area_size(60)
                .build_cartesian_2d(xa..xb, ya..yb)
                .map_err(|e| plot_err(path, e))?;
            chart
                .configure_mesh()
                .x_desc(param)
                .y_desc("amplitude (rad)")
                .label_style(("sans-serif", 16))
                .draw()
                .map_err(|e| plot_err(path, e))?;
            for (bi, b) in branches.iter().enumerate() {
                let col = colours[bi % colours.len()];
                let q = b.points[0].orbit.config.subharmonic;
                // stable stretches as lines, unstable points as dots
                let mut first = true;
                let mut start = 0;
                while start < b.points.len() {
                    let stable = b.points[start].floquet.stability.is_stable();
                    let end = (start..b.points.len())
                        .find(|&i| b.points[i].floquet.stability.is_stable() != stable)
                        .unwrap_or(b.points.len());
                    if stable && end - start >= 2 {
                        let s = chart
                            .draw_series(LineSeries::new(
                                b.points[start..end].iter().map(|p| (p.param, p.amplitude)),
                                col.stroke_width(3),
                            ))
                            .map_err(|e| plot_err(path, e))?;
                        if first {
                            s.label(format!("period-{q}, stable"))
                                .legend(move |(x, y)| {
                                    PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(3))
                                });
                            first = false;
                        }
                    }
                    start = end;
                }
                let unstable: Vec<(f64, f64)> = b
                    .points
                    .iter()
                    .filter(|p| !p.floquet.stability.is_stable())
                    .map(|p| (p.param, p.amplitude))
                    .collect();
                if !unstable.is_empty() {
                    chart
                        .draw_series(unstable.iter().map(|&p| Circle::new(p, 2, RED.filled())))
                        .map_err(|e| plot_err(path, e))?
                        .label(format!("period-{q}, unstable"))
                        .legend(|(x, y)| Circle::new((x + 10, y), 3, RED.filled()));
                }
                for e in &b.events {
                    let p = (e.param, e.orbit.amplitude());
                    match e.kind {
                        EventKind::Fold => {
                            chart.draw_series([Cross::new(p, 8, BLACK.stroke_width(2))])
                        }
                        _ => chart.draw_series([TriangleMarker::new(p, 9, MAGENTA.filled())]),
                    }
                    .map_err(|e| plot_err(path, e))?;
                    chart
                        .draw_series([Text::new(
                            format!("{} {:.4}", e.kind.label(), e.param),
                            p,
                            ("sans-serif", 15),
                        )])
                        .map_err(|e| plot_err(path, e))?;
                }
            }
            chart
                .configure_series_labels()
                .label_font(("sans-serif", 16))
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| plot_err(path, e))?;
            Ok(())
        }};
    }
    with_backend(path, |r| draw!(r), |r| draw!(r))
}
