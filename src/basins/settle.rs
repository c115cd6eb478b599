//! Settling points on the interpolated map: iterate P̄ from a point (Tongue & Gu's interpolated
//! cell mapping, 1988) until the point is captured by the core of one of the refined
//! attractors. No integration is involved.
//!
//! The core of a periodic attractor is every cell whose centre lies within `periodic_radius` of
//! one of its section points (or that contains one); the core of a non-periodic attractor is
//! every cell within `set_radius` of one of its sampled points. A point is captured by a
//! periodic attractor after `periodic_confirm` consecutive steps in its core, by a non-periodic
//! one after `set_confirm` steps in its core with at most `set_misses` consecutive steps out.
//! A point that leaves the window is continued on the parent (context) map when there is one,
//! and goes to the sink otherwise.

use crate::analysis::classify::section_distance;
use crate::basins::interpolated::InterpolatedMap;
use crate::basins::{cell_centre, cell_size, BasinAttractor, SINK};

/// No attractor's core.
const NO_CORE: u32 = u32::MAX - 1;

/// Longest continuation of a point on the interpolated map.
pub const MAX_SETTLE_STEPS: u32 = 1000;

/// Radii and confirmations of the capture on the interpolated map.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SettleSettings {
    pub periodic_radius: f64,
    pub periodic_confirm: u32,
    pub set_radius: f64,
    pub set_confirm: u32,
    pub set_misses: u32,
}

impl Default for SettleSettings {
    fn default() -> Self {
        SettleSettings {
            periodic_radius: 0.05,
            periodic_confirm: 3,
            set_radius: 0.05,
            set_confirm: 20,
            set_misses: 4,
        }
    }
}

/// The attractor whose core each cell belongs to (the first attractor wins where cores meet).
pub fn attractor_cores(
    map: &InterpolatedMap,
    attractors: &[BasinAttractor],
    s: &SettleSettings,
) -> Vec<u32> {
    let (w, g) = (&map.window, map.grid);
    let h = cell_size(w, &g);
    let mut core = vec![NO_CORE; g.cells()];
    for (k, a) in attractors.iter().enumerate() {
        let r = if a.period().is_some() {
            s.periodic_radius
        } else {
            s.set_radius
        };
        // cells per axis the radius spans, at least the cell containing the point
        let (ri, rj) = ((r / h[0]).ceil() as isize, (r / h[1]).ceil() as isize);
        for &x in &a.points {
            let Some(c) = map.cell_of(x) else { continue };
            let (ci, cj) = ((c % g.n_beta) as isize, (c / g.n_beta) as isize);
            if core[c] == NO_CORE {
                core[c] = k as u32;
            }
            for dj in -rj..=rj {
                let j = cj + dj;
                if j < 0 || j >= g.n_v as isize {
                    continue;
                }
                for di in -ri..=ri {
                    let mut i = ci + di;
                    if w.is_full_turn() {
                        i = i.rem_euclid(g.n_beta as isize);
                    } else if i < 0 || i >= g.n_beta as isize {
                        continue;
                    }
                    let cell = j as usize * g.n_beta + i as usize;
                    let centre = cell_centre(w, &g, i as usize, j as usize);
                    if core[cell] == NO_CORE && section_distance(centre, x) < r {
                        core[cell] = k as u32;
                    }
                }
            }
        }
    }
    core
}

/// A map prepared for settling points: its attractor cores, and the parent map that points
/// leaving the window are handed to.
pub struct Settler<'a> {
    pub map: &'a InterpolatedMap,
    core: Vec<u32>,
    periodic: Vec<bool>,
    settings: SettleSettings,
    /// Labels returned for a point that is not captured in time (the context's sorting).
    fallback: Option<&'a [u32]>,
    parent: Option<&'a Settler<'a>>,
}

impl<'a> Settler<'a> {
    pub fn new(
        map: &'a InterpolatedMap,
        attractors: &[BasinAttractor],
        settings: SettleSettings,
        fallback: Option<&'a [u32]>,
        parent: Option<&'a Settler<'a>>,
    ) -> Self {
        Settler {
            map,
            core: attractor_cores(map, attractors, &settings),
            periodic: attractors.iter().map(|a| a.period().is_some()).collect(),
            settings,
            fallback,
            parent,
        }
    }

    /// Iterate P̄ from `x` until an attractor captures it: (label, steps), [`SINK`] when it
    /// leaves the outermost window or a corner image diverged; None when not captured within
    /// [`MAX_SETTLE_STEPS`] (unless fallback labels were given: then the label of the cell
    /// reached).
    pub fn settle(&self, x: [f64; 2]) -> Option<(u32, u32)> {
        let s = &self.settings;
        let mut x = x;
        let (mut current, mut hits, mut misses) = (NO_CORE, 0u32, 0u32);
        for step in 0..MAX_SETTLE_STEPS {
            let Some((c, xi, zeta)) = self.map.locate(x) else {
                return match self.parent {
                    Some(p) => p.settle(x).map(|(l, n)| (l, n + step)),
                    None => Some((SINK, step)),
                };
            };
            let k = self.core[c];
            if k != NO_CORE {
                if k == current {
                    hits += 1;
                } else {
                    (current, hits) = (k, 1);
                }
                misses = 0;
                let need = if self.periodic[k as usize] {
                    s.periodic_confirm
                } else {
                    s.set_confirm
                };
                if hits >= need {
                    return Some((k, step));
                }
            } else if current != NO_CORE {
                misses += 1;
                let allowed = if self.periodic[current as usize] {
                    0
                } else {
                    s.set_misses
                };
                if misses > allowed {
                    (current, hits, misses) = (NO_CORE, 0, 0);
                }
            }
            x = match self.map.apply_located(c, xi, zeta) {
                Some(y) => y,
                None => return Some((SINK, step)),
            };
        }
        let fallback = self.fallback?;
        Some((
            self.map.cell_of(x).map_or(SINK, |c| fallback[c]),
            MAX_SETTLE_STEPS,
        ))
    }
}
