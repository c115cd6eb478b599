//! One error type for the engine: every message names the field or the cause, and the
//! underlying error (file system, JSON encoder, thread pool) stays attached as its source.
//! A message is one line: control characters inside a value (a `--set` value or a path with a
//! newline in it) are written escaped, and numbers a user gave are shown by [`fmt_num`].

use std::fmt;
use std::sync::Arc;

/// Everything that can go wrong in pendulab, with a message a user can act on. `Display`
/// gives the one-line message; `thiserror` derives only `source()`.
///
/// `Clone` and `PartialEq` because the dashboard keeps the error that stopped a run in its
/// state and compares it with the next one; the sources are shared ([`Source`]) for that.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A parameter broke its rule: `field`, the rule, and the value given.
    InvalidParameter {
        field: String,
        rule: String,
        value: f64,
    },
    /// The trajectory left the range where RK4 is accurate (non-finite state, |v| or |β| beyond
    /// their bounds). `steps_needed`: when the speed |v| outran the step (|v| h beyond
    /// `integrate::MAX_SPEED_STEP`), the steps per period that would resolve it.
    Divergence {
        tau: f64,
        beta: f64,
        v: f64,
        steps_needed: Option<f64>,
    },
    /// A preset file or `--set` value could not be read.
    Preset(String),
    /// Any other input the user gave that cannot be used (ranges, counts, names).
    Input(String),
    /// An iterative method did not converge; the message says how far it got.
    NoConvergence(String),
    /// A command line that parses but whose options do not go together (found after clap).
    Usage(String),
    /// Input/output failed while doing `context` (creating a file, reading the terminal, …).
    Io {
        context: String,
        #[source]
        source: Source<std::io::Error>,
    },
    /// A value could not be encoded as JSON.
    Json {
        context: String,
        #[source]
        source: Source<serde_json::Error>,
    },
    /// A rayon thread pool could not be built.
    ThreadPool {
        context: String,
        #[source]
        source: Source<rayon::ThreadPoolBuildError>,
    },
    /// Drawing a figure failed (plotters' errors are generic over the backend: their text is
    /// kept).
    Draw { context: String, cause: String },
    /// A background job failed; `cause` is what it reported (its source error as text).
    Job { context: String, cause: String },
    /// A background thread panicked; `message` is the panic's text and location.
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

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use fmt::Write as _;
        let w = &mut OneLine(f);
        match self {
            Error::InvalidParameter { field, rule, value } => {
                write!(w, "{field} must be {rule}, got {}", fmt_num(*value))
            }
            Error::Divergence {
                tau,
                beta,
                v,
                steps_needed: Some(n),
            } => write!(
                w,
                "the trajectory left the range where RK4 is accurate at tau = {} (beta = {}, \
                 v = {}): the speed |v| outruns the step (steps_per_period ≥ {} would resolve \
                 this speed, more if it still grows); raise steps_per_period, or lower what \
                 drives the rotation (gamma, rho, a control torque)",
                fmt_num(*tau),
                fmt_num(*beta),
                fmt_num(*v),
                fmt_num(n.ceil())
            ),
            Error::Divergence { tau, beta, v, .. } => write!(
                w,
                "the trajectory diverged at tau = {} (beta = {}, v = {}): the state is \
                 non-finite, |v| > 1e6 or |beta| > 8.6e9 (beyond the range where RK4 is \
                 accurate); lower the drive (gamma, rho) or a control torque, or raise \
                 steps_per_period",
                fmt_num(*tau),
                fmt_num(*beta),
                fmt_num(*v)
            ),
            Error::Preset(m) | Error::Input(m) | Error::NoConvergence(m) | Error::Usage(m) => {
                w.write_str(m)
            }
            Error::Io { context, source } => write!(w, "{context}: {source}"),
            Error::Json { context, source } => write!(w, "{context}: {source}"),
            Error::ThreadPool { context, source } => write!(w, "{context}: {source}"),
            Error::Draw { context, cause } | Error::Job { context, cause } => {
                write!(w, "{context}: {cause}")
            }
            Error::Panicked { thread, message } => {
                write!(w, "the {thread} thread panicked: {message}")
            }
        }
    }
}

/// A writer that keeps a message on one line: a control character (newline, tab, …) is
/// written as its escape (`\n`, `\t`, `\u{1b}`).
struct OneLine<'a, 'b>(&'a mut fmt::Formatter<'b>);

impl fmt::Write for OneLine<'_, '_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        for part in s.split_inclusive(char::is_control) {
            match part.chars().last() {
                Some(c) if c.is_control() => {
                    self.0.write_str(&part[..part.len() - c.len_utf8()])?;
                    write!(self.0, "{}", c.escape_default())?;
                }
                _ => self.0.write_str(part)?,
            }
        }
        Ok(())
    }
}

/// A number for a message: six significant digits at most, in scientific notation when
/// |x| >= 1e6 or |x| < 1e-4 (so 1e300 is not three hundred digits); -1, 0.1, 2.05 print as
/// they are written.
pub fn fmt_num(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    // round to six significant digits, then print that value's shortest form
    let rounded: f64 = format!("{x:.5e}").parse().unwrap_or(x);
    if (1e-4..1e6).contains(&rounded.abs()) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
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
                steps_needed: None,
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
    fn a_message_is_one_line_whatever_its_values_hold() {
        let errors = [
            Error::Input("--set gamma=1\n2: '1\n2' is not a number".into()),
            Error::Preset("cannot read preset a\r\nb.toml: not found".into()),
            Error::io(
                "cannot create dir\nout.csv",
                std::io::ErrorKind::NotFound.into(),
            ),
            Error::InvalidParameter {
                field: "ga\nmma".into(),
                rule: ">= 0".into(),
                value: -1.0,
            },
            Error::Panicked {
                thread: "integrator",
                message: "line one\nline two\ttab \u{1b}[31m".into(),
            },
        ];
        for e in errors {
            let text = e.to_string();
            assert!(!text.chars().any(char::is_control), "{text:?}");
        }
        assert_eq!(
            Error::Input("--set gamma=1\n2: '1\n2' is not a number".into()).to_string(),
            "--set gamma=1\\n2: '1\\n2' is not a number"
        );
        assert_eq!(
            Error::Input("a\tb\u{1b}c é".into()).to_string(),
            "a\\tb\\u{1b}c é"
        );
    }

    #[test]
    fn numbers_in_messages_have_a_few_digits() {
        for (x, text) in [
            (-1.0, "-1"),
            (0.0, "0"),
            (1.5, "1.5"),
            (-0.1, "-0.1"),
            (2.05, "2.05"),
            (0.1 + 0.2, "0.3"),
            (123456.0, "123456"),
            (999999.4, "999999"),
            (999999.7, "1e6"),
            (1e6, "1e6"),
            (1e300, "1e300"),
            (-1e-300, "-1e-300"),
            (1.234567e-7, "1.23457e-7"),
            (1e-4, "0.0001"),
            (9.99e-5, "9.99e-5"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(fmt_num(x), text, "{x:e}");
        }
        let e = Error::InvalidParameter {
            field: "gamma".into(),
            rule: ">= 0".into(),
            value: -1e-300,
        };
        assert_eq!(e.to_string(), "gamma must be >= 0, got -1e-300");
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
