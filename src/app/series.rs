//! One sample of a run's series (a row of `series.csv`): what the run
//! loop records and what the studies (the weir's answer, the rating curve,
//! the validation cases) read.

use weirsph::simulation::{Diagnostics, Ledger, Outputs};

/// One row of `series.csv`.
#[derive(Clone, Debug, Default)]
pub struct Sample {
    /// Integral quantities and probes.
    pub d: Diagnostics,
    /// Co-simulation outputs (head, discharges).
    pub o: Outputs,
    /// Particle ledger.
    pub ledger: Ledger,
    /// Stored fluid volume (m²).
    pub fluid_volume: f64,
}
