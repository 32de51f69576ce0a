//! The FMU's platforms (`weirsph fmu --platforms linux64,win64`): which
//! shared library goes to `binaries/<platform>/`, where cargo puts it, and
//! what to run when it is missing.
//!
//! linux64 is built natively (`cargo build --release`); win64 is
//! cross-built with the MinGW-w64 toolchain
//! (`cargo build --release --lib --target x86_64-pc-windows-gnu`; the
//! linker is set in `.cargo/config.toml`). macOS cannot be linked here: a
//! Mac user builds from source with `cargo build --release` and
//! `weirsph fmu`, which packages the host's own library.

use std::path::{Path, PathBuf};
use weirsph::error::{Error, Result};
use weirsph::ffi::MODEL_IDENTIFIER;

/// An FMI 2.0 platform this crate can package.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Platform {
    /// `binaries/linux64/weirsph.so` (x86_64 Linux, glibc).
    Linux64,
    /// `binaries/win64/weirsph.dll` (x86_64 Windows, MinGW-w64 build).
    Win64,
    /// `binaries/darwin64/weirsph.dylib` (only when built on a Mac).
    Darwin64,
}

/// A shared library to package: the platform and the file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Binary {
    /// Its platform folder.
    pub platform: Platform,
    /// The built library (e.g. `target/release/libweirsph.so`).
    pub path: PathBuf,
}

impl Platform {
    /// The platforms `--platforms` accepts.
    pub const ALL: [Platform; 3] = [Platform::Linux64, Platform::Win64, Platform::Darwin64];

    /// The FMI platform folder name (`linux64`, `win64`, `darwin64`).
    pub fn name(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
            Platform::Darwin64 => "darwin64",
        }
    }

    /// The FMI 3.0 platform tuple (`binaries/<tuple>/` of an FMI 3.0 FMU).
    pub fn fmi3_tuple(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64-linux",
            Platform::Win64 => "x86_64-windows",
            Platform::Darwin64 => "x86_64-darwin",
        }
    }

    /// The library's extension in the FMU.
    pub fn extension(self) -> &'static str {
        match self {
            Platform::Linux64 => "so",
            Platform::Win64 => "dll",
            Platform::Darwin64 => "dylib",
        }
    }

    /// The path inside the FMU: `binaries/<name>/weirsph.<ext>`.
    pub fn fmu_path(self) -> String {
        format!(
            "binaries/{}/{MODEL_IDENTIFIER}.{}",
            self.name(),
            self.extension()
        )
    }

    /// The platform of this build, if it is one of [`Platform::ALL`].
    pub fn host() -> Option<Platform> {
        match crate::fmu::package::platform().0 {
            "linux64" => Some(Platform::Linux64),
            "win64" => Some(Platform::Win64),
            "darwin64" => Some(Platform::Darwin64),
            _ => None,
        }
    }

    /// The cargo target triple it is cross-built with (none for darwin64:
    /// it cannot be linked off a Mac).
    pub fn cross_triple(self) -> Option<&'static str> {
        match self {
            Platform::Linux64 => Some("x86_64-unknown-linux-gnu"),
            Platform::Win64 => Some("x86_64-pc-windows-gnu"),
            Platform::Darwin64 => None,
        }
    }

    /// The file cargo writes: `libweirsph.so`, `weirsph.dll`, `libweirsph.dylib`.
    pub fn cargo_file_name(self) -> String {
        let prefix = if self == Platform::Win64 { "" } else { "lib" };
        format!("{prefix}{MODEL_IDENTIFIER}.{}", self.extension())
    }

    /// Where its library is, given the target folder (`target/`): the
    /// host's in `release/`, another's in `<triple>/release/`.
    pub fn library_in(self, target_dir: &Path) -> PathBuf {
        let dir = match (Platform::host() == Some(self), self.cross_triple()) {
            (false, Some(triple)) => target_dir.join(triple).join("release"),
            _ => target_dir.join("release"),
        };
        dir.join(self.cargo_file_name())
    }

    /// What to run to build its library here.
    pub fn build_hint(self) -> String {
        if Platform::host() == Some(self) {
            return "build it with `cargo build --release`".into();
        }
        match self {
            Platform::Win64 => "install the toolchain with `rustup target add \
                 x86_64-pc-windows-gnu` and `apt-get install gcc-mingw-w64-x86-64` \
                 (or run tests/win64/setup.sh), then build it with `cargo build \
                 --release --lib --target x86_64-pc-windows-gnu` (or \
                 `WEIRSPH_PLATFORMS=linux64,win64 fmu/build.sh`)"
                .into(),
            Platform::Linux64 => "build it on Linux with `cargo build --release`, or \
                 `rustup target add x86_64-unknown-linux-gnu` and `cargo build --release \
                 --lib --target x86_64-unknown-linux-gnu`"
                .into(),
            Platform::Darwin64 => "macOS libraries cannot be linked off a Mac: on the \
                 Mac, build from source with `cargo build --release` and package with \
                 `weirsph fmu`"
                .into(),
        }
    }

    /// The magic bytes its library starts with (ELF, PE `MZ`, Mach-O 64).
    fn magic(self) -> &'static [u8] {
        match self {
            Platform::Linux64 => b"\x7fELF",
            Platform::Win64 => b"MZ",
            Platform::Darwin64 => b"\xcf\xfa\xed\xfe",
        }
    }
}

impl std::str::FromStr for Platform {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let s = s.trim();
        Platform::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Platform::ALL.iter().map(|p| p.name()).collect();
                format!("unknown platform `{s}` (one of: {})", names.join(", "))
            })
    }
}

/// The libraries for `platforms` under `target_dir`, each checked to be
/// there and to be its platform's weirsph library (else an error naming
/// the commands that build it). A platform named twice is packaged once.
pub fn binaries(platforms: &[Platform], target_dir: &Path) -> Result<Vec<Binary>> {
    let mut out: Vec<Binary> = Vec::new();
    for &p in platforms {
        if out.iter().any(|b| b.platform == p) {
            continue;
        }
        let path = p.library_in(target_dir);
        check_library(p, &path)?;
        out.push(Binary { platform: p, path });
    }
    if out.is_empty() {
        return Err(Error::Input("no platform to package".into()));
    }
    Ok(out)
}

/// The default platforms: the host's, and the others whose libraries
/// exist under `target_dir` (a library older than the host's is still
/// packaged, with a warning in the returned notes).
pub fn default_platforms(target_dir: &Path) -> (Vec<Platform>, Vec<String>) {
    let host = Platform::host().unwrap_or(Platform::Linux64);
    let host_lib = host.library_in(target_dir);
    let host_time = std::fs::metadata(&host_lib).and_then(|m| m.modified()).ok();
    let mut platforms = vec![host];
    let mut notes = Vec::new();
    for p in Platform::ALL.into_iter().filter(|&p| p != host) {
        let lib = p.library_in(target_dir);
        let Ok(time) = std::fs::metadata(&lib).and_then(|m| m.modified()) else {
            continue;
        };
        if host_time.is_some_and(|h| time < h) {
            notes.push(format!(
                "{} is older than {}: rebuild it ({})",
                lib.display(),
                host_lib.display(),
                p.build_hint()
            ));
        }
        platforms.push(p);
    }
    (platforms, notes)
}

/// The libraries `weirsph fmu --platforms LIST` packages (all of
/// [`default_platforms`] for an empty list, with its notes on stderr),
/// found in the target folder of the running executable.
pub fn for_cli(platforms: &[Platform]) -> Result<Vec<Binary>> {
    let host_lib = crate::fmu::package::default_cdylib()?;
    let target_dir = host_lib
        .parent()
        .and_then(Path::parent)
        .ok_or_else(|| Error::Io(format!("{}: no target folder", host_lib.display())))?;
    if !platforms.is_empty() {
        return binaries(platforms, target_dir);
    }
    let (platforms, notes) = default_platforms(target_dir);
    for n in notes {
        eprintln!("weirsph fmu: warning: {n}");
    }
    binaries(&platforms, target_dir)
}

/// Checks that `path` is a library of platform `p` exporting the FMI 2.0
/// functions; the error names what to run.
pub fn check_library(p: Platform, path: &Path) -> Result<Vec<u8>> {
    let bytes = std::fs::read(path).map_err(|e| {
        Error::Io(format!(
            "{} library {}: {e}; {}",
            p.name(),
            path.display(),
            p.build_hint()
        ))
    })?;
    if !bytes.starts_with(p.magic()) {
        return Err(Error::Io(format!(
            "{} is not a {} shared library; {}",
            path.display(),
            p.name(),
            p.build_hint()
        )));
    }
    let exported = bytes
        .windows(b"fmi2Instantiate".len())
        .any(|w| w == b"fmi2Instantiate");
    if !exported {
        return Err(Error::Io(format!(
            "{} does not export fmi2Instantiate: not the weirsph shared library",
            path.display()
        )));
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_paths_and_errors() {
        assert_eq!("win64".parse::<Platform>(), Ok(Platform::Win64));
        assert!("win32".parse::<Platform>().unwrap_err().contains("linux64"));
        assert_eq!(Platform::Win64.fmu_path(), "binaries/win64/weirsph.dll");
        let t = Path::new("t");
        assert_eq!(
            Platform::Win64.library_in(t),
            Path::new("t/x86_64-pc-windows-gnu/release/weirsph.dll")
        );
        if Platform::host() == Some(Platform::Linux64) {
            assert_eq!(
                Platform::Linux64.library_in(t),
                Path::new("t/release/libweirsph.so")
            );
        }
        let dir = std::env::temp_dir().join(format!("weirsph-plat-test-{}", std::process::id()));
        let e = binaries(&[Platform::Win64], &dir).unwrap_err().to_string();
        for hint in [
            "rustup target add x86_64-pc-windows-gnu",
            "apt-get install gcc-mingw-w64-x86-64",
            "cargo build --release --lib --target x86_64-pc-windows-gnu",
        ] {
            assert!(e.contains(hint), "{e}");
        }
        let dll = Platform::Win64.library_in(&dir);
        std::fs::create_dir_all(dll.parent().unwrap()).unwrap();
        std::fs::write(&dll, b"\x7fELF fmi2Instantiate").unwrap();
        let e = binaries(&[Platform::Win64], &dir).unwrap_err().to_string();
        assert!(e.contains("not a win64 shared library"), "{e}");
        std::fs::write(&dll, b"MZ fmi2Instantiate").unwrap();
        let b = binaries(&[Platform::Win64, Platform::Win64], &dir).unwrap();
        assert_eq!(b.len(), 1);
        assert!(default_platforms(&dir).0.contains(&Platform::Win64));
        assert!(binaries(&[], &dir).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}
