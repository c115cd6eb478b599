//! Brute force: label a point by integrating the true equation until one of the known
//! attractors captures it (the rule below, shared by the scalar [`capture`] and the ensemble's
//! direct labelling of [`crate::basins::direct`]), and the random cells of the checks.
//!
//! Capture: a periodic attractor captures the trajectory when its section point stays within
//! `periodic_radius` of one of the orbit's points for `periodic_confirm` consecutive periods; a
//! non-periodic attractor when at least 90 % of the last `set_window` section points lie within
//! `set_radius` of its sampled points. A trajectory not captured within `max_periods` is
//! "unsettled" (counted as a disagreement by the check).

use std::collections::VecDeque;

use crate::basins::attractors::distance_to_set;
use crate::basins::interpolated::section_map;
use crate::basins::{BasinAttractor, SINK};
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

/// The capture test of one trajectory, fed one section point per period (the rule of the
/// module's header, shared by the scalar [`capture`] and the ensemble's direct labelling).
#[derive(Debug, Clone, Default)]
pub struct CaptureState {
    /// Consecutive periods within the radius of each periodic attractor.
    run: Vec<usize>,
    /// Hits of the last `set_window` periods on each non-periodic attractor.
    recent: Vec<VecDeque<bool>>,
}

impl CaptureState {
    /// Counts for `attractors` attractors.
    pub fn new(attractors: usize) -> Self {
        let mut c = CaptureState::default();
        c.extend(attractors);
        c
    }

    /// Room for attractors found since (their counts start empty).
    pub fn extend(&mut self, attractors: usize) {
        self.run.resize(attractors.max(self.run.len()), 0);
        self.recent
            .resize(attractors.max(self.recent.len()), VecDeque::new());
    }

    /// Take the section point `x` of the next period: the attractor that captures the
    /// trajectory now, if any.
    pub fn observe(
        &mut self,
        x: [f64; 2],
        attractors: &[BasinAttractor],
        s: &CaptureSettings,
    ) -> Option<u32> {
        self.extend(attractors.len());
        for (k, a) in attractors.iter().enumerate() {
            if a.period().is_some() {
                if distance_to_set(x, &a.points) < s.periodic_radius {
                    self.run[k] += 1;
                    if self.run[k] >= s.periodic_confirm {
                        return Some(k as u32);
                    }
                } else {
                    self.run[k] = 0;
                }
            } else {
                let q = &mut self.recent[k];
                q.push_back(distance_to_set(x, &a.points) < s.set_radius);
                if q.len() > s.set_window {
                    q.pop_front();
                }
                if q.len() == s.set_window && 10 * q.iter().filter(|&&h| h).count() >= 9 * q.len() {
                    return Some(k as u32);
                }
            }
        }
        None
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
    let mut state = CaptureState::new(attractors.len());
    for period in 1..=s.max_periods {
        x = match section_map(rk, x) {
            Ok(y) => y,
            Err(_) => return Some((SINK, period)),
        };
        if let Some(k) = state.observe(x, attractors, s) {
            return Some((k, period));
        }
    }
    None
}

/// SplitMix64: a small deterministic generator for picking cells.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// `k` distinct cells of `n` (k ≤ n) drawn by a partial Fisher–Yates shuffle seeded with `seed`.
pub(crate) fn random_cells(n: usize, k: usize, seed: u64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    let mut state = seed;
    for i in 0..k.min(n) {
        let r = i + (splitmix(&mut state) % (n - i) as u64) as usize;
        order.swap(i, r);
    }
    order.truncate(k.min(n));
    order
}
