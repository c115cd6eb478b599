//! pendulab: the engine of a terminal laboratory for the non-linear dynamics and chaos control
//! of a physical pendulum whose support spins about a vertical axis and vibrates vertically.
//!
//! Module map (mirrors the paper's methods): [`model`] the equation of motion (docs/model.md §1),
//! [`integrate`] RK4 and the adaptive reference, [`analysis`] sections, spectra, Lyapunov
//! exponents and classification, [`preset`] bundled and user parameter sets, [`registry`] the
//! name, symbol and rule of every parameter, [`cli`] the command-line front end.

pub mod analysis;
pub mod analytic;
pub mod basins;
pub mod cli;
pub mod control;
pub mod error;
pub mod integrate;
pub mod model;
pub mod periodic;
pub mod plot;
pub mod preset;
pub mod registry;
pub mod tui;

pub use error::{Error, Result};
pub use model::{Model, Params};
