//! How a run of the matrix is judged: its metrics, the tolerances, and
//! the outcome (stable and accurate, inaccurate and how, failed and why,
//! rejected, or a bug).

use super::*;

/// Accuracy metrics of a run (NaN where they do not apply or were not reached).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Metrics {
    /// [E_pot(end) − E_pot(0)] / E_pot(0), as `runner` computes `e_pot_drift`
    /// (at the stop for a failed run).
    pub e_pot_drift: f64,
    /// max over the samples of max |ρ − ρ0|/ρ0 over the fluid (for a failed
    /// run the samples before the stop; the stop's own deviation is in its cause).
    pub max_density_variation: f64,
    /// max |ρ − ρ0|/ρ0 of the initial state (the static compression ρ0 g H / (γ B)).
    pub initial_density_variation: f64,
    /// Tank: RMS over the fluid of |p(ρ) − ρ0 g (H − z)| / (ρ0 g H), mean
    /// over the samples of the second half of the run: the deviation from
    /// the hydrostatic rest state.
    pub pressure_noise: f64,
    /// Weir: relative error of the mean far-field level over the window against 0.52 m.
    pub level_error: f64,
    /// Weir: relative error of the discharge coefficient from the window's
    /// mean head and weir discharge against (12).
    pub cd_error: f64,
}

impl Default for Metrics {
    fn default() -> Self {
        Metrics {
            e_pot_drift: f64::NAN,
            max_density_variation: f64::NAN,
            initial_density_variation: f64::NAN,
            pressure_noise: f64::NAN,
            level_error: f64::NAN,
            cd_error: f64::NAN,
        }
    }
}

/// The class of a solver stop ([`Error::Unstable`]'s [`Instability`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum FailureClass {
    /// The density deviation exceeded the bound.
    DensityBound,
    /// A fluid particle penetrated a wall.
    WallPenetration,
    /// A fluid particle left the domain.
    LeftDomain,
    /// A non-finite state, time step or output (a blow-up).
    NonFinite,
    /// Particles clustered beyond the neighbour lists.
    Clustered,
}

impl FailureClass {
    /// The class of a solver stop.
    pub fn of(cause: &Instability) -> FailureClass {
        match cause {
            Instability::DensityBound { .. } => FailureClass::DensityBound,
            Instability::WallPenetration { .. } => FailureClass::WallPenetration,
            Instability::LeftDomain { .. } => FailureClass::LeftDomain,
            Instability::NonFiniteState { .. }
            | Instability::TimeStep { .. }
            | Instability::NonFiniteOutput { .. } => FailureClass::NonFinite,
            Instability::Clustered { .. } => FailureClass::Clustered,
        }
    }

    /// Short name used in the reports.
    pub fn name(self) -> &'static str {
        match self {
            FailureClass::DensityBound => "density bound",
            FailureClass::WallPenetration => "wall penetration",
            FailureClass::LeftDomain => "left domain",
            FailureClass::NonFinite => "non-finite (blow-up)",
            FailureClass::Clustered => "clustered",
        }
    }
}

/// How a stable run is inaccurate (the first failed tolerance, in this order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Inaccuracy {
    /// The still column is already compressed by more than the density
    /// tolerance (c0 too small for the depth).
    Compressible,
    /// Density variation beyond the tolerance during the run.
    PressureNoise,
    /// E_pot drift > +tolerance: the column lifts.
    Swelling,
    /// E_pot drift < −tolerance: the column sinks.
    Sinking,
    /// Weir: discharge-coefficient error beyond the tolerance.
    Discharge,
    /// Weir: far-field level error beyond the tolerance.
    Level,
}

impl Inaccuracy {
    /// Short name used in the reports.
    pub fn name(self) -> &'static str {
        match self {
            Inaccuracy::Compressible => "compressible",
            Inaccuracy::PressureNoise => "pressure noise",
            Inaccuracy::Swelling => "swelling",
            Inaccuracy::Sinking => "sinking",
            Inaccuracy::Discharge => "discharge",
            Inaccuracy::Level => "level",
        }
    }
}

/// The outcome of one run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub enum Outcome {
    /// Reached the end time within every tolerance.
    Accurate,
    /// Reached the end time outside a tolerance.
    Inaccurate(Inaccuracy),
    /// Stopped by the solver's own error.
    Failed(FailureClass),
    /// Rejected with a scene error before the first step.
    Rejected,
    /// A panic, an unexpected error, or non-finite outputs after a stop.
    Bug(String),
}

impl Outcome {
    /// The outcome's group: accurate, inaccurate, failed, rejected or bug.
    pub fn group(&self) -> &'static str {
        match self {
            Outcome::Accurate => "accurate",
            Outcome::Inaccurate(_) => "inaccurate",
            Outcome::Failed(_) => "failed",
            Outcome::Rejected => "rejected",
            Outcome::Bug(_) => "bug",
        }
    }

    /// The label of the reports, e.g. "stable, inaccurate: swelling".
    pub fn label(&self) -> String {
        match self {
            Outcome::Accurate => "stable, accurate".into(),
            Outcome::Inaccurate(i) => format!("stable, inaccurate: {}", i.name()),
            Outcome::Failed(f) => format!("failed: {}", f.name()),
            Outcome::Rejected => "rejected up front".into(),
            Outcome::Bug(m) => format!("BUG: {m}"),
        }
    }
}

/// Accuracy tolerances of the classification.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Tolerances {
    /// Tank: |E_pot drift| (set to 2× the baseline run's).
    pub tank_drift: f64,
    /// Tank: max |ρ − ρ0|/ρ0 (1 %, the c0 = 10 u_ref design target).
    pub tank_density: f64,
    /// Weir: max |ρ − ρ0|/ρ0 (the nappe's impact on the dry bed spikes the
    /// density; the baseline reaches 3.6 %).
    pub weir_density: f64,
    /// Weir: |Cd error| (5 %).
    pub weir_cd: f64,
    /// Weir: |level error| (2 %).
    pub weir_level: f64,
}

impl Tolerances {
    /// The study's tolerances given the tank baseline's E_pot drift.
    pub fn from_tank_baseline(drift: f64) -> Tolerances {
        Tolerances {
            tank_drift: 2.0 * drift.abs(),
            tank_density: 0.01,
            weir_density: 0.1,
            weir_cd: 0.05,
            weir_level: 0.02,
        }
    }
}

/// Classifies a run from its stop (if any) and metrics.
pub fn classify(case: Case, stop: Option<&Error>, m: &Metrics, tol: &Tolerances) -> Outcome {
    match stop {
        Some(Error::Unstable { cause, .. }) => return Outcome::Failed(FailureClass::of(cause)),
        Some(Error::Scene { .. }) => return Outcome::Rejected,
        Some(e) => return Outcome::Bug(format!("unexpected error: {e}")),
        None => {}
    }
    // |v| beyond the tolerance; a NaN metric counts as beyond (never accurate).
    let out = |v: f64, tol: f64| !(v.abs() <= tol);
    match case {
        Case::Tank => {
            if out(m.initial_density_variation, tol.tank_density) {
                Outcome::Inaccurate(Inaccuracy::Compressible)
            } else if out(m.max_density_variation, tol.tank_density) {
                Outcome::Inaccurate(Inaccuracy::PressureNoise)
            } else if m.e_pot_drift > tol.tank_drift {
                Outcome::Inaccurate(Inaccuracy::Swelling)
            } else if out(m.e_pot_drift, tol.tank_drift) {
                Outcome::Inaccurate(Inaccuracy::Sinking)
            } else {
                Outcome::Accurate
            }
        }
        Case::Weir => {
            if out(m.initial_density_variation, tol.weir_density) {
                Outcome::Inaccurate(Inaccuracy::Compressible)
            } else if out(m.max_density_variation, tol.weir_density) {
                Outcome::Inaccurate(Inaccuracy::PressureNoise)
            } else if out(m.cd_error, tol.weir_cd) {
                Outcome::Inaccurate(Inaccuracy::Discharge)
            } else if out(m.level_error, tol.weir_level) {
                Outcome::Inaccurate(Inaccuracy::Level)
            } else {
                Outcome::Accurate
            }
        }
    }
}
