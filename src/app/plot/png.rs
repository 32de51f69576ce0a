//! PNG output for 8-bit RGB images, encoded by the `png` crate (deflate
//! compressed, the crate's default "balanced" level and adaptive filters).
//!
//! A 900 × 600 chart, mostly flat colour, comes out at a few tens of kB.

use std::path::Path;

#[cfg(test)]
/// The eight-byte PNG file signature.
pub const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];

/// Encodes `width × height` RGB pixels (`rgb` exactly that long) into `out`.
fn encode_into(
    out: &mut Vec<u8>,
    width: u32,
    height: u32,
    rgb: &[u8],
) -> Result<(), png::EncodingError> {
    let mut enc = png::Encoder::new(out, width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::default());
    let mut w = enc.write_header()?;
    w.write_image_data(rgb)?;
    w.finish()
}

/// Pads or truncates `rgb` to exactly `width * height * 3` bytes.
fn exact(width: u32, height: u32, rgb: &[u8]) -> std::borrow::Cow<'_, [u8]> {
    let n = width as usize * height as usize * 3;
    if rgb.len() == n {
        std::borrow::Cow::Borrowed(rgb)
    } else {
        let mut v = rgb[..rgb.len().min(n)].to_vec();
        v.resize(n, 0);
        std::borrow::Cow::Owned(v)
    }
}

#[cfg(test)]
/// Encodes an 8-bit RGB image as a PNG file in memory.
///
/// `rgb` holds `width * height` pixels, row-major from the top-left, three
/// bytes (R, G, B) per pixel. If `rgb` is shorter than that the missing
/// pixels are written black; extra bytes are ignored.
///
/// # Panics
/// If `width` or `height` is zero (PNG has no empty images); [`write_rgb`]
/// returns an error instead.
pub fn encode_rgb(width: u32, height: u32, rgb: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    encode_into(&mut out, width, height, &exact(width, height, rgb))
        .unwrap_or_else(|e| panic!("png: cannot encode a {width}x{height} image: {e}"));
    out
}

/// Encodes an RGB image like [`encode_rgb`] and writes it to `path`.
/// A zero width or height is an `InvalidInput` error.
pub fn write_rgb(path: &Path, width: u32, height: u32, rgb: &[u8]) -> std::io::Result<()> {
    let mut out = Vec::new();
    encode_into(&mut out, width, height, &exact(width, height, rgb)).map_err(|e| match e {
        png::EncodingError::IoError(e) => e,
        e => std::io::Error::new(std::io::ErrorKind::InvalidInput, e),
    })?;
    std::fs::write(path, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Decodes a PNG back to (width, height, colour type, bit depth, pixels).
    fn decode(bytes: &[u8]) -> (u32, u32, png::ColorType, png::BitDepth, Vec<u8>) {
        let dec = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut r = dec.read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        let info = r.next_frame(&mut buf).unwrap();
        buf.truncate(info.buffer_size());
        (
            info.width,
            info.height,
            info.color_type,
            info.bit_depth,
            buf,
        )
    }

    #[test]
    fn signature_and_header() {
        let png = encode_rgb(7, 3, &[200u8; 7 * 3 * 3]);
        assert_eq!(&png[..8], &PNG_SIGNATURE);
        assert_eq!(&png[12..16], b"IHDR");
        let (w, h, c, d, px) = decode(&png);
        assert_eq!((w, h), (7, 3));
        assert_eq!((c, d), (png::ColorType::Rgb, png::BitDepth::Eight));
        assert_eq!(px, vec![200u8; 63]);
    }

    #[test]
    fn pixel_data_round_trip() {
        let (w, h) = (200u32, 150u32);
        let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i % 251) as u8).collect();
        assert_eq!(decode(&encode_rgb(w, h, &rgb)).4, rgb);
    }

    #[test]
    fn flat_images_compress() {
        // A white 900 x 600 chart background: 1.6 MB raw.
        let png = encode_rgb(900, 600, &vec![255u8; 900 * 600 * 3]);
        assert!(png.len() < 20_000, "{} bytes", png.len());
    }

    #[test]
    fn short_and_long_buffers() {
        let px = decode(&encode_rgb(4, 4, &[1, 2, 3])).4;
        assert_eq!(px.len(), 48);
        assert_eq!(&px[..4], &[1, 2, 3, 0]);
        assert!(px[3..].iter().all(|&b| b == 0));
        let px = decode(&encode_rgb(1, 1, &[9, 8, 7, 6, 5])).4;
        assert_eq!(px, [9, 8, 7]);
    }

    #[test]
    fn write_file_and_refuse_empty() {
        let dir = std::env::temp_dir().join(format!("weirsph_png_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("t.png");
        write_rgb(&p, 2, 2, &[255; 12]).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(bytes, encode_rgb(2, 2, &[255; 12]));
        let e = write_rgb(&dir.join("e.png"), 0, 5, &[]).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
