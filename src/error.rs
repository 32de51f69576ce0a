//! The one error type of the crate.

use std::fmt;

/// Everything that can go wrong in weirsph, with enough context to act on.
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// A scene (TOML) field is missing, unknown or has an invalid value.
    Scene {
        /// Dotted path of the offending field (e.g. `resolution.h_over_dx`).
        field: String,
        /// Why it was rejected.
        reason: String,
    },
    /// A run-time input (inflow, time, thread count, …) was rejected; nothing changed.
    Input(String),
    /// The solver detected a failure (non-finite state, density out of bounds,
    /// a particle through a wall or out of the domain) and stopped.
    Unstable {
        /// Simulated time (s) at which the failure was detected.
        t: f64,
        /// What failed.
        cause: String,
    },
    /// A saved state could not be restored.
    State(String),
    /// A file could not be read or written.
    Io(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Scene { field, reason } => write!(f, "scene field `{field}`: {reason}"),
            Error::Input(m) => write!(f, "invalid input: {m}"),
            Error::Unstable { t, cause } => {
                write!(f, "simulation stopped at t = {t:.6} s: {cause}")
            }
            Error::State(m) => write!(f, "invalid state: {m}"),
            Error::Io(m) => write!(f, "i/o error: {m}"),
        }
    }
}

impl std::error::Error for Error {}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Error::Io(e.to_string())
    }
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// Builds a scene error.
pub(crate) fn scene_err(field: &str, reason: impl Into<String>) -> Error {
    Error::Scene {
        field: field.to_string(),
        reason: reason.into(),
    }
}
