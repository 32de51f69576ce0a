//! The method: weakly-compressible SPH after Mahdavi (2018), one paper per
//! file. Equation numbers are the paper's, as in `../shared/METHOD.md`.
//!
//! This layer knows nothing of [`crate::simulation`] (which owns the
//! particles, runs the passes in parallel and keeps the books) nor of the
//! shells; it reads only the scene's wall, inflow and sink blocks
//! ([`crate::scene::WallBlock`], [`crate::scene::Inflow`],
//! [`crate::scene::Sink`]).
//!
//! The papers' terms:
//!
//! * [`colagrossi2003_kernel`]: the modified Gaussian kernel W_ij (5) with
//!   its normalisation φ (6) and its gradient, and the exponential of the
//!   f32 lanes.
//! * [`monaghan1994_eos`]: the Tait equation of state (4), its inverse (the
//!   density of an extrapolated pressure, §3), and the sound speed c_i of
//!   (8), in f64 and for the f32 lanes.
//! * [`ferrari2009_diffusion`]: the density-diffusion pair term, the second
//!   sum of the continuity equation (7), with c_ij (8) and the paper's
//!   hydrostatic correction Π_ij (9).
//! * [`hu_adams2006_pressure`]: the Hu–Adams pair force of the momentum
//!   equation (10), with its density-weighted inter-particle pressure.
//! * [`mahdavi2015_walls`]: the multi-layer dummy walls of §3 (the layers'
//!   particles, their outward normals, the inside tests) and the soft
//!   repulsion of the first layer (the wall part of F in (2)).
//! * [`open_boundaries`]: the inflow buffer of §3 (Federico et al. 2012,
//!   modified; its pressure by (11)), the outflow buffer (Aristodemo et al.
//!   2015) and sinks, acting on the particle arrays between steps.
//!
//! What puts them together:
//!
//! * [`real`]: the scalar type the pair terms are generic over, so one
//!   definition serves the f32 lanes of the pair loop and its f64 reference.
//! * [`operators`]: the pair loop — the right-hand sides of (1)–(3) as (7)
//!   and (10) for every fluid particle, the extrapolation (11) for walls and
//!   the inflow buffer.
//! * [`point_sampling`]: SPH interpolation of the fluid at points (the
//!   pressure probes, the colour function of the nappe), read-only.
//! * [`rk4`]: the classic four-stage Runge–Kutta integration of (1)–(3)
//!   (§2), one particle and one stage at a time.
//! * [`neighbours`]: the cell lists and per-particle neighbour lists that
//!   the sums of (7), (10) and (11) run over (the support κ d of (5)).
//! * [`particles`]: the particle arrays (position, velocity, density, mass
//!   V = m/ρ, kind).
//! * [`gauges`]: measurements on the particles: the water level, discharge
//!   through lines (counted from crossings, for (12) and (13)), and
//!   free-surface profiles (the nappe of (15)–(16)).

pub mod colagrossi2003_kernel;
pub mod ferrari2009_diffusion;
pub mod gauges;
pub mod hu_adams2006_pressure;
pub mod lanes;
pub mod mahdavi2015_walls;
pub mod monaghan1994_eos;
pub mod neighbours;
pub mod open_boundaries;
pub mod operators;
pub mod particles;
pub mod point_sampling;
pub mod real;
pub mod rk4;
