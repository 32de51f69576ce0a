//! Minimal ZIP archive writer (PKWARE APPNOTE 6.3): *stored* entries only
//! (no compression), no ZIP64, no encryption.
//!
//! Good enough for FMU archives and anything read by Python's `zipfile`,
//! `unzip` or fmpy. Every entry carries the fixed DOS timestamp
//! 1980-01-01 00:00:00, so identical input always produces byte-identical
//! archives.
//!
//! Limits (no ZIP64): at most 65 535 entries, and every entry as well as the
//! whole archive must stay below 4 GiB.

use super::crc32::crc32;
use std::path::Path;

/// Local file header signature `PK\x03\x04`.
const LOCAL_SIG: u32 = 0x0403_4B50;
/// Central directory file header signature `PK\x01\x02`.
const CENTRAL_SIG: u32 = 0x0201_4B50;
/// End of central directory record signature `PK\x05\x06`.
const EOCD_SIG: u32 = 0x0605_4B50;
/// "Version needed to extract": 2.0 (directories / stored data).
const VERSION_NEEDED: u16 = 20;
/// "Version made by": host 3 (Unix) so the external attributes carry modes.
const VERSION_MADE_BY: u16 = (3 << 8) | 20;
/// DOS time field for 00:00:00.
const DOS_TIME: u16 = 0;
/// DOS date field for 1980-01-01: ((1980-1980) << 9) | (1 << 5) | 1.
const DOS_DATE: u16 = (1 << 5) | 1;
/// General purpose flag bit 11: file name is UTF-8.
const FLAG_UTF8: u16 = 1 << 11;

/// One central-directory record kept until [`ZipWriter::finish`].
#[derive(Debug, Clone)]
struct CentralEntry {
    /// Normalised entry name (`/` separators, trailing `/` for directories).
    name: String,
    /// CRC-32 of the uncompressed data.
    crc: u32,
    /// Data size in bytes (compressed == uncompressed for stored entries).
    size: u32,
    /// Offset of the local header from the start of the archive.
    offset: u32,
    /// External attributes (Unix mode in the high 16 bits, DOS bits low).
    external_attr: u32,
    /// General purpose bit flags.
    flags: u16,
}

/// Incremental in-memory ZIP writer.
///
/// ```
/// # use weirsph::io::zip::ZipWriter;
/// let mut z = ZipWriter::new();
/// z.add_dir("binaries");
/// z.add_file("modelDescription.xml", b"<fmiModelDescription/>");
/// let bytes = z.finish();
/// assert_eq!(&bytes[..4], b"PK\x03\x04");
/// ```
#[derive(Debug, Clone, Default)]
pub struct ZipWriter {
    /// Local headers and file data written so far.
    buf: Vec<u8>,
    /// Central directory records, in insertion order.
    entries: Vec<CentralEntry>,
}

fn put16(out: &mut Vec<u8>, v: u16) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}

/// Converts `\` to `/` and strips leading `/` and `./` components.
fn normalise(name: &str) -> String {
    let mut s = name.replace('\\', "/");
    loop {
        if let Some(rest) = s.strip_prefix('/') {
            s = rest.to_string();
        } else if let Some(rest) = s.strip_prefix("./") {
            s = rest.to_string();
        } else {
            break;
        }
    }
    s
}

/// Converts a size/offset to `u32`, panicking with a clear message if the
/// archive would need ZIP64.
fn fit32(v: usize, what: &str) -> u32 {
    u32::try_from(v).unwrap_or_else(|_| panic!("zip: {what} exceeds 4 GiB (ZIP64 unsupported)"))
}

impl ZipWriter {
    /// Creates an empty archive.
    pub fn new() -> Self {
        ZipWriter::default()
    }

    /// Number of entries (files and directories) added so far.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Returns `true` if no entry has been added yet.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Adds a regular file `name` (use `/` as separator, e.g.
    /// `"binaries/linux64/model.so"`) with contents `data`, stored
    /// uncompressed with Unix mode `0644`.
    ///
    /// Parent directories need not be added explicitly. Adding the same
    /// name twice produces a duplicate entry (readers warn about it).
    ///
    /// # Panics
    /// If `data` or the archive reaches 4 GiB or more than 65 535 entries
    /// are added (ZIP64 is not supported).
    pub fn add_file(&mut self, name: &str, data: &[u8]) {
        let name = normalise(name);
        self.push_entry(name, data, (0o100_644 << 16) | 0x20);
    }

    /// Adds a directory entry `name`; a trailing `/` is appended if missing.
    ///
    /// # Panics
    /// Under the same limits as [`ZipWriter::add_file`].
    pub fn add_dir(&mut self, name: &str) {
        let mut name = normalise(name);
        if !name.ends_with('/') {
            name.push('/');
        }
        self.push_entry(name, &[], (0o040_755 << 16) | 0x10);
    }

    /// Writes the local header and data of one entry.
    fn push_entry(&mut self, name: String, data: &[u8], external_attr: u32) {
        assert!(self.entries.len() < 0xFFFF, "zip: more than 65535 entries");
        assert!(name.len() <= 0xFFFF, "zip: entry name too long");
        let offset = fit32(self.buf.len(), "archive size");
        let size = fit32(data.len(), "entry size");
        let crc = crc32(data);
        let flags = if name.is_ascii() { 0 } else { FLAG_UTF8 };
        let b = &mut self.buf;
        put32(b, LOCAL_SIG);
        put16(b, VERSION_NEEDED);
        put16(b, flags);
        put16(b, 0); // method: stored
        put16(b, DOS_TIME);
        put16(b, DOS_DATE);
        put32(b, crc);
        put32(b, size); // compressed size
        put32(b, size); // uncompressed size
        put16(b, name.len() as u16);
        put16(b, 0); // extra field length
        b.extend_from_slice(name.as_bytes());
        b.extend_from_slice(data);
        fit32(self.buf.len(), "archive size");
        self.entries.push(CentralEntry {
            name,
            crc,
            size,
            offset,
            external_attr,
            flags,
        });
    }

    /// Appends the central directory and end record and returns the
    /// complete archive bytes.
    ///
    /// # Panics
    /// If the finished archive would reach 4 GiB.
    pub fn finish(self) -> Vec<u8> {
        let ZipWriter { mut buf, entries } = self;
        let cd_offset = fit32(buf.len(), "archive size");
        for e in &entries {
            put32(&mut buf, CENTRAL_SIG);
            put16(&mut buf, VERSION_MADE_BY);
            put16(&mut buf, VERSION_NEEDED);
            put16(&mut buf, e.flags);
            put16(&mut buf, 0); // method: stored
            put16(&mut buf, DOS_TIME);
            put16(&mut buf, DOS_DATE);
            put32(&mut buf, e.crc);
            put32(&mut buf, e.size);
            put32(&mut buf, e.size);
            put16(&mut buf, e.name.len() as u16);
            put16(&mut buf, 0); // extra length
            put16(&mut buf, 0); // comment length
            put16(&mut buf, 0); // disk number start
            put16(&mut buf, 0); // internal attributes
            put32(&mut buf, e.external_attr);
            put32(&mut buf, e.offset);
            buf.extend_from_slice(e.name.as_bytes());
        }
        let cd_size = fit32(buf.len() - cd_offset as usize, "central directory");
        let n = entries.len() as u16;
        put32(&mut buf, EOCD_SIG);
        put16(&mut buf, 0); // this disk
        put16(&mut buf, 0); // disk with central directory
        put16(&mut buf, n); // entries on this disk
        put16(&mut buf, n); // total entries
        put32(&mut buf, cd_size);
        put32(&mut buf, cd_offset);
        put16(&mut buf, 0); // comment length
        fit32(buf.len(), "archive size");
        buf
    }
}

/// Writes a stored ZIP archive containing `entries` (name, contents) to
/// `path`. Names ending in `/` become directory entries (their data is
/// ignored). Returns `InvalidInput` instead of panicking when the ZIP64
/// limits would be exceeded.
pub fn write_zip(path: &Path, entries: &[(String, Vec<u8>)]) -> std::io::Result<()> {
    let total: usize = entries
        .iter()
        .map(|(n, d)| 76 + 2 * n.len() + d.len())
        .sum();
    if entries.len() >= 0xFFFF
        || u32::try_from(total).is_err()
        || entries.iter().any(|(n, _)| n.len() > 0xFFFF)
    {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "zip: archive exceeds non-ZIP64 limits",
        ));
    }
    let mut z = ZipWriter::new();
    for (name, data) in entries {
        if name.ends_with('/') {
            z.add_dir(name);
        } else {
            z.add_file(name, data);
        }
    }
    std::fs::write(path, z.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn le16(b: &[u8], at: usize) -> u16 {
        u16::from_le_bytes([b[at], b[at + 1]])
    }

    fn le32(b: &[u8], at: usize) -> u32 {
        u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
    }

    /// Parses an archive via its central directory, cross-checking each
    /// local header, and returns (name, data) pairs.
    fn parse(z: &[u8]) -> Vec<(String, Vec<u8>)> {
        let eocd = z.len() - 22;
        assert_eq!(le32(z, eocd), EOCD_SIG);
        let n = le16(z, eocd + 10) as usize;
        assert_eq!(le16(z, eocd + 8) as usize, n);
        let cd_size = le32(z, eocd + 12) as usize;
        let cd_off = le32(z, eocd + 16) as usize;
        assert_eq!(cd_off + cd_size, eocd);
        let mut p = cd_off;
        let mut out = Vec::new();
        for _ in 0..n {
            assert_eq!(le32(z, p), CENTRAL_SIG);
            assert_eq!(le16(z, p + 10), 0, "method must be stored");
            assert_eq!(le16(z, p + 12), DOS_TIME);
            assert_eq!(le16(z, p + 14), DOS_DATE);
            let crc = le32(z, p + 16);
            let csize = le32(z, p + 20) as usize;
            assert_eq!(csize, le32(z, p + 24) as usize);
            let nlen = le16(z, p + 28) as usize;
            let elen = le16(z, p + 30) as usize;
            let clen = le16(z, p + 32) as usize;
            let loff = le32(z, p + 42) as usize;
            let name = String::from_utf8(z[p + 46..p + 46 + nlen].to_vec()).unwrap();
            // Local header must agree.
            assert_eq!(le32(z, loff), LOCAL_SIG);
            assert_eq!(le32(z, loff + 14), crc);
            assert_eq!(le32(z, loff + 18) as usize, csize);
            let lnlen = le16(z, loff + 26) as usize;
            let lelen = le16(z, loff + 28) as usize;
            assert_eq!(&z[loff + 30..loff + 30 + lnlen], name.as_bytes());
            let ds = loff + 30 + lnlen + lelen;
            let data = z[ds..ds + csize].to_vec();
            assert_eq!(crc32(&data), crc);
            out.push((name, data));
            p += 46 + nlen + elen + clen;
        }
        assert_eq!(p, eocd);
        out
    }

    fn sample() -> Vec<u8> {
        let mut z = ZipWriter::new();
        assert!(z.is_empty());
        z.add_dir("binaries");
        z.add_dir("binaries/linux64/");
        z.add_file("modelDescription.xml", b"<?xml version=\"1.0\"?>\n<x/>\n");
        z.add_file("binaries\\linux64\\weirsph.so", &vec![0xABu8; 70_000]);
        z.add_file("/resources/empty.txt", b"");
        assert_eq!(z.len(), 5);
        z.finish()
    }

    #[test]
    fn round_trip_structure() {
        let entries = parse(&sample());
        let names: Vec<&str> = entries.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "binaries/",
                "binaries/linux64/",
                "modelDescription.xml",
                "binaries/linux64/weirsph.so",
                "resources/empty.txt"
            ]
        );
        assert_eq!(entries[3].1.len(), 70_000);
        assert!(entries[2].1.starts_with(b"<?xml"));
    }

    #[test]
    fn deterministic_and_empty() {
        assert_eq!(sample(), sample());
        let empty = ZipWriter::new().finish();
        assert_eq!(empty.len(), 22);
        assert!(parse(&empty).is_empty());
    }

    #[test]
    fn python_zipfile_accepts_archive() {
        let have_python = std::process::Command::new("python3")
            .arg("--version")
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false);
        if !have_python {
            eprintln!("python3 not found; skipping zipfile check");
            return;
        }
        let dir = std::env::temp_dir().join(format!("weirsph_zip_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("test.fmu");
        let entries = vec![
            ("binaries/".to_string(), Vec::new()),
            ("modelDescription.xml".to_string(), b"<a/>".to_vec()),
            ("binaries/linux64/m.so".to_string(), vec![7u8; 100_000]),
        ];
        write_zip(&path, &entries).unwrap();
        let out = std::process::Command::new("python3")
            .arg("-c")
            .arg(
                "import zipfile,sys; z=zipfile.ZipFile(sys.argv[1]); \
                 assert z.testzip() is None; print(z.namelist())",
            )
            .arg(&path)
            .output()
            .unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "python zipfile failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            stdout.trim(),
            "['binaries/', 'modelDescription.xml', 'binaries/linux64/m.so']"
        );
    }
}
