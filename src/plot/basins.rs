//! The basin map as a figure (`pendulab basins --png/--svg`, the dashboard's export of the basin
//! view): cells coloured by their attractor's label over β (π ticks) and v, each attractor's
//! section points marked, and a legend beside the map.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::basins::{BasinMap, SINK};
use crate::error::Result;
use crate::plot::figures::{BETA_LABEL, V_LABEL};
use crate::plot::label_colour;
use crate::plot::style::{
    marker_element, plot_err, series_marker, tick, AngleAxis, Figure, Marker, AXIS_SIZE, FONT,
    LEGEND_SIZE, TICK_SIZE, TITLE_SIZE,
};

/// Width in pixels of the legend beside the map (outside the data).
const LEGEND_WIDTH: u32 = 330;

/// The basin map as a figure: the cells coloured by their attractor's label over β (rad, π
/// ticks) and v, each attractor's section points marked by a shape of their own, and beside
/// the map a legend of the labels (the same colours as the dashboard's basin view) with their
/// basin fractions, then the caller's notes (`pendulab basins`: the grid, the basin entropy and
/// the Wada test).
pub struct BasinsFigure<'a> {
    pub map: &'a BasinMap,
    /// The title over the map.
    pub title: String,
    /// Lines under the legend (the grid, measures of the boundary).
    pub notes: Vec<String>,
}

/// The marker of attractor `k`'s points (white-filled on the map, outlined in black).
fn attractor_marker(k: usize) -> Marker {
    series_marker(k)
}

impl Figure for BasinsFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let map = self.map;
        let win = &map.window;
        let (nb, nv) = (map.grid.n_beta, map.grid.n_v);
        let w = area.dim_in_pixel().0;
        let (plot, legend) = area.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
        let mut chart = ChartBuilder::on(&plot)
            .caption(&self.title, (FONT, TITLE_SIZE))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(
                AngleAxis {
                    lo: win.beta_min,
                    hi: win.beta_max,
                },
                win.v_min..win.v_max,
            )
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(BETA_LABEL)
            .y_desc(V_LABEL)
            .y_label_formatter(&|y| tick(*y, 2))
            .label_style((FONT, TICK_SIZE))
            .axis_desc_style((FONT, AXIS_SIZE))
            .draw()
            .map_err(plot_err)?;
        // the cells, one rectangle per run of equal labels along β
        let [db, dv] = [
            (win.beta_max - win.beta_min) / nb as f64,
            (win.v_max - win.v_min) / nv as f64,
        ];
        let mut runs = Vec::new();
        for j in 0..nv {
            let mut i = 0;
            while i < nb {
                let l = map.label_at(i, j);
                let mut k = i + 1;
                while k < nb && map.label_at(k, j) == l {
                    k += 1;
                }
                let (b0, b1) = (win.beta_min + i as f64 * db, win.beta_min + k as f64 * db);
                let (v0, v1) = (win.v_min + j as f64 * dv, win.v_min + (j + 1) as f64 * dv);
                runs.push(Rectangle::new(
                    [(b0, v0), (b1, v1)],
                    label_colour(l).filled(),
                ));
                i = k;
            }
        }
        chart.draw_series(runs).map_err(plot_err)?;
        for (k, a) in map.attractors.iter().enumerate() {
            let size = if a.points.len() > 16 { 2 } else { 5 };
            let points: Vec<(f64, f64)> = a
                .points
                .iter()
                .map(|x| {
                    let b = win.beta_min + (x[0] - win.beta_min).rem_euclid(std::f64::consts::TAU);
                    (b, x[1])
                })
                .filter(|&(b, v)| b < win.beta_max && (win.v_min..=win.v_max).contains(&v))
                .collect();
            let marker = attractor_marker(k);
            chart
                .draw_series(
                    points
                        .iter()
                        .map(|&p| marker_element(marker, p, size + 2, RGBColor(0, 0, 0))),
                )
                .map_err(plot_err)?;
            chart
                .draw_series(
                    points
                        .iter()
                        .map(|&p| marker_element(marker, p, size, RGBColor(255, 255, 255))),
                )
                .map_err(plot_err)?;
        }
        self.draw_legend(&legend)
    }
}

impl BasinsFigure<'_> {
    /// The legend beside the map: a swatch and the attractor's marker per label, its name,
    /// its first section point and basin fraction; then the notes.
    fn draw_legend<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let map = self.map;
        let font = (FONT, LEGEND_SIZE).into_font().color(&BLACK);
        let head = (FONT, AXIS_SIZE).into_font().color(&BLACK);
        let x0 = 8;
        area.draw_text("attractor (β, v): basin", &head, (x0, 44))
            .map_err(plot_err)?;
        let mut entries: Vec<(u32, Option<Marker>, String)> = map
            .attractors
            .iter()
            .enumerate()
            .map(|(k, a)| {
                let at = match (a.period(), a.points.first()) {
                    (Some(_), Some(x)) => format!(" ({}, {})", tick(x[0], 2), tick(x[1], 2)),
                    _ => String::new(),
                };
                (
                    k as u32,
                    Some(attractor_marker(k)),
                    format!("{k}: {}{at}: {:.1} %", a.name(), 100.0 * a.basin_fraction),
                )
            })
            .collect();
        if map.sink_fraction > 0.0 {
            entries.push((
                SINK,
                None,
                format!("sink (no attractor): {:.1} %", 100.0 * map.sink_fraction),
            ));
        }
        let mut y = 72;
        for (label, marker, text) in &entries {
            area.draw(&Rectangle::new(
                [(x0, y), (x0 + 22, y + 18)],
                label_colour(*label).filled(),
            ))
            .map_err(plot_err)?;
            if let Some(m) = marker {
                area.draw(&marker_element(*m, (x0 + 11, y + 9), 6, RGBColor(0, 0, 0)))
                    .map_err(plot_err)?;
                area.draw(&marker_element(
                    *m,
                    (x0 + 11, y + 9),
                    4,
                    RGBColor(255, 255, 255),
                ))
                .map_err(plot_err)?;
            }
            area.draw_text(text, &font, (x0 + 30, y + 2))
                .map_err(plot_err)?;
            y += 26;
        }
        let lines = &self.notes;
        y += 12;
        for line in lines {
            area.draw_text(line, &font, (x0, y)).map_err(plot_err)?;
            y += 20;
        }
        Ok(())
    }
}
