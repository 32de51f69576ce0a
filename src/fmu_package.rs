//! Packaging of the FMI 2.0 Co-Simulation FMU (`weirsph fmu`).
//!
//! The archive holds `modelDescription.xml` (generated from the variable
//! table, see [`crate::ffi::model_description`]), the crate's cdylib as
//! `binaries/<platform>/weirsph.<ext>`, the default scene as
//! `resources/scene.toml`, and `documentation/index.html` (from the
//! template `fmu/documentation.html` and the same variable table).

use crate::error::{Error, Result};
use crate::ffi::model_description::{guid, model_description_xml, variables_html_table};
use crate::ffi::{default_scene, default_scene_name, MODEL_IDENTIFIER};
use crate::io::zip::ZipWriter;
use std::path::{Path, PathBuf};

const DOC_TEMPLATE: &str = include_str!("../fmu/documentation.html");

/// FMI platform folder and shared-library extension of this build.
pub fn platform() -> (&'static str, &'static str) {
    if cfg!(target_os = "windows") {
        (
            if cfg!(target_pointer_width = "64") {
                "win64"
            } else {
                "win32"
            },
            "dll",
        )
    } else if cfg!(target_os = "macos") {
        ("darwin64", "dylib")
    } else if cfg!(target_pointer_width = "64") {
        ("linux64", "so")
    } else {
        ("linux32", "so")
    }
}

/// Where `weirsph fmu` writes by default: `target/fmu/weirsph.fmu` (under
/// `CARGO_TARGET_DIR` if set).
pub fn default_output() -> PathBuf {
    let target =
        std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| PathBuf::from("target"), PathBuf::from);
    target.join("fmu").join(format!("{MODEL_IDENTIFIER}.fmu"))
}

/// The cdylib next to the running executable (`target/release/libweirsph.so`
/// for `target/release/weirsph` and for `target/release/examples/*`).
pub fn default_cdylib() -> Result<PathBuf> {
    let exe = std::env::current_exe()?;
    let mut dir = exe
        .parent()
        .ok_or_else(|| Error::Io("executable has no folder".into()))?
        .to_path_buf();
    if matches!(
        dir.file_name().and_then(|n| n.to_str()),
        Some("examples" | "deps")
    ) {
        dir.pop();
    }
    let (_, ext) = platform();
    let prefix = if cfg!(target_os = "windows") {
        ""
    } else {
        "lib"
    };
    Ok(dir.join(format!("{prefix}{MODEL_IDENTIFIER}.{ext}")))
}

/// `documentation/index.html`.
pub fn documentation_html() -> Result<String> {
    Ok(DOC_TEMPLATE
        .replace("{{VERSION}}", env!("CARGO_PKG_VERSION"))
        .replace("{{GUID}}", &guid()?)
        .replace("{{DEFAULT_SCENE}}", default_scene_name())
        .replace("{{VARIABLES}}", &variables_html_table()?))
}

/// Builds the FMU at `out` (parent folders are created) from the shared
/// library `cdylib` (the crate's `cdylib`, e.g. `target/release/libweirsph.so`;
/// build it with `cargo build --release`).
pub fn build_fmu(out: &Path, cdylib: &Path) -> Result<()> {
    let lib = std::fs::read(cdylib).map_err(|e| {
        Error::Io(format!(
            "{}: {e} (build the shared library first: cargo build --release)",
            cdylib.display()
        ))
    })?;
    let exported = lib
        .windows(b"fmi2Instantiate".len())
        .any(|w| w == b"fmi2Instantiate");
    if !exported {
        return Err(Error::Io(format!(
            "{} does not export fmi2Instantiate: not the weirsph shared library",
            cdylib.display()
        )));
    }
    let (plat, ext) = platform();
    let mut z = ZipWriter::new();
    z.add_file("modelDescription.xml", model_description_xml()?.as_bytes());
    z.add_dir("binaries");
    z.add_dir(&format!("binaries/{plat}"));
    z.add_file(&format!("binaries/{plat}/{MODEL_IDENTIFIER}.{ext}"), &lib);
    z.add_dir("resources");
    z.add_file(
        "resources/scene.toml",
        default_scene()?.to_toml_string().as_bytes(),
    );
    z.add_dir("documentation");
    z.add_file("documentation/index.html", documentation_html()?.as_bytes());
    let bytes = z.finish();
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io(format!("{}: {e}", dir.display())))?;
    }
    let tmp = out.with_extension("fmu.partial");
    std::fs::write(&tmp, &bytes).map_err(|e| Error::Io(format!("{}: {e}", tmp.display())))?;
    std::fs::rename(&tmp, out).map_err(|e| Error::Io(format!("{}: {e}", out.display())))?;
    Ok(())
}

/// The FMI 3.0 FMU beside an FMI 2.0 one: `x.fmu` → `x-fmi3.fmu`.
pub fn fmi3_output(fmi2_out: &Path) -> PathBuf {
    let stem = fmi2_out
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(MODEL_IDENTIFIER);
    fmi2_out.with_file_name(format!("{stem}-fmi3.fmu"))
}

/// Builds the FMI 3.0 Co-Simulation FMU at `out` from the same cdylib
/// (it exports both `fmi2*` and `fmi3*`): the FMI 3.0
/// `modelDescription.xml` ([`crate::ffi::fmi3::model_description`]), the
/// library as `binaries/<arch>-<os>/weirsph.<ext>` (FMI 3.0 platform
/// tuple, e.g. `x86_64-linux`) and `resources/scene.toml`.
pub fn build_fmu3(out: &Path, cdylib: &Path) -> Result<()> {
    use crate::ffi::fmi3::model_description::model_description_xml as xml3;
    let lib = std::fs::read(cdylib).map_err(|e| Error::Io(format!("{}: {e}", cdylib.display())))?;
    let symbol = b"fmi3InstantiateCoSimulation";
    if !lib.windows(symbol.len()).any(|w| w == symbol) {
        return Err(Error::Io(format!(
            "{} does not export fmi3InstantiateCoSimulation",
            cdylib.display()
        )));
    }
    let (_, ext) = platform();
    let os = match std::env::consts::OS {
        "macos" => "darwin",
        os => os,
    };
    let tuple = format!("{}-{os}", std::env::consts::ARCH);
    let mut z = ZipWriter::new();
    z.add_file("modelDescription.xml", xml3()?.as_bytes());
    z.add_dir("binaries");
    z.add_dir(&format!("binaries/{tuple}"));
    z.add_file(&format!("binaries/{tuple}/{MODEL_IDENTIFIER}.{ext}"), &lib);
    z.add_dir("resources");
    z.add_file(
        "resources/scene.toml",
        default_scene()?.to_toml_string().as_bytes(),
    );
    let bytes = z.finish();
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io(format!("{}: {e}", dir.display())))?;
    }
    std::fs::write(out, &bytes).map_err(|e| Error::Io(format!("{}: {e}", out.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packages_a_library_and_rejects_others() {
        let dir = std::env::temp_dir().join(format!("weirsph-fmu-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fake = dir.join("libfake.so");
        std::fs::write(&fake, b"\x7fELF...fmi2Instantiate...").unwrap();
        let out = dir.join("sub/x.fmu");
        build_fmu(&out, &fake).unwrap();
        let bytes = std::fs::read(&out).unwrap();
        assert_eq!(&bytes[..4], b"PK\x03\x04");
        let text = String::from_utf8_lossy(&bytes);
        for name in [
            "modelDescription.xml",
            "resources/scene.toml",
            "documentation/index.html",
        ] {
            assert!(text.contains(name), "{name}");
        }
        std::fs::write(&fake, b"nothing").unwrap();
        assert!(build_fmu(&out, &fake).is_err());
        assert!(build_fmu(&out, &dir.join("missing.so")).is_err());
        assert!(!documentation_html().unwrap().contains("{{"));
        // FMI 3.0: needs the fmi3 symbols; the FMI 3.0 platform tuple.
        let out3 = fmi3_output(&out);
        assert_eq!(out3.file_name().unwrap(), "x-fmi3.fmu");
        std::fs::write(&fake, b"\x7fELF...fmi2Instantiate...").unwrap();
        assert!(build_fmu3(&out3, &fake).is_err());
        std::fs::write(&fake, b"\x7fELF...fmi3InstantiateCoSimulation...").unwrap();
        build_fmu3(&out3, &fake).unwrap();
        let text = String::from_utf8_lossy(&std::fs::read(&out3).unwrap()).into_owned();
        assert!(text.contains("modelDescription.xml"));
        assert!(text.contains(&format!("binaries/{}-", std::env::consts::ARCH)));
        std::fs::remove_dir_all(&dir).ok();
    }
}
