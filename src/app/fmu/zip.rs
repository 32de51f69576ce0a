//! ZIP archive writer for FMU archives: a thin layer over the `zip` crate
//! that deflates every file (directories are stored), with no ZIP64 and no
//! encryption.
//!
//! Read by Python's `zipfile`, `unzip` and fmpy. Every entry carries the
//! fixed DOS timestamp 1980-01-01 00:00:00 and Unix modes (0644 files, 0755
//! folders), so identical input always produces byte-identical archives.
//!
//! Limits (no ZIP64): every entry as well as the whole archive must stay
//! below 4 GiB.

use std::io::{Cursor, Write};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime};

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
pub struct ZipWriter {
    /// The archive being written, in memory.
    inner: zip::ZipWriter<Cursor<Vec<u8>>>,
    /// Entries (files and directories) added so far.
    entries: usize,
}

impl std::fmt::Debug for ZipWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ZipWriter")
            .field("entries", &self.entries)
            .finish_non_exhaustive()
    }
}

impl Default for ZipWriter {
    fn default() -> Self {
        Self::new()
    }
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

/// Options shared by every entry: fixed timestamp, Unix `mode`, `method`.
fn options(method: CompressionMethod, mode: u32) -> SimpleFileOptions {
    SimpleFileOptions::default()
        .compression_method(method)
        .last_modified_time(DateTime::default())
        .unix_permissions(mode)
}

impl ZipWriter {
    /// Creates an empty archive.
    pub fn new() -> Self {
        ZipWriter {
            inner: zip::ZipWriter::new(Cursor::new(Vec::new())),
            entries: 0,
        }
    }

    #[cfg(test)]
    /// Number of entries (files and directories) added so far.
    pub fn len(&self) -> usize {
        self.entries
    }

    #[cfg(test)]
    /// Returns `true` if no entry has been added yet.
    pub fn is_empty(&self) -> bool {
        self.entries == 0
    }

    /// Adds a regular file `name` (use `/` as separator, e.g.
    /// `"binaries/linux64/model.so"`) with contents `data`, deflated, with
    /// Unix mode `0644`. Backslashes are turned into `/` and leading `/` or
    /// `./` are dropped.
    ///
    /// # Panics
    /// If `name` was added before, or `data` or the archive reaches 4 GiB
    /// (ZIP64 is not supported).
    pub fn add_file(&mut self, name: &str, data: &[u8]) {
        self.try_add_file(name, data)
            .unwrap_or_else(|e| panic!("zip: {name}: {e}"));
    }

    /// Adds a directory entry `name`; a trailing `/` is appended if missing.
    ///
    /// # Panics
    /// Under the same conditions as [`ZipWriter::add_file`].
    pub fn add_dir(&mut self, name: &str) {
        self.try_add_dir(name)
            .unwrap_or_else(|e| panic!("zip: {name}: {e}"));
    }

    /// [`ZipWriter::add_file`], returning the error instead of panicking.
    fn try_add_file(&mut self, name: &str, data: &[u8]) -> zip::result::ZipResult<()> {
        let options = options(CompressionMethod::Deflated, 0o644);
        self.inner.start_file(normalise(name), options)?;
        self.inner.write_all(data)?;
        self.entries += 1;
        Ok(())
    }

    /// [`ZipWriter::add_dir`], returning the error instead of panicking.
    fn try_add_dir(&mut self, name: &str) -> zip::result::ZipResult<()> {
        let options = options(CompressionMethod::Stored, 0o755);
        self.inner.add_directory(normalise(name), options)?;
        self.entries += 1;
        Ok(())
    }

    /// [`ZipWriter::finish`], returning the error instead of panicking.
    fn try_finish(self) -> zip::result::ZipResult<Vec<u8>> {
        Ok(self.inner.finish()?.into_inner())
    }

    /// Appends the central directory and end record and returns the
    /// complete archive bytes.
    ///
    /// # Panics
    /// If the finished archive would reach 4 GiB.
    pub fn finish(self) -> Vec<u8> {
        self.try_finish().unwrap_or_else(|e| panic!("zip: {e}"))
    }
}

#[cfg(test)]
/// Writes a ZIP archive containing `entries` (name, contents) to `path`.
/// Names ending in `/` become directory entries (their data is ignored).
/// Returns `InvalidInput` instead of panicking for a duplicate name or when
/// the ZIP64 limits would be exceeded.
pub fn write_zip(path: &std::path::Path, entries: &[(String, Vec<u8>)]) -> std::io::Result<()> {
    let invalid = |e: zip::result::ZipError| match e {
        zip::result::ZipError::Io(e) => e,
        e => std::io::Error::new(std::io::ErrorKind::InvalidInput, e),
    };
    let mut z = ZipWriter::new();
    for (name, data) in entries {
        if name.ends_with('/') {
            z.try_add_dir(name).map_err(invalid)?;
        } else {
            z.try_add_file(name, data).map_err(invalid)?;
        }
    }
    std::fs::write(path, z.try_finish().map_err(invalid)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reads an archive back with the `zip` crate's reader (which checks
    /// every CRC) and returns (name, data, method, unix mode) per entry.
    fn parse(z: &[u8]) -> Vec<(String, Vec<u8>, CompressionMethod, u32)> {
        use std::io::Read;
        let mut a = zip::ZipArchive::new(Cursor::new(z)).unwrap();
        (0..a.len())
            .map(|i| {
                let mut f = a.by_index(i).unwrap();
                assert_eq!(f.last_modified(), Some(DateTime::default()));
                let mut data = Vec::new();
                f.read_to_end(&mut data).unwrap();
                let mode = f.unix_mode().unwrap();
                (f.name().to_string(), data, f.compression(), mode)
            })
            .collect()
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
        let names: Vec<&str> = entries.iter().map(|e| e.0.as_str()).collect();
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
        assert_eq!(entries[3].1, vec![0xABu8; 70_000]);
        assert!(entries[2].1.starts_with(b"<?xml"));
        assert_eq!(entries[0].2, CompressionMethod::Stored);
        assert_eq!(entries[0].3 & 0o777, 0o755);
        assert_eq!(entries[3].2, CompressionMethod::Deflated);
        assert_eq!(entries[3].3 & 0o777, 0o644);
    }

    #[test]
    fn deflates_deterministically() {
        let z = sample();
        assert_eq!(&z[..4], b"PK\x03\x04");
        assert_eq!(z, sample());
        // 70 000 equal bytes deflate to almost nothing.
        assert!(z.len() < 2_000, "{} bytes", z.len());
        let empty = ZipWriter::new().finish();
        assert_eq!(empty.len(), 22);
        assert!(parse(&empty).is_empty());
    }

    #[test]
    fn write_zip_refuses_a_duplicate() {
        let dir = std::env::temp_dir().join(format!("weirsph_zip_dup_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let e = write_zip(
            &dir.join("d.zip"),
            &[("a".into(), vec![1]), ("./a".into(), vec![2])],
        )
        .unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
        let _ = std::fs::remove_dir_all(&dir);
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
