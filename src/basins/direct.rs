//! Direct labelling of many points on the SIMD ensemble: every point is integrated with the true
//! equation until one of the known attractors captures it — the capture rule of
//! [`crate::basins::check`], so the ensemble and the scalar check label a point alike — or, with
//! a trusted map, until it has stayed `trusted_confirm` consecutive periods in cells whose label
//! is already certain (the recurrence labelling of Datseris & Wagemakers, "Effortless estimation
//! of basins of attraction", Chaos 32, 023104 (2022): a trajectory is labelled once it has
//! stayed in a known attractor's or basin's cells for a few consecutive periods).
//!
//! [`LANES`] trajectories share one ensemble; a lane whose trajectory is labelled takes the next
//! point at once ([`Ensemble::set_state`]: the section map repeats every period), so the lanes
//! stay full. Points are handed out in chunks to rayon's threads; each point's result depends
//! only on the point, never on the chunking or the thread count.
//!
//! Trajectories that no attractor captures in `discover_after` periods may have found one the
//! cell sorting missed: a few of them are refined by [`resolve_candidates`] (the true attractor
//! reached from their current state, merged with the known ones), any new attractor is appended,
//! and the integration goes on, up to `max_periods` (then the point is "unsettled").

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::basins::attractors::{resolve_candidates, RefineSettings};
use crate::basins::check::{CaptureSettings, CaptureState};
use crate::basins::{BasinAttractor, Grid, Window, SINK};
use crate::error::Result;
use crate::integrate::ensemble::{Ensemble, LANES};
use crate::integrate::{Rk4, Section};

/// Trajectories kept apart for the discovery of a missed attractor after each round.
const DISCOVERY_SAMPLE: usize = 8;

/// Most points per chunk handed to one thread (a few ensembles' worth, so the lanes stay full;
/// fewer when there are few points, so every thread gets some).
const CHUNK: usize = 16 * LANES;

/// How a point is labelled by direct integration.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DirectSettings {
    pub capture: CaptureSettings,
    /// Consecutive periods in trusted cells of one label that label a trajectory.
    pub trusted_confirm: u32,
    /// Periods after which uncaptured trajectories are searched for a missed attractor (then
    /// again after 4× as many, and so on up to `capture.max_periods`).
    pub discover_after: usize,
}

impl Default for DirectSettings {
    fn default() -> Self {
        DirectSettings {
            capture: CaptureSettings::default(),
            trusted_confirm: 2,
            discover_after: 150,
        }
    }
}

/// Cells whose label is certain (a trajectory entering them may take their label): a window,
/// its grid and per cell the label or [`Trusted::UNKNOWN`].
#[derive(Debug, Clone)]
pub struct Trusted {
    pub window: Window,
    pub grid: Grid,
    pub labels: Vec<u32>,
}

impl Trusted {
    /// No certain label.
    pub const UNKNOWN: u32 = u32::MAX - 2;

    /// The certain label of the cell containing `x`, if any.
    fn label_of(&self, x: [f64; 2]) -> Option<u32> {
        let w = &self.window;
        if !(x[1] >= w.v_min && x[1] < w.v_max && x[0].is_finite()) {
            return None;
        }
        let b = (x[0] - w.beta_min).rem_euclid(std::f64::consts::TAU);
        if b >= w.beta_max - w.beta_min {
            return None;
        }
        let h = crate::basins::cell_size(w, &self.grid);
        let i = ((b / h[0]) as usize).min(self.grid.n_beta - 1);
        let j = (((x[1] - w.v_min) / h[1]) as usize).min(self.grid.n_v - 1);
        let l = self.labels[j * self.grid.n_beta + i];
        (l != Self::UNKNOWN).then_some(l)
    }
}

/// The direct label of one point: the attractor (or [`SINK`] on divergence), None when
/// unsettled, and the periods integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct DirectLabel {
    pub label: Option<u32>,
    pub periods: u32,
}

/// One trajectory being labelled.
#[derive(Debug, Clone)]
struct Item {
    x: [f64; 2],
    periods: usize,
    capture: CaptureState,
    /// (label, consecutive periods) of the trusted cells visited.
    trusted: (u32, u32),
    /// The period count at which this round stops.
    stop: usize,
    done: Option<DirectLabel>,
}

/// What every chunk reads.
struct Context<'a> {
    rk: &'a Rk4,
    section: Section,
    attractors: &'a [BasinAttractor],
    s: &'a DirectSettings,
    trusted: Option<&'a Trusted>,
    finished: &'a AtomicUsize,
    progress: &'a (dyn Fn(usize) + Sync),
}

impl Context<'_> {
    /// Take the section point of the item's next period: true when it is labelled now.
    fn observe(&self, item: &mut Item, x: [f64; 2], diverged: bool) -> bool {
        item.periods += 1;
        item.x = x;
        let label = if diverged {
            Some(SINK)
        } else {
            item.capture
                .observe(x, self.attractors, &self.s.capture)
                .or_else(|| {
                    let t = self.trusted?.label_of(x);
                    match t {
                        Some(l) if l == item.trusted.0 => item.trusted.1 += 1,
                        Some(l) => item.trusted = (l, 1),
                        None => item.trusted = (Trusted::UNKNOWN, 0),
                    }
                    (item.trusted.1 >= self.s.trusted_confirm).then_some(item.trusted.0)
                })
        };
        if let Some(l) = label {
            item.done = Some(DirectLabel {
                label: Some(l),
                periods: item.periods as u32,
            });
            return true;
        }
        false
    }

    /// Integrate the unlabelled items of `chunk` until each is labelled or has `stop_at`
    /// periods, lanes refilled as trajectories finish.
    fn run_chunk(&self, chunk: &mut [Item]) -> Result<()> {
        for it in chunk.iter_mut() {
            it.stop = round_end(self.s, it.periods);
        }
        let mut queue = (0..chunk.len())
            .filter(|&k| chunk[k].done.is_none() && chunk[k].periods < chunk[k].stop)
            .collect::<Vec<_>>()
            .into_iter();
        let first: Vec<usize> = queue.by_ref().take(LANES).collect();
        if first.is_empty() {
            return Ok(());
        }
        let models = vec![self.rk.model; first.len()];
        let x0: Vec<[f64; 2]> = first.iter().map(|&k| chunk[k].x).collect();
        let mut e = Ensemble::new(
            &models,
            &x0,
            self.section,
            self.rk.steps_per_period,
            self.rk.tau0,
        )?;
        let mut lanes: Vec<Option<usize>> = first.into_iter().map(Some).collect();
        while lanes.iter().any(Option::is_some) {
            e.advance_period();
            let mut labelled = 0;
            for (i, lane) in lanes.iter_mut().enumerate() {
                let Some(k) = *lane else { continue };
                let done = self.observe(&mut chunk[k], e.state(i), e.status(i).is_err());
                labelled += usize::from(done);
                if done || chunk[k].periods >= chunk[k].stop {
                    *lane = queue.next();
                    if let Some(n) = *lane {
                        e.set_state(i, chunk[n].x);
                    } else {
                        e.set_state(i, [0.0, 0.0]);
                    }
                }
            }
            if labelled > 0 {
                let n = self.finished.fetch_add(labelled, Ordering::Relaxed) + labelled;
                (self.progress)(n);
            }
        }
        Ok(())
    }
}

/// The section `rk` steps through: the one whose period is `rk`'s (η first when both are).
pub fn section_of(rk: &Rk4) -> Section {
    let period = |s: Section| std::f64::consts::TAU / s.omega(&rk.model.params);
    if (period(Section::Eta) - rk.period).abs() <= 1e-12 * rk.period {
        Section::Eta
    } else {
        Section::EtaS
    }
}

/// The end of the round a trajectory at `periods` periods starts: the first of discover_after,
/// 4×, 16×, … beyond `periods`, at most max_periods.
fn round_end(s: &DirectSettings, periods: usize) -> usize {
    let max = s.capture.max_periods;
    let mut end = s.discover_after.max(1);
    while end <= periods && end < max {
        end *= 4;
    }
    end.min(max)
}

/// Label `points` by direct integration on the ensemble (see the module's header), appending
/// any attractor found on the way to `attractors`. `progress` is told the number of points
/// labelled so far.
#[allow(clippy::too_many_arguments)]
pub fn label_points(
    rk: &Rk4,
    section: Section,
    points: &[[f64; 2]],
    attractors: &mut Vec<BasinAttractor>,
    refine: &RefineSettings,
    s: &DirectSettings,
    trusted: Option<&Trusted>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<DirectLabel>> {
    let mut items: Vec<Item> = points
        .iter()
        .map(|&x| Item {
            x,
            periods: 0,
            capture: CaptureState::new(attractors.len()),
            trusted: (Trusted::UNKNOWN, 0),
            stop: 0,
            done: None,
        })
        .collect();
    let finished = AtomicUsize::new(0);
    let chunk = (items.len() / (4 * rayon::current_num_threads().max(1))).clamp(LANES, CHUNK);
    loop {
        {
            let ctx = Context {
                rk,
                section,
                attractors,
                s,
                trusted,
                finished: &finished,
                progress,
            };
            items
                .par_chunks_mut(chunk)
                .try_for_each(|chunk| ctx.run_chunk(chunk))?;
        }
        let pending: Vec<usize> = (0..items.len())
            .filter(|&k| items[k].done.is_none())
            .collect();
        if pending.is_empty() || items[pending[0]].periods >= s.capture.max_periods {
            break;
        }
        // a few uncaptured trajectories, spread over the pending ones, refined to their attractor
        let step = (pending.len() / DISCOVERY_SAMPLE).max(1);
        let probes: Vec<[f64; 2]> = pending
            .iter()
            .step_by(step)
            .take(DISCOVERY_SAMPLE)
            .map(|&k| items[k].x)
            .collect();
        let merged: Vec<usize> = attractors.iter().map(|a| a.candidates).collect();
        resolve_candidates(rk, &probes, attractors, refine)?;
        for (k, a) in attractors.iter_mut().enumerate() {
            a.candidates = merged.get(k).copied().unwrap_or(0);
        }
    }
    Ok(items
        .into_iter()
        .map(|it| {
            it.done.unwrap_or(DirectLabel {
                label: None,
                periods: it.periods as u32,
            })
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounds_grow_by_four_up_to_the_limit() {
        let s = DirectSettings::default();
        assert_eq!(round_end(&s, 0), 150);
        assert_eq!(round_end(&s, 1), 150);
        assert_eq!(round_end(&s, 150), 600);
        assert_eq!(round_end(&s, 600), 2400);
        assert_eq!(round_end(&s, 2400), 3000);
        assert_eq!(round_end(&s, 3000), 3000);
    }
}
