//! The live run as the dashboard knows it: the [`Traces`] of the worker's snapshots, the
//! current scalars (τ, state, totals, the transient left, the control as the worker runs it),
//! the run state, the speed asked for and the rates the event loop measured.

use crate::error::Error;
use crate::tui::job::Slot;
use crate::tui::message::MessageLine;
use crate::tui::protocol::{ControlStatus, Snapshot};
use crate::tui::speed::{Speed, DEFAULT_SPEED};
use crate::tui::traces::Traces;

/// The integrator as the UI sees it.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    Running,
    Paused,
    /// The trajectory diverged; the worker waits for a change.
    Diverged(Error),
    /// The integrator thread panicked (its message); nothing runs any more.
    Panicked(String),
}

/// Integrator throughput measured by the event loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rates {
    pub periods_per_second: f64,
    pub steps_per_second: f64,
}

/// The live run.
#[derive(Debug)]
pub struct Live {
    traces: Traces,
    tau: f64,
    state: [f64; 2],
    periods_total: u64,
    steps_total: u64,
    settling: usize,
    control_status: Option<ControlStatus>,
    run_state: RunState,
    paused: bool,
    speed: Speed,
    /// Measured by the event loop; None in tests (rendered as "–").
    rates: Option<Rates>,
    fps: Option<f64>,
    /// The queue places of the snapshots taken in since the last frame: given back when the
    /// frame is drawn, so the integrator runs at most a few snapshots ahead of the screen.
    undrawn: Vec<Slot>,
}

impl Default for Live {
    fn default() -> Self {
        Live {
            traces: Traces::default(),
            tau: 0.0,
            state: [f64::NAN; 2],
            periods_total: 0,
            steps_total: 0,
            settling: 0,
            control_status: None,
            run_state: RunState::Running,
            paused: false,
            speed: DEFAULT_SPEED,
            rates: None,
            fps: None,
            undrawn: Vec::new(),
        }
    }
}

impl Live {
    pub fn traces(&self) -> &Traces {
        &self.traces
    }

    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// The current state (β unwrapped, v); NaN before the first snapshot.
    pub fn state(&self) -> [f64; 2] {
        self.state
    }

    /// Section periods integrated since the worker started.
    pub fn periods_total(&self) -> u64 {
        self.periods_total
    }

    /// RK4 steps integrated since the worker started.
    pub fn steps_total(&self) -> u64 {
        self.steps_total
    }

    /// Periods of transient left before the accumulations restart.
    pub fn settling(&self) -> usize {
        self.settling
    }

    /// The control as the worker last reported it.
    pub fn control_status(&self) -> Option<&ControlStatus> {
        self.control_status.as_ref()
    }

    pub fn run_state(&self) -> &RunState {
        &self.run_state
    }

    pub fn paused(&self) -> bool {
        self.paused
    }

    pub fn speed(&self) -> Speed {
        self.speed
    }

    pub fn rates(&self) -> Option<Rates> {
        self.rates
    }

    pub fn fps(&self) -> Option<f64> {
        self.fps
    }

    /// The state is known and the trajectory has not diverged.
    pub fn has_live_state(&self) -> bool {
        self.state.iter().all(|x| x.is_finite()) && !matches!(self.run_state, RunState::Diverged(_))
    }

    /// Take in one snapshot from the worker (its refusals and a divergence are reported in
    /// `msg`).
    pub fn apply(&mut self, s: Snapshot, msg: &mut MessageLine) {
        self.traces.apply(&s);
        if let Some(r) = s.rejected {
            msg.error(r);
        }
        self.control_status = s.control;
        self.tau = s.tau;
        self.state = s.state;
        self.periods_total = s.periods_total;
        self.steps_total = s.steps_total;
        self.settling = s.settling;
        match (s.divergence, &self.run_state) {
            (_, RunState::Panicked(_)) => {}
            (Some(e), RunState::Diverged(old)) if *old == e => {}
            (Some(e), _) => {
                msg.error(format!("{e}"));
                self.run_state = RunState::Diverged(e);
            }
            (None, _) => {
                self.run_state = if s.paused {
                    RunState::Paused
                } else {
                    RunState::Running
                }
            }
        }
    }

    /// Keep the queue place of a snapshot taken in until it is on screen.
    pub fn hold(&mut self, slot: Slot) {
        self.undrawn.push(slot);
    }

    /// A frame was drawn: the snapshots on it free their queue places.
    pub fn drawn(&mut self) {
        self.undrawn.clear();
    }

    /// Space: pause or resume (a stopped run stays stopped); the new paused flag.
    pub fn toggle_pause(&mut self) -> bool {
        self.paused = !self.paused;
        if !matches!(
            self.run_state,
            RunState::Diverged(_) | RunState::Panicked(_)
        ) {
            self.run_state = if self.paused {
                RunState::Paused
            } else {
                RunState::Running
            };
        }
        self.paused
    }

    pub fn set_speed(&mut self, speed: Speed) {
        self.speed = speed;
    }

    /// The worker thread died with this panic message.
    pub fn panicked(&mut self, message: String) {
        self.run_state = RunState::Panicked(message);
    }

    /// A freshly loaded preset: its control starts unreported.
    pub fn forget_control_status(&mut self) {
        self.control_status = None;
    }

    /// Record throughput and frame rate measured by the event loop.
    pub fn set_measurements(&mut self, rates: Option<Rates>, fps: Option<f64>) {
        self.rates = rates;
        self.fps = fps;
    }
}
