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
        cause: Instability,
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

/// Why the solver stopped a run ([`Error::Unstable`]). Its text (Display)
/// is the message users see; match on the variant, not on the text.
#[derive(Clone, Debug, PartialEq)]
pub enum Instability {
    /// A fluid particle's density deviates from ρ0 by more than the scene's
    /// bound (`scheme.max_density_deviation`).
    DensityBound {
        /// |ρ − ρ0|/ρ0 of the particle.
        deviation: f64,
        /// The bound it exceeds.
        bound: f64,
        /// Where (x, z) (m).
        at: [f64; 2],
    },
    /// A fluid particle went into a wall, deeper than a bevelled face's
    /// staircase.
    WallPenetration {
        /// Where (x, z) (m).
        at: [f64; 2],
    },
    /// A fluid particle left the computational box.
    LeftDomain {
        /// Where (x, z) (m).
        at: [f64; 2],
    },
    /// A position, velocity or density became NaN or infinite (a blow-up).
    NonFiniteState {
        /// The particle's `id`, if a fluid particle (`None`: an outflow
        /// buffer particle).
        particle: Option<u64>,
    },
    /// The time step came out non-finite or not positive (a blow-up).
    TimeStep {
        /// The step (s).
        dt: f64,
    },
    /// An output became NaN or infinite.
    NonFiniteOutput {
        /// The output's name.
        name: String,
        /// Its value.
        value: f64,
    },
    /// Particles clustered beyond the neighbour lists' capacity.
    Clustered {
        /// Where (x, z) (m).
        at: [f64; 2],
        /// The capacity (neighbours per particle).
        max_neighbours: usize,
    },
}

impl fmt::Display for Instability {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Instability::DensityBound {
                deviation,
                bound,
                at: [x, z],
            } => write!(
                f,
                "density deviation {:.1} % at ({x:.4}, {z:.4}) exceeds the bound {:.1} %",
                100.0 * deviation,
                100.0 * bound
            ),
            Instability::WallPenetration { at: [x, z] } => {
                write!(f, "a fluid particle penetrated a wall at ({x:.4}, {z:.4})")
            }
            Instability::LeftDomain { at: [x, z] } => {
                write!(f, "a fluid particle left the domain at ({x:.4}, {z:.4})")
            }
            Instability::NonFiniteState { particle: Some(id) } => {
                write!(f, "non-finite state of particle {id}")
            }
            Instability::NonFiniteState { particle: None } => {
                write!(f, "non-finite outflow particle")
            }
            Instability::TimeStep { dt } => write!(f, "time step is {dt}"),
            Instability::NonFiniteOutput { name, value } => {
                write!(f, "output `{name}` is {value}")
            }
            Instability::Clustered {
                at: [x, z],
                max_neighbours,
            } => write!(
                f,
                "particles clustered at ({x:.4}, {z:.4}): more than {max_neighbours} neighbours"
            ),
        }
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
