//! Periodicity on the stroboscopic section (docs/model.md §3): the distance of two section
//! points with β compared modulo 2π, and the period (with the rotation number) of a sequence of
//! section points. Used by the classification of attractors and by control laws that record a
//! target orbit.

use std::f64::consts::TAU;

use crate::model::wrap_angle;

/// Largest period looked for.
pub const MAX_PERIOD: usize = 64;

/// Default closeness of P^p(x) to x on the section (β mod 2π and v).
pub const PERIOD_TOL: f64 = 1e-5;

/// Distance of two section points with β compared modulo 2π.
pub fn section_distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    wrap_angle(a[0] - b[0]).hypot(a[1] - b[1])
}

/// The smallest p ≤ `max_p` such that the last points repeat with period p (each of the last
/// max(2p, 16) points within `tol` of the one p later), with the rotation number.
pub fn detect_period(points: &[[f64; 2]], max_p: usize, tol: f64) -> Option<(usize, f64)> {
    let n = points.len();
    for p in 1..=max_p {
        let pairs = (2 * p).max(16);
        if n < p + pairs {
            break;
        }
        let ok = (n - p - pairs..n - p).all(|i| section_distance(points[i], points[i + p]) < tol);
        if ok {
            let turns = ((points[n - 1][0] - points[n - 1 - p][0]) / TAU).round();
            return Some((p, turns / p as f64 + 0.0));
        }
    }
    None
}
