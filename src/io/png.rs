//! Minimal, dependency-free PNG encoder for 8-bit RGB images.
//!
//! The image data is wrapped in a zlib stream made of *stored* (uncompressed)
//! deflate blocks, so files are larger than a real compressor would produce
//! but are valid PNGs readable by any decoder.

use super::crc32::{crc32, Crc32};
use std::io::Write;
use std::path::Path;

/// The eight-byte PNG file signature.
pub const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];

/// Largest payload of a single stored deflate block.
const MAX_STORED: usize = 65_535;

/// Computes the Adler-32 checksum (RFC 1950) of `data`.
///
/// ```
/// # use weirsph::io::png::adler32;
/// assert_eq!(adler32(b"Wikipedia"), 0x11E6_0398);
/// ```
pub fn adler32(data: &[u8]) -> u32 {
    const MOD: u32 = 65_521;
    let (mut a, mut b) = (1u32, 0u32);
    // 5552 is the largest n such that sums cannot overflow u32 before reduction.
    for chunk in data.chunks(5552) {
        for &x in chunk {
            a += x as u32;
            b += a;
        }
        a %= MOD;
        b %= MOD;
    }
    (b << 16) | a
}

/// Wraps `data` in a zlib stream (RFC 1950) made of stored deflate blocks
/// (RFC 1951, BTYPE = 00), each at most 65 535 bytes long.
pub fn zlib_stored(data: &[u8]) -> Vec<u8> {
    let nblocks = data.len().div_ceil(MAX_STORED).max(1);
    let mut out = Vec::with_capacity(data.len() + 5 * nblocks + 6);
    // CMF = 0x78 (deflate, 32K window), FLG = 0x01 so (CMF*256+FLG) % 31 == 0.
    out.extend_from_slice(&[0x78, 0x01]);
    if data.is_empty() {
        out.extend_from_slice(&[0x01, 0x00, 0x00, 0xFF, 0xFF]);
    } else {
        let mut chunks = data.chunks(MAX_STORED).peekable();
        while let Some(chunk) = chunks.next() {
            let last = chunks.peek().is_none();
            let len = chunk.len() as u16;
            out.push(u8::from(last));
            out.extend_from_slice(&len.to_le_bytes());
            out.extend_from_slice(&(!len).to_le_bytes());
            out.extend_from_slice(chunk);
        }
    }
    out.extend_from_slice(&adler32(data).to_be_bytes());
    out
}

/// Appends one PNG chunk (length, type, data, CRC) to `out`.
fn push_chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    let mut h = Crc32::new();
    h.update(kind);
    h.update(data);
    out.extend_from_slice(&h.finish().to_be_bytes());
}

/// Encodes an 8-bit RGB image as a PNG file in memory.
///
/// `rgb` holds `width * height` pixels, row-major from the top-left, three
/// bytes (R, G, B) per pixel. If `rgb` is shorter than that the missing
/// pixels are written black; extra bytes are ignored. Every scanline uses
/// filter type 0 (None).
pub fn encode_rgb(width: u32, height: u32, rgb: &[u8]) -> Vec<u8> {
    let row = width as usize * 3;
    let mut raw = Vec::with_capacity((row + 1) * height as usize);
    for y in 0..height as usize {
        raw.push(0u8); // filter type None
        let start = (y * row).min(rgb.len());
        let end = (start + row).min(rgb.len());
        raw.extend_from_slice(&rgb[start..end]);
        raw.resize(raw.len() + row - (end - start), 0);
    }

    let mut ihdr = Vec::with_capacity(13);
    ihdr.extend_from_slice(&width.to_be_bytes());
    ihdr.extend_from_slice(&height.to_be_bytes());
    // bit depth 8, colour type 2 (RGB), compression 0, filter 0, interlace 0
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);

    let idat = zlib_stored(&raw);
    let mut out = Vec::with_capacity(idat.len() + 64);
    out.extend_from_slice(&PNG_SIGNATURE);
    push_chunk(&mut out, b"IHDR", &ihdr);
    push_chunk(&mut out, b"IDAT", &idat);
    push_chunk(&mut out, b"IEND", &[]);
    out
}

/// Encodes an RGB image with [`encode_rgb`] and writes it to `path`.
pub fn write_rgb(path: &Path, width: u32, height: u32, rgb: &[u8]) -> std::io::Result<()> {
    let bytes = encode_rgb(width, height, rgb);
    let mut f = std::fs::File::create(path)?;
    f.write_all(&bytes)?;
    f.flush()
}

/// Returns the CRC a PNG chunk of type `kind` with payload `data` must carry.
/// Exposed for structural checks by other modules' tests.
pub fn chunk_crc(kind: &[u8; 4], data: &[u8]) -> u32 {
    let mut buf = Vec::with_capacity(4 + data.len());
    buf.extend_from_slice(kind);
    buf.extend_from_slice(data);
    crc32(&buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn be32(b: &[u8]) -> u32 {
        u32::from_be_bytes([b[0], b[1], b[2], b[3]])
    }

    /// Splits a PNG into (type, data) chunks, verifying every CRC.
    fn chunks(png: &[u8]) -> Vec<([u8; 4], Vec<u8>)> {
        assert_eq!(&png[..8], &PNG_SIGNATURE);
        let mut pos = 8;
        let mut v = Vec::new();
        while pos < png.len() {
            let len = be32(&png[pos..]) as usize;
            let kind: [u8; 4] = png[pos + 4..pos + 8].try_into().unwrap();
            let data = png[pos + 8..pos + 8 + len].to_vec();
            let crc = be32(&png[pos + 8 + len..]);
            assert_eq!(crc, chunk_crc(&kind, &data));
            v.push((kind, data));
            pos += 12 + len;
        }
        v
    }

    /// Decodes a zlib stream of stored blocks back to raw bytes.
    fn inflate_stored(z: &[u8]) -> Vec<u8> {
        assert_eq!((z[0] as u32 * 256 + z[1] as u32) % 31, 0);
        let mut pos = 2;
        let mut out = Vec::new();
        loop {
            let hdr = z[pos];
            assert_eq!(hdr & 0b110, 0, "not a stored block");
            let len = u16::from_le_bytes([z[pos + 1], z[pos + 2]]);
            let nlen = u16::from_le_bytes([z[pos + 3], z[pos + 4]]);
            assert_eq!(len, !nlen);
            pos += 5;
            out.extend_from_slice(&z[pos..pos + len as usize]);
            pos += len as usize;
            if hdr & 1 == 1 {
                break;
            }
        }
        assert_eq!(be32(&z[pos..]), adler32(&out));
        assert_eq!(pos + 4, z.len());
        out
    }

    #[test]
    fn adler32_known() {
        assert_eq!(adler32(b""), 1);
        assert_eq!(adler32(b"Wikipedia"), 0x11E6_0398);
        assert_eq!(adler32(b"abc"), 0x024D_0127);
        // Long input exercises the modular reduction.
        let big = vec![0xFFu8; 100_000];
        let (mut a, mut b) = (1u64, 0u64);
        for &x in &big {
            a = (a + x as u64) % 65_521;
            b = (b + a) % 65_521;
        }
        assert_eq!(adler32(&big), ((b << 16) | a) as u32);
    }

    #[test]
    fn signature_and_ihdr() {
        let rgb = vec![200u8; 7 * 3 * 3];
        let png = encode_rgb(7, 3, &rgb);
        assert_eq!(&png[..8], &[0x89, 0x50, 0x4E, 0x47, 0x0D, 0x0A, 0x1A, 0x0A]);
        let c = chunks(&png);
        assert_eq!(&c[0].0, b"IHDR");
        let ihdr = &c[0].1;
        assert_eq!(ihdr.len(), 13);
        assert_eq!(be32(&ihdr[0..]), 7);
        assert_eq!(be32(&ihdr[4..]), 3);
        assert_eq!(&ihdr[8..13], &[8, 2, 0, 0, 0]);
        assert_eq!(&c[1].0, b"IDAT");
        assert_eq!(&c.last().unwrap().0, b"IEND");
    }

    #[test]
    fn pixel_data_round_trip_multi_block() {
        // 200x150 RGB = 90 150 raw bytes -> two stored blocks.
        let (w, h) = (200u32, 150u32);
        let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i % 251) as u8).collect();
        let png = encode_rgb(w, h, &rgb);
        let c = chunks(&png);
        let raw = inflate_stored(&c[1].1);
        assert_eq!(raw.len(), (h * (w * 3 + 1)) as usize);
        for y in 0..h as usize {
            let line = &raw[y * (w as usize * 3 + 1)..(y + 1) * (w as usize * 3 + 1)];
            assert_eq!(line[0], 0);
            assert_eq!(
                &line[1..],
                &rgb[y * w as usize * 3..(y + 1) * w as usize * 3]
            );
        }
    }

    #[test]
    fn short_buffer_and_empty() {
        let png = encode_rgb(4, 4, &[1, 2, 3]);
        let raw = inflate_stored(&chunks(&png)[1].1);
        assert_eq!(raw.len(), 4 * 13);
        assert_eq!(&raw[..4], &[0, 1, 2, 3]);
        let z = zlib_stored(&[]);
        assert!(inflate_stored(&z).is_empty());
    }

    #[test]
    fn write_file() {
        let dir = std::env::temp_dir().join(format!("weirsph_png_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("t.png");
        write_rgb(&p, 2, 2, &[255; 12]).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(bytes, encode_rgb(2, 2, &[255; 12]));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
