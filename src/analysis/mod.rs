//! Analyses of trajectories: section points, spectra, Lyapunov exponents, classification, and
//! the same analyses of controlled runs ([`controlled`], [`control_scan`]).

pub mod bench_sweep;
pub mod bifurcation;
pub mod classify;
pub mod control_scan;
pub mod controlled;
pub mod delay_lyapunov;
pub mod lyapunov;
pub mod observable;
pub mod poincare;
pub mod regime;
pub mod spectrum;
pub mod transient;

pub use classify::{classify, detect_period, Attractor};
pub use controlled::{
    controlled_lyapunov, controlled_lyapunov_spectrum, controlled_section_points,
    ControlledLyapunov, ControlledSpectrum, ControlledTwoTrajectory, TWO_TRAJECTORY_D0,
};
pub use lyapunov::{
    kaplan_yorke_flow, kaplan_yorke_map, largest_lyapunov_two_trajectory, lyapunov_spectrum,
    lyapunov_spectrum_dopri, Benettin, LyapunovEstimate, TangentFlow, TwoTrajectory,
};
pub use observable::{choose_observable, Observable};
pub use poincare::{poincare_points, poincare_points_dopri};
pub use spectrum::{power_spectrum, sample_stride, Spectrum};
