//! Particle snapshot output (VTK XML PolyData, for ParaView).
//!
//! The charts, the PNG writer and the FMU archive belong to the `weirsph`
//! binary (`src/app/`), not to the library.

/// VTK XML PolyData particle snapshots.
pub mod vtp;
