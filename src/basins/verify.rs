//! The check of a basin map against direct integration: every cell (the brute force of
//! `--bench`) or random cells (`--check`), labelled on the SIMD ensemble by the capture rule of
//! [`crate::basins::check`] ([`crate::basins::direct`], no trusted cells). The lanes do the
//! scalar stepper's arithmetic except sin/cos (≤ 2 ulp), so where a map's basins are intermingled
//! far below the cell size the ensemble and the scalar stepper can disagree on a centre — as two
//! scalar runs from centres 10⁻¹² apart do; the maps' accuracy sample reports that fraction.

use std::time::Instant;

use crate::basins::check::{random_cells, CaptureSettings};
use crate::basins::direct::{label_points, section_of, DirectSettings};
use crate::basins::{seconds, BasinMap, RefineSettings};
use crate::error::{Error, Result};
use crate::integrate::Rk4;

/// Label `points` directly against the map's attractors only (an attractor the map lacks
/// leaves its points unsettled): labels and periods.
fn direct_labels(
    rk: &Rk4,
    map: &BasinMap,
    points: &[[f64; 2]],
    s: &CaptureSettings,
) -> Result<Vec<(Option<u32>, usize)>> {
    let mut attractors = map.attractors.clone();
    let known = attractors.len() as u32;
    let settings = DirectSettings {
        capture: *s,
        discover_after: s.max_periods,
        ..DirectSettings::default()
    };
    let out = label_points(
        rk,
        section_of(rk),
        points,
        &mut attractors,
        &RefineSettings::default(),
        &settings,
        None,
        &|_| {},
    )?;
    Ok(out
        .into_iter()
        .map(|d| {
            let l = d.label.filter(|&l| l < known || l == crate::basins::SINK);
            let p = if l.is_some() {
                d.periods as usize
            } else {
                s.max_periods
            };
            (l, p)
        })
        .collect())
}

/// Label every cell of `map` by direct integration of its centre (the brute-force reference):
/// the label (None when unsettled) and the total number of section periods integrated.
pub fn brute_force_labels(
    rk: &Rk4,
    map: &BasinMap,
    s: &CaptureSettings,
) -> Result<(Vec<Option<u32>>, usize)> {
    let nb = map.grid.n_beta;
    let centres: Vec<[f64; 2]> = (0..map.grid.cells())
        .map(|c| map.cell_centre(c % nb, c / nb))
        .collect();
    let out = direct_labels(rk, map, &centres, s)?;
    let periods = out.iter().map(|o| o.1).sum();
    Ok((out.into_iter().map(|o| o.0).collect(), periods))
}

/// Agreement of a MICM map with direct integration on random cells.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CheckReport {
    pub samples: usize,
    /// Cells away from the basin boundaries: checked and agreeing.
    pub away_total: usize,
    pub away_agree: usize,
    /// Boundary cells: checked and agreeing.
    pub boundary_total: usize,
    pub boundary_agree: usize,
    /// Integrations not captured by any attractor within `max_periods`.
    pub unsettled: usize,
    /// Cells the integration assigned to another label than MICM: (i, j, micm, direct).
    pub disagreements: Vec<(usize, usize, u32, Option<u32>)>,
    pub seconds: f64,
}

impl CheckReport {
    pub fn away_fraction(&self) -> f64 {
        self.away_agree as f64 / self.away_total.max(1) as f64
    }
    pub fn boundary_fraction(&self) -> f64 {
        self.boundary_agree as f64 / self.boundary_total.max(1) as f64
    }
    pub fn overall_fraction(&self) -> f64 {
        (self.away_agree + self.boundary_agree) as f64 / self.samples.max(1) as f64
    }
}

/// Integrate the centres of `k` distinct random cells (seeded) directly and compare with the
/// MICM labels, separately away from and on boundary cells.
pub fn check_against_brute_force(
    rk: &Rk4,
    map: &BasinMap,
    k: usize,
    seed: u64,
    s: &CaptureSettings,
) -> Result<CheckReport> {
    let n = map.grid.cells();
    if k == 0 || k > n {
        return Err(Error::InvalidParameter {
            field: "check".into(),
            rule: format!("between 1 and the number of cells ({n})"),
            value: k as f64,
        });
    }
    let t = Instant::now();
    let cells = &random_cells(n, k, seed);
    let nb = map.grid.n_beta;
    let centres: Vec<[f64; 2]> = cells
        .iter()
        .map(|&c| map.cell_centre(c % nb, c / nb))
        .collect();
    let direct: Vec<Option<u32>> = direct_labels(rk, map, &centres, s)?
        .into_iter()
        .map(|o| o.0)
        .collect();
    let boundary = map.boundary();
    let mut r = CheckReport {
        samples: k,
        away_total: 0,
        away_agree: 0,
        boundary_total: 0,
        boundary_agree: 0,
        unsettled: 0,
        disagreements: Vec::new(),
        seconds: 0.0,
    };
    for (&c, &d) in cells.iter().zip(&direct) {
        let agree = d == Some(map.labels[c]);
        if d.is_none() {
            r.unsettled += 1;
        }
        if boundary[c] {
            r.boundary_total += 1;
            r.boundary_agree += usize::from(agree);
        } else {
            r.away_total += 1;
            r.away_agree += usize::from(agree);
        }
        if !agree {
            r.disagreements.push((c % nb, c / nb, map.labels[c], d));
        }
    }
    r.seconds = seconds(t);
    Ok(r)
}
