//! File-format writers (PNG via the `png` crate, ZIP via the `zip` crate,
//! VTK XML) and plotting utilities.

/// Embedded 5x7 bitmap font used by the chart renderer.
pub mod font5x7;
/// The particle figure of a run (pressure over walls and buffers).
pub mod particle_figure;
/// Chart and particle-field rendering to PNG.
pub mod plot;
/// PNG output for 8-bit RGB images (the `png` crate).
pub mod png;
/// VTK XML PolyData particle snapshots.
pub mod vtp;
/// ZIP archive writer with deflated entries (the `zip` crate).
pub mod zip;
