//! # weirsph
//!
//! A 2-D weakly-compressible SPH solver for free-surface flow over
//! sharp-crested weirs, after A. Mahdavi (2018), "Improved smoothed particle
//! hydrodynamics for free surface flow over sharp-crested weir".
//!
//! The scheme: modified Gaussian kernel ([`colagrossi2003_kernel`]), Tait EOS
//! ([`monaghan1994_eos`]), Ferrari density diffusion with the paper's
//! hydrostatic correction Π_ij ([`ferrari2009_diffusion`]), Hu–Adams pressure
//! gradient ([`hu_adams2006_pressure`]), classic RK4, multi-layer dummy walls
//! with a soft repulsive first layer ([`mahdavi2015_walls`]).
//!
//! Start from [`Scene`] (TOML) and [`Simulation`].
#![warn(missing_docs)]

pub mod auto_resolution;
pub mod bench;
pub mod cli;
pub mod colagrossi2003_kernel;
pub mod domain_study;
pub mod envelope;
pub mod error;
pub mod ferrari2009_diffusion;
pub mod ffi;
pub mod fmu_package;
pub mod gauges;
pub mod hu_adams2006_pressure;
pub mod io;
pub mod mahdavi2015_walls;
pub mod monaghan1994_eos;
pub mod neighbours;
pub mod open_boundaries;
pub mod operators;
pub mod particles;
pub mod rating_curve;
pub mod real;
pub mod reference;
pub mod rk4;
pub mod runner;
pub mod scene;
pub mod simulation;
pub mod stability;
pub mod stability_report;
pub mod state;
pub mod sweep;
pub mod validate;
pub mod weir_answer;

pub use error::{Error, Result};
pub use scene::Scene;
pub use simulation::{Diagnostics, Ledger, Outputs, Simulation, StepInfo};
