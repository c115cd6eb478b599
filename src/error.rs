//! One error type for the engine: every message names the field or the cause, and the
//! underlying error (file system, JSON encoder, thread pool) stays attached as its source.

use std::fmt;
use std::sync::Arc;

/// Everything that can go wrong in pendulab, with a message a user can act on.
///
/// `Clone` and `PartialEq` because the dashboard keeps the error that stopped a run in its
/// state and compares it with the next one; the sources are shared ([`Source`]) for that.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A parameter broke its rule: `field`, the rule, and the value given.
    #[error("{field} must be {rule}, got {value}")]
    InvalidParameter {
        field: String,
        rule: String,
        value: f64,
    },
    /// The trajectory left the finite world (non-finite state or |v| beyond the bound).
    #[error(
        "the trajectory diverged at tau = {tau:.6} (beta = {beta:.6e}, v = {v:.6e}): \
         the state is non-finite or |v| > 1e6; reduce gamma/rho or increase steps per period"
    )]
    Divergence { tau: f64, beta: f64, v: f64 },
    /// A preset file or `--set` value could not be read.
    #[error("{0}")]
    Preset(String),
    /// Any other input the user gave that cannot be used (ranges, counts, names).
    #[error("{0}")]
    Input(String),
    /// An iterative method did not converge; the message says how far it got.
    #[error("{0}")]
    NoConvergence(String),
    /// A command line that parses but whose options do not go together (found after clap).
    #[error("{0}")]
    Usage(String),
    /// Input/output failed while doing `context` (creating a file, reading the terminal, …).
    #[error("{context}: {source}")]
    Io {
        context: String,
        #[source]
        source: Source<std::io::Error>,
    },
    /// A value could not be encoded as JSON.
    #[error("{context}: {source}")]
    Json {
        context: String,
        #[source]
        source: Source<serde_json::Error>,
    },
    /// A rayon thread pool could not be built.
    #[error("{context}: {source}")]
    ThreadPool {
        context: String,
        #[source]
        source: Source<rayon::ThreadPoolBuildError>,
    },
    /// Drawing a figure failed (plotters' errors are generic over the backend: their text is
    /// kept).
    #[error("{context}: {cause}")]
    Draw { context: String, cause: String },
    /// A background job failed; `cause` is what it reported (its source error as text).
    #[error("{context}: {cause}")]
    Job { context: String, cause: String },
    /// A background thread panicked; `message` is the panic's text and location.
    #[error("the {thread} thread panicked: {message}")]
    Panicked {
        thread: &'static str,
        message: String,
    },
}

impl Error {
    /// Input/output failure `source` while doing `context` ("cannot create out.csv").
    pub fn io(context: impl Into<String>, source: std::io::Error) -> Self {
        Error::Io {
            context: context.into(),
            source: source.into(),
        }
    }

    /// JSON encoding failure `source` while doing `context`.
    pub fn json(context: impl Into<String>, source: serde_json::Error) -> Self {
        Error::Json {
            context: context.into(),
            source: source.into(),
        }
    }

    /// A thread pool for `context` could not be built.
    pub fn thread_pool(context: impl Into<String>, source: rayon::ThreadPoolBuildError) -> Self {
        Error::ThreadPool {
            context: context.into(),
            source: source.into(),
        }
    }

    /// A drawing failure `cause` while doing `context` ("cannot draw chart.png").
    pub fn draw(context: impl Into<String>, cause: impl std::fmt::Display) -> Self {
        Error::Draw {
            context: context.into(),
            cause: cause.to_string(),
        }
    }

    /// The process exit status for this error: 2 for a usage error (as clap gives for the
    /// command lines it rejects), 1 for everything else (bad input, a failed run).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Usage(_) => 2,
            _ => 1,
        }
    }
}

/// The underlying error of a variant, shared so that [`Error`] stays `Clone`; two are equal
/// when their messages are. Derefs to the error itself.
#[derive(Debug)]
pub struct Source<E>(Arc<E>);

impl<E> Clone for Source<E> {
    fn clone(&self) -> Self {
        Source(Arc::clone(&self.0))
    }
}

impl<E> std::ops::Deref for Source<E> {
    type Target = E;
    fn deref(&self) -> &E {
        &self.0
    }
}

impl<E: fmt::Display> fmt::Display for Source<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl<E: std::error::Error> std::error::Error for Source<E> {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}

impl<E: fmt::Display> PartialEq for Source<E> {
    fn eq(&self, other: &Self) -> bool {
        self.0.to_string() == other.0.to_string()
    }
}

impl<E> From<E> for Source<E> {
    fn from(e: E) -> Self {
        Source(Arc::new(e))
    }
}

/// Result alias used across the crate.
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn usage_errors_exit_2_and_every_other_error_1() {
        assert_eq!(Error::Usage("--png needs --chart".into()).exit_code(), 2);
        let others = [
            Error::Input("x".into()),
            Error::Preset("x".into()),
            Error::NoConvergence("x".into()),
            Error::InvalidParameter {
                field: "gamma".into(),
                rule: ">= 0".into(),
                value: -1.0,
            },
            Error::Divergence {
                tau: 1.0,
                beta: 0.0,
                v: 1e7,
            },
            Error::io("cannot create out.csv", std::io::ErrorKind::NotFound.into()),
            Error::draw("cannot draw a.png", "backend error"),
            Error::Panicked {
                thread: "integrator",
                message: "boom".into(),
            },
        ];
        for e in others {
            assert_eq!(e.exit_code(), 1, "{e}");
        }
    }

    #[test]
    fn an_io_error_says_what_was_done_and_keeps_its_source() {
        let e = Error::io(
            "cannot create out.csv",
            std::io::Error::new(std::io::ErrorKind::PermissionDenied, "permission denied"),
        );
        assert_eq!(e.to_string(), "cannot create out.csv: permission denied");
        let source = std::error::Error::source(&e).expect("the io error is the source");
        assert_eq!(source.to_string(), "permission denied");
        assert_eq!(e.clone(), e);
        assert_ne!(
            e,
            Error::io(
                "cannot create other.csv",
                std::io::ErrorKind::PermissionDenied.into()
            )
        );
    }

    #[test]
    fn a_panic_names_its_thread() {
        let e = Error::Panicked {
            thread: "integrator",
            message: "panicked at src/x.rs:1:1: boom".into(),
        };
        assert_eq!(
            e.to_string(),
            "the integrator thread panicked: panicked at src/x.rs:1:1: boom"
        );
    }
}
