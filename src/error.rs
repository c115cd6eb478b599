//! One error type for the engine: every message names the field or the cause.

use std::fmt;

/// Everything that can go wrong in pendulab, with a message a user can act on.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A parameter broke its rule: `field`, the rule, and the value given.
    InvalidParameter {
        field: String,
        rule: String,
        value: f64,
    },
    /// The trajectory left the finite world (non-finite state or |v| beyond the bound).
    Divergence { tau: f64, beta: f64, v: f64 },
    /// A preset file or `--set` value could not be read.
    Preset(String),
    /// Any other input the user gave that cannot be used (ranges, counts, names).
    Input(String),
    /// An iterative method did not converge; the message says how far it got.
    NoConvergence(String),
    /// Input/output failure (files).
    Io(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter { field, rule, value } => {
                write!(f, "{field} must be {rule}, got {value}")
            }
            Error::Divergence { tau, beta, v } => write!(
                f,
                "the trajectory diverged at tau = {tau:.6} (beta = {beta:.6e}, v = {v:.6e}): \
                 the state is non-finite or |v| > 1e6; reduce gamma/rho or increase steps per period"
            ),
            Error::Preset(m) | Error::Input(m) | Error::NoConvergence(m) | Error::Io(m) => {
                f.write_str(m)
            }
        }
    }
}

impl std::error::Error for Error {}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Error::Io(e.to_string())
    }
}

/// Result alias used across the crate.
pub type Result<T> = std::result::Result<T, Error>;
