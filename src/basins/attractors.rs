//! Refinement of candidate attractors by the true equation and merging of duplicates.
//!
//! The periodic groups of the cell sorting are only approximations of attractors. As Ge, Tsen &
//! Lee do for MICM, each candidate is refined by integrating the true equation of motion from
//! its group to the exact attractor (a transient, then section samples), which is classified by
//! [`crate::analysis::detect_period`] (period-p with rotation number) or, when it does not
//! repeat, by its largest Lyapunov exponent ([`crate::analysis::classify`]: chaotic or
//! quasi-periodic). Candidates that reach the same attractor are merged: periodic orbits when
//! they have the same period and rotation number and share a section point (β mod 2π) — so the
//! same orbit entered at a different phase is recognised — non-periodic sets when most sample
//! points of one lie on the other.

use rayon::prelude::*;

use crate::analysis::classify::{
    classify, detect_period, section_distance, Attractor, MAX_PERIOD, PERIOD_TOL,
};
use crate::analysis::lyapunov_spectrum;
use crate::basins::interpolated::section_map;
use crate::basins::{wrap_point, SINK};
use crate::error::{Error, Result};
use crate::integrate::ensemble::{Ensemble, LANES};
use crate::integrate::Rk4;

/// How candidates are refined and compared.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RefineSettings {
    /// Section periods integrated from a candidate before sampling.
    pub transient: usize,
    /// Section periods sampled for the period detection (≥ 3·MAX_PERIOD).
    pub sample: usize,
    /// Closeness of P^p(x) to x for a period-p orbit.
    pub period_tol: f64,
    /// Two periodic orbits with a common point closer than this are the same orbit.
    pub merge_tol: f64,
    /// A sample point lies on a non-periodic attractor when it is closer than this to one of
    /// the attractor's points.
    pub set_tol: f64,
    /// Periods of the Lyapunov run (and points kept) for a non-periodic attractor.
    pub lyapunov_periods: usize,
}

impl Default for RefineSettings {
    fn default() -> Self {
        RefineSettings {
            transient: 400,
            sample: 3 * MAX_PERIOD + 8,
            period_tol: PERIOD_TOL,
            merge_tol: 1e-3,
            set_tol: 0.1,
            lyapunov_periods: 1000,
        }
    }
}

impl RefineSettings {
    pub fn validate(&self) -> Result<()> {
        if self.sample < 3 * MAX_PERIOD {
            return Err(Error::InvalidParameter {
                field: "refine sample".into(),
                rule: format!(">= {} periods", 3 * MAX_PERIOD),
                value: self.sample as f64,
            });
        }
        for (field, v) in [
            ("refine period_tol", self.period_tol),
            ("refine merge_tol", self.merge_tol),
            ("refine set_tol", self.set_tol),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(Error::InvalidParameter {
                    field: field.into(),
                    rule: "> 0".into(),
                    value: v,
                });
            }
        }
        if self.lyapunov_periods < 100 {
            return Err(Error::InvalidParameter {
                field: "refine lyapunov_periods".into(),
                rule: ">= 100".into(),
                value: self.lyapunov_periods as f64,
            });
        }
        Ok(())
    }
}

/// One attractor of the basin map, refined by the true equation.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BasinAttractor {
    /// period-p (with rotation number), chaotic or quasi-periodic.
    pub kind: Attractor,
    /// Exact section points, β wrapped to (−π, π]: the p points of a period-p orbit in order,
    /// or the sampled points of a non-periodic attractor.
    pub points: Vec<[f64; 2]>,
    /// Mean turns of β per section period.
    pub rotation: f64,
    /// λ1 per unit τ of a non-periodic attractor (None for periodic orbits).
    pub lambda1: Option<f64>,
    /// Cells labelled with this attractor and their fraction of the window.
    pub cells: usize,
    pub basin_fraction: f64,
    /// Candidates (periodic groups) merged into this attractor.
    pub candidates: usize,
}

impl BasinAttractor {
    /// The period, if periodic.
    pub fn period(&self) -> Option<usize> {
        self.kind.period()
    }

    /// `period-1`, `period-2 rotating +1/2`, `chaotic`, …
    pub fn name(&self) -> String {
        let base = self.kind.label();
        match self.period() {
            Some(_) if self.rotation.abs() < 1e-9 => base,
            Some(p) => {
                let turns = (self.rotation * p as f64).round() as i64;
                let g = gcd(turns.unsigned_abs(), p as u64);
                let (num, den) = (turns.unsigned_abs() / g, p as u64 / g);
                let dir = if turns > 0 { "+" } else { "-" };
                if den == 1 {
                    format!("{base} rotating {dir}{num}")
                } else {
                    format!("{base} rotating {dir}{num}/{den}")
                }
            }
            None if self.rotation.abs() < 0.01 => base,
            None => format!("{base} (rotation {:+.3})", self.rotation),
        }
    }
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a.max(1)
    } else {
        gcd(b, a % b)
    }
}

/// The true attractor reached from a candidate: consecutive section points (β unwrapped) and
/// the detected period with rotation number.
#[derive(Debug, Clone, PartialEq)]
pub struct Orbit {
    pub points: Vec<[f64; 2]>,
    pub periodic: Option<(usize, f64)>,
}

/// Integrate the true section map from `x`: `transient` periods, then `sample` points, and
/// detect the period. Err on divergence.
pub fn settle_orbit(rk: &Rk4, x: [f64; 2], s: &RefineSettings) -> Result<Orbit> {
    let mut x = x;
    for _ in 0..s.transient {
        x = section_map(rk, x)?;
    }
    let mut points = Vec::with_capacity(s.sample);
    for _ in 0..s.sample {
        x = section_map(rk, x)?;
        points.push(x);
    }
    let periodic = detect_period(&points, MAX_PERIOD, s.period_tol);
    Ok(Orbit { points, periodic })
}

/// [`settle_orbit`] from each of `starts` (None where the integration diverges), the starts
/// [`LANES`] at a time in the lanes of the SIMD ensemble (each lane the scalar section map of
/// its start to rounding), the batches in parallel. Each lane's arithmetic does not depend on
/// its neighbours, so neither do the orbits on the batching or the thread count.
pub fn settle_orbits(rk: &Rk4, starts: &[[f64; 2]], s: &RefineSettings) -> Vec<Option<Orbit>> {
    if starts.is_empty() {
        return Vec::new();
    }
    // enough batches to keep every thread busy, no batch wider than the ensemble
    let batch = starts
        .len()
        .div_ceil(rayon::current_num_threads())
        .clamp(1, LANES);
    starts
        .par_chunks(batch)
        .flat_map_iter(|chunk| settle_batch(rk, chunk, s))
        .collect()
}

/// [`settle_orbit`] of up to [`LANES`] starts on one ensemble.
fn settle_batch(rk: &Rk4, starts: &[[f64; 2]], s: &RefineSettings) -> Vec<Option<Orbit>> {
    let Ok(mut e) = Ensemble::from_steppers(&vec![rk.clone(); starts.len()], starts) else {
        // not reached: a batch is 1 to LANES starts on one stepper
        return starts
            .iter()
            .map(|&x| settle_orbit(rk, x, s).ok())
            .collect();
    };
    for _ in 0..s.transient {
        if e.all_diverged() {
            break;
        }
        e.advance_period();
    }
    let mut points = vec![Vec::with_capacity(s.sample); starts.len()];
    for _ in 0..s.sample {
        if e.all_diverged() {
            break;
        }
        e.advance_period();
        for (i, p) in points.iter_mut().enumerate() {
            p.push(e.state(i));
        }
    }
    points
        .into_iter()
        .enumerate()
        .map(|(i, points)| {
            e.status(i).ok()?;
            let periodic = detect_period(&points, MAX_PERIOD, s.period_tol);
            Some(Orbit { points, periodic })
        })
        .collect()
}

/// Smallest section distance (β mod 2π) from `x` to any point of `set`.
pub fn distance_to_set(x: [f64; 2], set: &[[f64; 2]]) -> f64 {
    set.iter()
        .map(|&y| section_distance(x, y))
        .fold(f64::INFINITY, f64::min)
}

/// True when `orbit` reaches the attractor `a`: the same period-p orbit (same p and rotation,
/// a common point within `merge_tol`, whichever phase it was entered at), or for a sample that
/// does not repeat (non-periodic, or still converging) at least half of its points within
/// `set_tol` of the attractor's points. A periodic sample never merges into a non-periodic
/// attractor.
pub fn same_attractor(a: &BasinAttractor, orbit: &Orbit, s: &RefineSettings) -> bool {
    match (a.kind.period(), orbit.periodic) {
        (Some(p), Some((q, rot))) => {
            p == q
                && (a.rotation - rot).abs() < 1e-9
                && distance_to_set(*orbit.points.last().expect("sample > 0"), &a.points)
                    < s.merge_tol
        }
        // non-periodic motion on a non-periodic attractor, or a slowly converging orbit on a
        // periodic one (its sample has not yet repeated within period_tol)
        (_, None) => {
            let near = orbit
                .points
                .iter()
                .filter(|&&x| distance_to_set(x, &a.points) < s.set_tol)
                .count();
            2 * near >= orbit.points.len()
        }
        (None, Some(_)) => false,
    }
}

/// A new attractor from a refined orbit; a non-periodic one gets a Lyapunov run (its points
/// become the attractor's sample) to tell chaos from quasi-periodicity.
pub fn new_attractor(rk: &Rk4, orbit: &Orbit, s: &RefineSettings) -> Result<BasinAttractor> {
    let last = *orbit.points.last().expect("sample > 0");
    match orbit.periodic {
        Some((period, rotation)) => {
            let n = orbit.points.len();
            Ok(BasinAttractor {
                kind: Attractor::Periodic { period, rotation },
                points: orbit.points[n - period..]
                    .iter()
                    .map(|&x| wrap_point(x))
                    .collect(),
                rotation,
                lambda1: None,
                cells: 0,
                basin_fraction: 0.0,
                candidates: 0,
            })
        }
        None => {
            let (est, pts) = lyapunov_spectrum(rk.clone(), last, 0, s.lyapunov_periods)?;
            let kind = classify(&pts, est.exponents[0], est.error[0], s.period_tol);
            let rotation = match kind {
                Attractor::Periodic { rotation, .. } => rotation,
                _ => (pts[pts.len() - 1][0] - last[0]) / (std::f64::consts::TAU * pts.len() as f64),
            };
            // a slow transient can still end on a periodic orbit: keep its p points then
            let keep = kind.period().unwrap_or(pts.len());
            Ok(BasinAttractor {
                kind,
                points: pts[pts.len() - keep..]
                    .iter()
                    .map(|&x| wrap_point(x))
                    .collect(),
                rotation,
                lambda1: Some(est.exponents[0]),
                cells: 0,
                basin_fraction: 0.0,
                candidates: 0,
            })
        }
    }
}

/// Refine the candidates (representative points of the periodic groups, in the lanes of the
/// SIMD ensemble by [`settle_orbits`] — each integration is independent, so the result does
/// not depend on the thread count), then merge
/// them in order into `attractors`. Returns the attractor label of every candidate ([`SINK`]
/// when its integration diverges).
pub fn resolve_candidates(
    rk: &Rk4,
    representatives: &[[f64; 2]],
    attractors: &mut Vec<BasinAttractor>,
    s: &RefineSettings,
) -> Result<Vec<u32>> {
    let orbits = settle_orbits(rk, representatives, s);
    let mut labels = Vec::with_capacity(orbits.len());
    for orbit in &orbits {
        let Some(orbit) = orbit else {
            labels.push(SINK);
            continue;
        };
        let label = match attractors.iter().position(|a| same_attractor(a, orbit, s)) {
            Some(k) => k,
            None => {
                attractors.push(new_attractor(rk, orbit, s)?);
                attractors.len() - 1
            }
        };
        attractors[label].candidates += 1;
        labels.push(label as u32);
    }
    Ok(labels)
}
