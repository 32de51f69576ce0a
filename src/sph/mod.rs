//! The method (placeholder docs, filled in below).

pub mod colagrossi2003_kernel;
pub mod ferrari2009_diffusion;
pub mod gauges;
pub mod hu_adams2006_pressure;
pub mod mahdavi2015_walls;
pub mod monaghan1994_eos;
pub mod neighbours;
pub mod open_boundaries;
pub mod operators;
pub mod particles;
pub mod real;
pub mod rk4;
