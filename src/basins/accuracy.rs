//! The stated accuracy of a basin map: a random sample of its cells is labelled by direct
//! integration on the SIMD ensemble ([`crate::basins::direct`], no trusted cells: every sampled
//! centre is followed until an attractor captures it) and compared with the map. The agreement
//! is a binomial proportion; its 95 % interval is Wilson's score interval (E. B. Wilson, "Probable
//! inference, the law of succession, and statistical inference", JASA 22 (1927) 209),
//!
//! ```text
//! (p̂ + z²/2n ± z √(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n),   z = 1.96,
//! ```
//!
//! which stays inside [0, 1] and is honest near p̂ = 1, where the normal interval collapses. The
//! basin fractions get the same interval from the sampled labels. The sample's own time gives
//! the estimated cost of labelling every cell (`--exact`) and the unresolved ones (`--refine`).

use std::time::Instant;

use crate::basins::attractors::RefineSettings;
use crate::basins::check::random_cells;
use crate::basins::direct::{label_points, DirectSettings};
use crate::basins::{cell_centre, seconds, BasinAttractor, BasinMap, Grid, Window};
use crate::error::Result;
use crate::integrate::{Rk4, Section};

/// The sampled agreement below which a map carries a warning.
pub const TARGET_AGREEMENT: f64 = 0.98;

/// The displacement (in cells along β) of the perturbed twin of each sampled centre.
pub const PERTURBATION: f64 = 1e-9;

/// z of a two-sided 95 % interval.
const Z95: f64 = 1.959_963_984_540_054;

/// Wilson's 95 % score interval of `k` successes in `n` trials ((0, 1) for n = 0).
pub fn wilson_interval(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (n, p) = (n as f64, k as f64 / n as f64);
    let z2 = Z95 * Z95;
    let centre = p + z2 / (2.0 * n);
    let half = Z95 * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    let d = 1.0 + z2 / n;
    // the bounds are exactly 0 and 1 at p̂ = 0 and 1 (rounding would leave them just inside)
    let low = if k == 0 {
        0.0
    } else {
        ((centre - half) / d).max(0.0)
    };
    let high = if k as f64 == n {
        1.0
    } else {
        ((centre + half) / d).min(1.0)
    };
    (low, high)
}

/// A basin fraction from the sample with its interval.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SampledFraction {
    pub fraction: f64,
    pub low: f64,
    pub high: f64,
}

/// The accuracy a map states: its agreement with direct integration on a random sample.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SampledAccuracy {
    pub samples: usize,
    pub agree: usize,
    /// Sampled cells no attractor captured within the capture's periods (counted as
    /// disagreeing).
    pub unsettled: usize,
    pub fraction: f64,
    /// Wilson's 95 % interval of the agreement.
    pub low: f64,
    pub high: f64,
    /// Per attractor (index as in the map), its basin fraction among the sampled cells.
    pub basin_fractions: Vec<SampledFraction>,
    /// Sampled centres whose label changes when the centre moves by [`PERTURBATION`] of a
    /// cell along β: their basins intermingle far below the cell size, so no integrator with
    /// other rounding can be expected to agree on them.
    pub sensitive: usize,
    /// Mean periods a sampled cell was integrated.
    pub mean_periods: f64,
    /// Wall-clock seconds of the sample.
    pub seconds: f64,
}

impl SampledAccuracy {
    /// True when the sampled agreement is below [`TARGET_AGREEMENT`].
    pub fn below_target(&self) -> bool {
        self.fraction < TARGET_AGREEMENT
    }

    /// The fraction of sampled centres whose label a perturbation far below the cell changes.
    pub fn sensitive_fraction(&self) -> f64 {
        self.sensitive as f64 / self.samples.max(1) as f64
    }

    /// Estimated seconds to label `cells` cells by direct integration at the sample's pace
    /// (the sample integrates two points per cell).
    pub fn seconds_for(&self, cells: usize) -> f64 {
        0.5 * self.seconds * cells as f64 / self.samples.max(1) as f64
    }
}

/// Seconds as text: "0.4 s", "12 s", "3.5 min", "2.0 h".
fn duration(seconds: f64) -> String {
    if seconds < 10.0 {
        format!("{seconds:.1} s")
    } else if seconds < 120.0 {
        format!("{seconds:.0} s")
    } else if seconds < 7200.0 {
        format!("{:.1} min", seconds / 60.0)
    } else {
        format!("{:.1} h", seconds / 3600.0)
    }
}

/// The estimated seconds of `--refine` (the map, then its unresolved cells at the sample's
/// pace) and of `--exact` (every cell at the sample's pace).
pub fn estimated_seconds(map: &BasinMap) -> Option<(f64, f64)> {
    let acc = map.accuracy.as_ref()?;
    Some((
        map.timing.total + acc.seconds_for(map.unresolved_cells()),
        acc.seconds_for(map.labels.len()),
    ))
}

/// The warning of a map whose sampled agreement is below [`TARGET_AGREEMENT`], naming
/// `--refine` and `--exact` with their estimated time (None otherwise).
pub fn accuracy_warning(map: &BasinMap) -> Option<String> {
    let (refine, exact) = estimated_seconds(map)?;
    warning_text(
        map,
        &format!("about {}", duration(refine)),
        &format!("about {}", duration(exact)),
    )
}

/// [`accuracy_warning`] with the estimates named by `refine` and `exact` (e.g. where a JSON
/// document keeps them).
pub fn warning_text(map: &BasinMap, refine: &str, exact: &str) -> Option<String> {
    let acc = map.accuracy.as_ref()?;
    if !acc.below_target() {
        return None;
    }
    let after = if map.refinement.is_some() {
        " even after direct labelling (raise --levels or --grid)"
    } else {
        ""
    };
    Some(format!(
        "warning: sampled agreement with direct integration {:.1}% [{:.1}, {:.1}] ({} cells) is below {:.0}%{after}; --refine ({refine}) or --exact ({exact}) label the uncertain cells by direct integration",
        100.0 * acc.fraction,
        100.0 * acc.low,
        100.0 * acc.high,
        acc.samples,
        100.0 * TARGET_AGREEMENT,
    ))
}

/// The cells of a sample of `k` (at most every cell) drawn with `seed`.
pub fn sample_cells(grid: Grid, k: usize, seed: u64) -> Vec<usize> {
    random_cells(grid.cells(), k.min(grid.cells()), seed)
}

/// Label `k` random cells' centres (seeded) by direct integration and compare with `labels`;
/// `attractors` grows by any attractor the integration finds that the map did not.
#[allow(clippy::too_many_arguments)]
pub fn sampled_accuracy(
    rk: &Rk4,
    section: Section,
    window: &Window,
    grid: Grid,
    labels: &[u32],
    attractors: &mut Vec<BasinAttractor>,
    refine: &RefineSettings,
    direct: &DirectSettings,
    k: usize,
    seed: u64,
) -> Result<SampledAccuracy> {
    let t = Instant::now();
    let cells = sample_cells(grid, k, seed);
    let centres: Vec<[f64; 2]> = cells
        .iter()
        .map(|&c| cell_centre(window, &grid, c % grid.n_beta, c / grid.n_beta))
        .collect();
    // each centre and its twin moved by PERTURBATION of a cell, in one run
    let h = crate::basins::cell_size(window, &grid);
    let points: Vec<[f64; 2]> = centres
        .iter()
        .flat_map(|&x| [x, [x[0] + PERTURBATION * h[0], x[1]]])
        .collect();
    let both = label_points(
        rk,
        section,
        &points,
        attractors,
        refine,
        direct,
        None,
        &|_| {},
    )?;
    let out: Vec<_> = both.iter().step_by(2).copied().collect();
    let sensitive = both
        .chunks_exact(2)
        .filter(|p| p[0].label != p[1].label)
        .count();
    let n = cells.len();
    let agree = cells
        .iter()
        .zip(&out)
        .filter(|(&c, d)| d.label == Some(labels[c]))
        .count();
    let unsettled = out.iter().filter(|d| d.label.is_none()).count();
    let basin_fractions = (0..attractors.len() as u32)
        .map(|a| {
            let m = out.iter().filter(|d| d.label == Some(a)).count();
            let (low, high) = wilson_interval(m, n);
            SampledFraction {
                fraction: m as f64 / n.max(1) as f64,
                low,
                high,
            }
        })
        .collect();
    let (low, high) = wilson_interval(agree, n);
    let periods: u64 = out.iter().map(|d| u64::from(d.periods)).sum();
    Ok(SampledAccuracy {
        samples: n,
        agree,
        unsettled,
        fraction: agree as f64 / n.max(1) as f64,
        low,
        high,
        basin_fractions,
        sensitive,
        mean_periods: periods as f64 / n.max(1) as f64,
        seconds: seconds(t),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Wilson's interval contains the estimate, narrows as n grows, and stays in [0, 1].
    #[test]
    fn wilson_interval_is_sane() {
        let (lo, hi) = wilson_interval(98, 100);
        assert!(lo < 0.98 && hi > 0.98 && hi <= 1.0, "{lo} {hi}");
        let (lo2, hi2) = wilson_interval(980, 1000);
        assert!(hi2 - lo2 < hi - lo);
        let (lo, hi) = wilson_interval(100, 100);
        assert!(hi == 1.0 && lo > 0.95 && lo < 1.0, "{lo}");
        // the textbook value: 8 of 10 gives about (0.490, 0.943)
        let (lo, hi) = wilson_interval(8, 10);
        assert!(
            (lo - 0.4902).abs() < 1e-3 && (hi - 0.9433).abs() < 1e-3,
            "{lo} {hi}"
        );
    }
}
