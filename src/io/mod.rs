//! File-format writers and plotting utilities (std only).

/// CRC-32 (IEEE) checksum, one-shot and incremental.
pub mod crc32;
/// Embedded 5x7 bitmap font used by the chart renderer.
pub mod font5x7;
/// Chart and particle-field rendering to PNG.
pub mod plot;
/// Minimal PNG encoder for 8-bit RGB images.
pub mod png;
/// VTK XML PolyData particle snapshots.
pub mod vtp;
/// Minimal stored (uncompressed) ZIP archive writer.
pub mod zip;
