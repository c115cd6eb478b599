//! What the dashboard and its integrator say to each other: [`Command`]s in, in the order sent,
//! and [`Snapshot`]s out — what changed since the previous snapshot plus the current scalars.

use crate::analysis::lyapunov::SpectrumEstimate;
use crate::analysis::{LyapunovEstimate, Observable, Spectrum};
use crate::control::{ControlSpec, Effort, SchemeKind};
use crate::error::Error;
use crate::model::Params;
use crate::preset::Preset;
use crate::tui::speed::Speed;

/// What the UI asks the worker to do; applied in the order sent.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// New model parameters (validated by the UI; checked again here). Keeps the state,
    /// restarts the accumulations after the settling transient.
    SetParams(Params),
    SetPaused(bool),
    /// Back to the preset's initial condition (current parameters kept).
    Reset,
    /// Start a new trajectory from this state (β, v) at the preset's τ0, parameters kept (the
    /// basins view's Enter: τ0 is the phase of the section the basin map is drawn on).
    ResetTo([f64; 2]),
    /// Forget the section points and the exponents now, keeping the state.
    Clear,
    /// A different system: parameters, initial condition and run settings of the preset.
    LoadPreset(Box<Preset>),
    SetSpeed(Speed),
    /// A different control (scheme `none` switches it off; validated by the UI, checked again
    /// here). Keeps the state, restarts the accumulations after the settling transient.
    SetControl(Box<ControlSpec>),
    /// Stop the thread.
    Quit,
    /// Many trajectories on (the current state becomes the first one) or off (back to the
    /// single trajectory, where it was left).
    SetMulti(bool),
    /// Add a trajectory from this state (β, v) at the current τ (many-trajectories mode on).
    MultiAdd([f64; 2]),
    /// Forget every trajectory of the many-trajectories mode (the mode stays on, empty).
    MultiClear,
}

/// The latest spectrum and which signal it was taken of.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectrumSnapshot {
    pub observable: Observable,
    pub spectrum: Spectrum,
}

/// The control as the worker runs it.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlStatus {
    pub scheme: SchemeKind,
    /// On at the current τ (a scheme with a later `start` is armed but off).
    pub on: bool,
    /// RMS and max |u| over the last periods with the control on.
    pub effort: Effort,
    /// The adapted parameter μ (adaptive control).
    pub mu: Option<f64>,
    /// −c + ⟨∂u/∂v⟩, the line λ1 + λ2 follows (Benettin with the law's Jacobian only).
    pub mean_divergence: Option<f64>,
    /// The averaged-period count of this epoch at which the control came on (0 when it came
    /// on before the accumulation started); None when it was on before this epoch or is off.
    pub on_at_period: Option<u64>,
    /// τ at which the control came on.
    pub on_at_tau: Option<f64>,
    /// All k exponents of the delay system with their error bars (delayed feedback, once its
    /// spectrum is being accumulated).
    pub spectrum: Option<SpectrumEstimate>,
}

/// What changed since the previous snapshot (plus the current scalars).
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Incremented by reset and preset loads: a new trajectory (the UI clears its trajectory
    /// buffers).
    pub run: u64,
    /// Incremented whenever the accumulations restart (parameter change, clear, reset, load).
    pub epoch: u64,
    /// Commands applied so far.
    pub commands_applied: u64,
    /// The parameters the worker integrates with.
    pub params: Params,
    pub tau: f64,
    pub state: [f64; 2],
    /// Section periods integrated since the worker started.
    pub periods_total: u64,
    /// RK4 steps integrated since the worker started.
    pub steps_total: u64,
    /// Periods of transient left before the accumulations restart.
    pub settling: usize,
    pub paused: bool,
    /// Time between two trajectory samples.
    pub sample_dt: f64,
    /// New trajectory samples (τ, β unwrapped, v), oldest first.
    pub samples: Vec<[f64; 3]>,
    /// New section points (β unwrapped, v) of the current epoch.
    pub section: Vec<[f64; 2]>,
    /// New running exponents: (periods averaged in this epoch, [λ1, λ2]).
    pub lyapunov: Vec<(u64, [f64; 2])>,
    /// The current estimate with its error bars (None before the first accumulated period).
    pub estimate: Option<LyapunovEstimate>,
    /// A fresh spectrum, if one was computed since the previous snapshot.
    pub spectrum: Option<SpectrumSnapshot>,
    /// Set once the trajectory diverged; the worker stops integrating until a parameter change,
    /// reset or preset load.
    pub divergence: Option<Error>,
    /// A command the worker refused (with the reason).
    pub rejected: Option<String>,
    /// The control law in use (None without control).
    pub control: Option<ControlStatus>,
    /// The many-trajectories mode (None while it is off).
    pub multi: Option<MultiSnapshot>,
}

/// What changed in the many-trajectories mode since the previous snapshot.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiSnapshot {
    /// Incremented when the trajectories restart (parameter change, clear, mode switched on):
    /// the UI forgets its buffers.
    pub epoch: u64,
    /// τ of the trajectories (they all share one step grid).
    pub tau: f64,
    pub lanes: Vec<LaneSnapshot>,
}

/// One trajectory of the many-trajectories mode.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneSnapshot {
    /// Its slot (0 to 7): its colour and marker.
    pub id: usize,
    /// Where and when it started.
    pub start: [f64; 2],
    pub start_tau: f64,
    /// Current state (β unwrapped, v).
    pub state: [f64; 2],
    /// Periods of transient left before its section points and λ1 accumulate.
    pub settling: usize,
    /// New trajectory samples (τ, β unwrapped, v), oldest first.
    pub samples: Vec<[f64; 3]>,
    /// New section points (β unwrapped, v).
    pub section: Vec<[f64; 2]>,
    /// λ1 by two nearby trajectories (λ2 NaN), once periods have been averaged.
    pub lambda1: Option<LyapunovEstimate>,
    /// Set once it diverged (it then stays where it stopped).
    pub divergence: Option<String>,
}
