//! The IHB orbit on the phase portrait (keys `o`, `O`; the paper's Figure 2 "○ IHB, — RK4"
//! comparison): [`periodic::ihb_overlay`](crate::periodic::ihb_overlay) computed as an orbit
//! [`Job`] so that the UI never waits for Newton's iterations, and forgotten when the parameters
//! change (the orbit belongs to the old ones; the result of its job is then dropped). Drawn by
//! `panes/orbit.rs`.

use std::sync::mpsc::Sender;

use crate::analysis::Attractor;
use crate::model::Params;
use crate::periodic::{ihb_overlay, OrbitOverlay};
use crate::tui::job::{Event, Job, JobError, JobId, JobKind, Output};
use crate::tui::message::MessageLine;

/// The subharmonic orders `O` cycles through.
pub const ORBIT_ORDERS: [usize; 4] = [1, 2, 4, 8];

/// Most circles drawn for one orbit.
const MAX_CIRCLES: usize = 64;

/// Circles per drive period of the orbit (q·this samples for a period-q orbit, capped).
const CIRCLES_PER_PERIOD: usize = 12;

/// Harmonics of the orbit: 0 lets `ihb_overlay` take 12·q.
const AUTO_HARMONICS: usize = 0;

/// The subharmonic order to look for first: the period of the classified attractor, else 1.
pub fn order_for(attractor: Option<&Attractor>) -> usize {
    attractor.and_then(Attractor::period).unwrap_or(1).max(1)
}

/// The order after `q` in [`ORBIT_ORDERS`] (wrapping; an order outside the list goes to 1).
pub fn next_order(q: usize) -> usize {
    ORBIT_ORDERS
        .iter()
        .copied()
        .find(|&p| p > q)
        .filter(|_| ORBIT_ORDERS.contains(&q))
        .unwrap_or(ORBIT_ORDERS[0])
}

/// Samples (= circles) of a period-q orbit.
pub fn circle_count(q: usize) -> usize {
    (CIRCLES_PER_PERIOD * q.max(1)).min(MAX_CIRCLES)
}

/// The IHB overlay of the phase portrait.
#[derive(Debug, Default)]
pub enum OrbitState {
    #[default]
    Off,
    /// Period-q orbit being computed for `params`.
    Computing { q: usize, params: Params, job: Job },
    /// The converged period-q orbit of `params`, drawn as circles.
    Shown {
        q: usize,
        params: Params,
        overlay: Box<OrbitOverlay>,
    },
    /// No period-q orbit of `params`: why (the residual), shown until `o` or a change.
    Failed {
        q: usize,
        params: Params,
        message: String,
    },
}

impl OrbitState {
    /// The subharmonic order being computed or shown.
    pub fn order(&self) -> Option<usize> {
        match self {
            OrbitState::Off => None,
            OrbitState::Computing { q, .. }
            | OrbitState::Shown { q, .. }
            | OrbitState::Failed { q, .. } => Some(*q),
        }
    }

    /// The parameters the orbit belongs to.
    pub fn params(&self) -> Option<&Params> {
        match self {
            OrbitState::Off => None,
            OrbitState::Computing { params, .. }
            | OrbitState::Shown { params, .. }
            | OrbitState::Failed { params, .. } => Some(params),
        }
    }

    /// The orbit to draw, if one has converged.
    pub fn overlay(&self) -> Option<&OrbitOverlay> {
        match self {
            OrbitState::Shown { overlay, .. } => Some(overlay),
            _ => None,
        }
    }

    /// Why the last computation failed.
    pub fn failure(&self) -> Option<&str> {
        match self {
            OrbitState::Failed { message, .. } => Some(message),
            _ => None,
        }
    }

    /// The status-bar item: "○ IHB p2 stable |μ| 0.533", "○ IHB p2 computing…".
    pub fn status_item(&self) -> Option<String> {
        match self {
            OrbitState::Off => None,
            OrbitState::Computing { q, .. } => Some(format!("○ IHB p{q} computing…")),
            OrbitState::Shown { q, overlay, .. } => Some(format!(
                "○ IHB p{q} {} |μ| {:.3}",
                if overlay.stability.is_stable() {
                    "stable"
                } else {
                    "unstable"
                },
                overlay.floquet.spectral_radius()
            )),
            OrbitState::Failed { q, .. } => Some(format!("○ IHB p{q} failed")),
        }
    }
}

/// Where an orbit is looked for: the parameters, a state near it and the attractor seen there.
#[derive(Debug, Clone, Copy)]
pub struct OrbitSeed<'a> {
    pub params: Params,
    pub x0: [f64; 2],
    pub attractor: Option<&'a Attractor>,
}

impl OrbitState {
    /// `o`: hide the orbit (or stop computing it), else compute the one of the attractor's
    /// period.
    pub fn toggle(&mut self, seed: OrbitSeed, events: &Sender<Event>, msg: &mut MessageLine) {
        if matches!(self, OrbitState::Off) {
            self.start(order_for(seed.attractor), seed, events, msg);
        } else {
            *self = OrbitState::Off;
            msg.info("IHB orbit hidden");
        }
    }

    /// `O`: compute the orbit of the next subharmonic order.
    pub fn cycle(&mut self, seed: OrbitSeed, events: &Sender<Event>, msg: &mut MessageLine) {
        let q = next_order(self.order().unwrap_or_else(|| order_for(seed.attractor)));
        self.start(q, seed, events, msg);
    }

    /// Compute the period-q IHB orbit near the seed as a job (replacing any other).
    fn start(&mut self, q: usize, seed: OrbitSeed, events: &Sender<Event>, msg: &mut MessageLine) {
        let OrbitSeed { params, x0, .. } = seed;
        let spawned = Job::spawn(JobKind::Orbit, events, move |_| {
            ihb_overlay(&params, x0, q, AUTO_HARMONICS, circle_count(q))
                .map(|o| Output::Orbit(Box::new(o)))
                .map_err(|e| e.to_string())
        });
        match spawned {
            Ok(job) => {
                *self = OrbitState::Computing { q, params, job };
                msg.info(format!(
                    "computing the period-{q} orbit by incremental harmonic balance…"
                ));
            }
            Err(e) => {
                *self = OrbitState::Off;
                msg.error(format!("cannot start the IHB thread: {e}"));
            }
        }
    }

    /// Is job `id` the computation in progress?
    pub fn is_computing(&self, id: JobId) -> bool {
        matches!(self, OrbitState::Computing { job, .. } if job.id() == id)
    }

    /// Take in the end of orbit job `id`; false (nothing changes) for a job no longer wanted.
    pub fn finished(
        &mut self,
        id: JobId,
        result: Result<Output, JobError>,
        msg: &mut MessageLine,
    ) -> bool {
        if !self.is_computing(id) {
            return false;
        }
        let OrbitState::Computing { q, params, .. } = std::mem::take(self) else {
            return false;
        };
        let result = match result {
            Ok(Output::Orbit(overlay)) => Ok(overlay),
            Ok(_) => Err("the IHB thread stopped without a result".to_string()),
            Err(JobError::Failed(message)) => Err(message),
            Err(JobError::Panicked(m)) => Err(format!("the IHB computation panicked: {m}")),
        };
        match result {
            Ok(overlay) => {
                msg.info(format!(
                    "{} · ○ on the phase portrait (o hides, O next q)",
                    overlay.status()
                ));
                *self = OrbitState::Shown { q, params, overlay };
            }
            Err(message) => {
                msg.error(format!("IHB period-{q}: {message}"));
                *self = OrbitState::Failed { q, params, message };
            }
        }
        true
    }

    /// The parameters changed to `params`: an orbit of others is forgotten (a computation of
    /// them is cancelled and its result dropped).
    pub fn params_changed(&mut self, params: &Params) {
        if self.params().is_some_and(|p| p != params) {
            *self = OrbitState::Off;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orders_cycle_through_the_doubling_ladder() {
        assert_eq!(next_order(1), 2);
        assert_eq!(next_order(2), 4);
        assert_eq!(next_order(4), 8);
        assert_eq!(next_order(8), 1);
        assert_eq!(next_order(3), 1);
        assert_eq!(order_for(None), 1);
        assert_eq!(order_for(Some(&Attractor::Chaotic)), 1);
        let p4 = Attractor::Periodic {
            period: 4,
            rotation: 1.0,
        };
        assert_eq!(order_for(Some(&p4)), 4);
        assert_eq!(circle_count(2), 24);
        assert_eq!(circle_count(8), MAX_CIRCLES);
    }
}
