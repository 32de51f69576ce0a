//! CRC-32 (IEEE 802.3, reflected polynomial `0xEDB88320`) as used by PNG,
//! ZIP and gzip.
//!
//! The 256-entry lookup table is computed at compile time by a `const fn`.

/// Reflected IEEE polynomial.
const POLY: u32 = 0xEDB8_8320;

/// Builds the byte-wise lookup table at compile time.
const fn make_table() -> [u32; 256] {
    let mut table = [0u32; 256];
    let mut n = 0;
    while n < 256 {
        let mut c = n as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 { POLY ^ (c >> 1) } else { c >> 1 };
            k += 1;
        }
        table[n] = c;
        n += 1;
    }
    table
}

/// Lookup table for byte-at-a-time CRC computation.
static TABLE: [u32; 256] = make_table();

/// Computes the IEEE CRC-32 of `data` in one call.
///
/// ```
/// # use weirsph::io::crc32::crc32;
/// assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
/// ```
pub fn crc32(data: &[u8]) -> u32 {
    let mut h = Crc32::new();
    h.update(data);
    h.finish()
}

/// Incremental CRC-32 hasher: feed data with [`Crc32::update`] in any number
/// of pieces, then read the checksum with [`Crc32::finish`].
#[derive(Debug, Clone, Copy)]
pub struct Crc32 {
    /// Running (pre-inverted) register value.
    state: u32,
}

impl Default for Crc32 {
    fn default() -> Self {
        Self::new()
    }
}

impl Crc32 {
    /// Creates a hasher in the initial state (checksum of the empty input).
    pub fn new() -> Self {
        Crc32 { state: 0xFFFF_FFFF }
    }

    /// Feeds `data` into the running checksum.
    pub fn update(&mut self, data: &[u8]) {
        let mut c = self.state;
        for &b in data {
            c = TABLE[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
        }
        self.state = c;
    }

    /// Returns the CRC-32 of everything fed so far. The hasher is not
    /// consumed, so more data may be added afterwards.
    pub fn finish(&self) -> u32 {
        self.state ^ 0xFFFF_FFFF
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn empty_and_known() {
        assert_eq!(crc32(b""), 0);
        assert_eq!(
            crc32(b"The quick brown fox jumps over the lazy dog"),
            0x414F_A339
        );
        // PNG IEND chunk CRC over the type bytes.
        assert_eq!(crc32(b"IEND"), 0xAE42_6082);
    }

    #[test]
    fn incremental_matches_one_shot() {
        let data: Vec<u8> = (0..1000u32).map(|i| (i * 7 + 3) as u8).collect();
        let mut h = Crc32::new();
        for chunk in data.chunks(37) {
            h.update(chunk);
        }
        assert_eq!(h.finish(), crc32(&data));
        assert_eq!(Crc32::default().finish(), 0);
    }
}
