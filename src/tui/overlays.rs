//! State of the two analysis overlays, terminal-free like the rest of [`App`](super::app::App):
//!
//! - the IHB orbit on the phase portrait (key `o`; the paper's Figure 2 "○ IHB, — RK4"
//!   comparison): [`periodic::ihb_overlay`](crate::periodic::ihb_overlay) computed on a
//!   short-lived thread ([`OrbitJob`]) so that the UI never waits for Newton's iterations, and
//!   forgotten when the parameters change (the orbit belongs to the old ones);
//! - the analysis popup (key `a`): [`analytic::summary`](crate::analytic::summary) —
//!   relative equilibria by Lyapunov's direct method, the upright criterion −aρ² > 1 and the
//!   Melnikov threshold — recomputed once per parameter change while it is open.

use std::sync::mpsc::{self, Receiver, RecvTimeoutError, TryRecvError};
use std::time::{Duration, Instant};

use crate::analysis::Attractor;
use crate::analytic::{summary, upright_criterion, AnalysisSummary};
use crate::model::Params;
use crate::periodic::{ihb_overlay, OrbitOverlay};
use crate::tui::worker::panic_message;

/// Name of the orbit threads (the dashboard's panic hook leaves their panics to [`OrbitJob`],
/// which reports them in the status bar).
pub const ORBIT_THREAD_NAME: &str = "pendulab-ihb-orbit";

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

/// One harmonic-balance computation running on its own thread.
#[derive(Debug)]
pub struct OrbitJob {
    rx: Receiver<Result<OrbitOverlay, String>>,
    pub started: Instant,
}

impl OrbitJob {
    /// Start `ihb_overlay(params, x0, q, 12·q, circle_count(q))` on a new thread. A panic in it
    /// comes back as an error message, never through the UI thread.
    pub fn spawn(params: Params, x0: [f64; 2], q: usize) -> std::io::Result<Self> {
        let (tx, rx) = mpsc::channel();
        std::thread::Builder::new()
            .name(ORBIT_THREAD_NAME.into())
            .spawn(move || {
                let outcome = std::panic::catch_unwind(|| {
                    ihb_overlay(&params, x0, q, AUTO_HARMONICS, circle_count(q))
                        .map_err(|e| e.to_string())
                })
                .unwrap_or_else(|p| {
                    Err(format!(
                        "the IHB computation panicked: {}",
                        panic_message(&*p)
                    ))
                });
                // the UI may have dropped the job (new parameters, key pressed again)
                let _ = tx.send(outcome);
            })?;
        Ok(OrbitJob {
            rx,
            started: Instant::now(),
        })
    }

    /// The result if the thread has finished (never waits).
    pub fn poll(&self) -> Option<Result<OrbitOverlay, String>> {
        match self.rx.try_recv() {
            Ok(r) => Some(r),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => {
                Some(Err("the IHB thread stopped without a result".into()))
            }
        }
    }

    /// Wait up to `timeout` for the result (tests and scripted runs; the UI uses `poll`).
    pub fn wait(&self, timeout: Duration) -> Option<Result<OrbitOverlay, String>> {
        match self.rx.recv_timeout(timeout) {
            Ok(r) => Some(r),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => {
                Some(Err("the IHB thread stopped without a result".into()))
            }
        }
    }
}

/// The IHB overlay of the phase portrait.
#[derive(Debug, Default)]
pub enum OrbitState {
    #[default]
    Off,
    /// Period-q orbit being computed for `params`.
    Computing {
        q: usize,
        params: Params,
        job: OrbitJob,
    },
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

/// The analysis popup's content and the parameters it was computed for.
#[derive(Debug, Clone)]
pub struct AnalysisView {
    pub params: Params,
    /// The summary, or why it could not be computed.
    pub summary: Result<AnalysisSummary, String>,
    /// Which side of the upright condition −aρ² > 1 (paper (3.9)) the parameters are on.
    pub upright: String,
}

impl AnalysisView {
    /// Compute the summary of `params` (a few milliseconds: called once per parameter change).
    pub fn of(params: &Params) -> Self {
        AnalysisView {
            params: *params,
            summary: summary(params).map_err(|e| e.to_string()),
            upright: upright_criterion(params).verdict,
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
