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
#![warn(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]

pub mod bench;
pub mod cli;
pub mod domain_study;
pub mod envelope;
pub mod error;
pub mod ffi;
pub mod fmu_package;
pub mod io;
pub mod rating_curve;
pub mod reference;
pub mod runner;
pub mod scene;
pub mod series;
pub mod simulation;
pub mod sph;
pub mod stability;
pub mod stability_report;
pub mod sweep;
pub mod validate;
pub mod weir_answer;

pub use error::{Error, Result};
pub use scene::Scene;
pub use simulation::{Diagnostics, Ledger, Outputs, PlateLoads, Simulation, StepInfo};
