//! # weirsph
//!
//! A 2-D weakly-compressible SPH solver for free-surface flow over
//! sharp-crested weirs, after A. Mahdavi (2018), "Improved smoothed particle
//! hydrodynamics for free surface flow over sharp-crested weir".
//!
//! The scheme: modified Gaussian kernel ([`sph::colagrossi2003_kernel`]), Tait EOS
//! ([`sph::monaghan1994_eos`]), Ferrari density diffusion with the paper's
//! hydrostatic correction Π_ij ([`sph::ferrari2009_diffusion`]), Hu–Adams pressure
//! gradient ([`sph::hu_adams2006_pressure`]), classic RK4, multi-layer dummy walls
//! with a soft repulsive first layer ([`sph::mahdavi2015_walls`]).
//!
//! Start from [`Scene`] (TOML) and [`Simulation`].
//!
//! Layers: [`sph`] (the method, one paper per file), [`scene`] (what a run
//! is: geometry, resolution, inflow, from TOML), [`simulation`] (the safe
//! API that the CLI, the C API and the FMI shell all sit on), [`ffi`] (the
//! C API and the FMI 2.0 shell, the only `unsafe` code) and [`io`]
//! (particle snapshots). The command line, the studies, the charts and the
//! FMU packager are the `weirsph` binary's (`src/app/`), not the library's.
#![warn(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]

pub mod error;
pub mod ffi;
pub mod io;
pub mod scene;
pub mod simulation;
pub mod sph;
#[cfg(test)]
mod test_util;

pub use error::{Error, Instability, Result};
pub use scene::Scene;
pub use simulation::{Diagnostics, Ledger, Outputs, PlateLoads, Simulation, StepInfo};
