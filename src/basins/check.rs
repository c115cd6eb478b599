//! Brute force: label a point by integrating the true equation until one of the known
//! attractors captures it, and the check of a MICM map against it on random cells.
//!
//! Capture: a periodic attractor captures the trajectory when its section point stays within
//! `periodic_radius` of one of the orbit's points for `periodic_confirm` consecutive periods; a
//! non-periodic attractor when at least 90 % of the last `set_window` section points lie within
//! `set_radius` of its sampled points. A trajectory not captured within `max_periods` is
//! "unsettled" (counted as a disagreement by the check).

use std::time::Instant;

use rayon::prelude::*;

use crate::basins::attractors::distance_to_set;
use crate::basins::interpolated::section_map;
use crate::basins::{seconds, BasinAttractor, BasinMap, SINK};
use crate::error::{Error, Result};
use crate::integrate::Rk4;

/// When a direct integration counts as settled on an attractor.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CaptureSettings {
    pub max_periods: usize,
    pub periodic_radius: f64,
    pub periodic_confirm: usize,
    pub set_radius: f64,
    pub set_window: usize,
}

impl Default for CaptureSettings {
    fn default() -> Self {
        CaptureSettings {
            max_periods: 3000,
            periodic_radius: 1e-3,
            periodic_confirm: 3,
            set_radius: 0.1,
            set_window: 50,
        }
    }
}

/// Integrate from `x` until an attractor captures it: Some((label, periods)); [`SINK`] when the
/// integration diverges; None when unsettled after `max_periods`.
pub fn capture(
    rk: &Rk4,
    x: [f64; 2],
    attractors: &[BasinAttractor],
    s: &CaptureSettings,
) -> Option<(u32, usize)> {
    let mut x = x;
    let mut run = vec![0usize; attractors.len()];
    let mut recent: Vec<std::collections::VecDeque<bool>> =
        vec![std::collections::VecDeque::with_capacity(s.set_window + 1); attractors.len()];
    for period in 1..=s.max_periods {
        x = match section_map(rk, x) {
            Ok(y) => y,
            Err(_) => return Some((SINK, period)),
        };
        for (k, a) in attractors.iter().enumerate() {
            if a.period().is_some() {
                if distance_to_set(x, &a.points) < s.periodic_radius {
                    run[k] += 1;
                    if run[k] >= s.periodic_confirm {
                        return Some((k as u32, period));
                    }
                } else {
                    run[k] = 0;
                }
            } else {
                let q = &mut recent[k];
                q.push_back(distance_to_set(x, &a.points) < s.set_radius);
                if q.len() > s.set_window {
                    q.pop_front();
                }
                if q.len() == s.set_window && 10 * q.iter().filter(|&&h| h).count() >= 9 * q.len() {
                    return Some((k as u32, period));
                }
            }
        }
    }
    None
}

/// Label every cell of `map` by direct integration of its centre (the brute-force reference):
/// the label (None when unsettled) and the total number of section periods integrated.
pub fn brute_force_labels(
    rk: &Rk4,
    map: &BasinMap,
    s: &CaptureSettings,
) -> (Vec<Option<u32>>, usize) {
    let nb = map.grid.n_beta;
    let out: Vec<(Option<u32>, usize)> = (0..map.grid.cells())
        .into_par_iter()
        .with_min_len(16)
        .map(|c| {
            let x = map.cell_centre(c % nb, c / nb);
            match capture(rk, x, &map.attractors, s) {
                Some((l, p)) => (Some(l), p),
                None => (None, s.max_periods),
            }
        })
        .collect();
    let periods = out.iter().map(|o| o.1).sum();
    (out.into_iter().map(|o| o.0).collect(), periods)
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

/// SplitMix64: a small deterministic generator for picking cells.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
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
    // partial Fisher–Yates: k distinct cells
    let mut order: Vec<usize> = (0..n).collect();
    let mut state = seed;
    for i in 0..k {
        let r = i + (splitmix(&mut state) % (n - i) as u64) as usize;
        order.swap(i, r);
    }
    let cells = &order[..k];
    let nb = map.grid.n_beta;
    let direct: Vec<Option<u32>> = cells
        .par_iter()
        .map(|&c| capture(rk, map.cell_centre(c % nb, c / nb), &map.attractors, s).map(|o| o.0))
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
