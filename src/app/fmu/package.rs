//! Packaging of the FMI 2.0 Co-Simulation FMU (`weirsph fmu`).
//!
//! The archive holds `modelDescription.xml` (generated from the variable
//! table, see [`weirsph::ffi::model_description`]), the crate's cdylib as
//! `binaries/<platform>/weirsph.<ext>`, the default scene as
//! `resources/scene.toml`, and `documentation/index.html` (from the
//! template `fmu/documentation.html` and the same variable table).

use crate::fmu::platforms::{check_library, Binary};
use crate::fmu::zip::ZipWriter;
use std::path::{Path, PathBuf};
use weirsph::error::{Error, Result};
use weirsph::ffi::model_description::{guid, model_description_xml, variables_html_table};
use weirsph::ffi::{default_scene, default_scene_name, MODEL_IDENTIFIER};

const DOC_TEMPLATE: &str = include_str!("../../../fmu/documentation.html");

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
/// library `cdylib` of this build's platform (the crate's `cdylib`, e.g.
/// `target/release/libweirsph.so`; build it with `cargo build --release`).
#[cfg(test)]
pub fn build_fmu(out: &Path, cdylib: &Path) -> Result<()> {
    let host = crate::fmu::platforms::Platform::host()
        .ok_or_else(|| Error::Io(format!("{}: no FMI platform for this build", platform().0)))?;
    build_fmu_for(
        out,
        &[Binary {
            platform: host,
            path: cdylib.to_path_buf(),
        }],
    )
}

/// Builds the FMU at `out` with one library per platform, each checked
/// ([`crate::fmu::platforms::check_library`]); nothing is written if one
/// is missing or wrong.
pub fn build_fmu_for(out: &Path, binaries: &[Binary]) -> Result<()> {
    let mut libs = Vec::new();
    for b in binaries {
        libs.push((b.platform, check_library(b.platform, &b.path)?));
    }
    let mut z = ZipWriter::new();
    z.add_file("modelDescription.xml", model_description_xml()?.as_bytes());
    z.add_dir("binaries");
    for (plat, lib) in &libs {
        z.add_dir(&format!("binaries/{}", plat.name()));
        z.add_file(&plat.fmu_path(), lib);
    }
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

/// Builds the FMI 3.0 Co-Simulation FMU at `out` from the same libraries
/// (each exports both `fmi2*` and `fmi3*`): the FMI 3.0
/// `modelDescription.xml` ([`weirsph::ffi::fmi3::model_description`]), each
/// library as `binaries/<tuple>/weirsph.<ext>` (the FMI 3.0 platform tuple,
/// e.g. `x86_64-linux`, `x86_64-windows`) and `resources/scene.toml`.
pub fn build_fmu3_for(out: &Path, binaries: &[Binary]) -> Result<()> {
    use weirsph::ffi::fmi3::model_description::model_description_xml as xml3;
    let mut z = ZipWriter::new();
    z.add_file("modelDescription.xml", xml3()?.as_bytes());
    z.add_dir("binaries");
    for b in binaries {
        let lib =
            std::fs::read(&b.path).map_err(|e| Error::Io(format!("{}: {e}", b.path.display())))?;
        let symbol = b"fmi3InstantiateCoSimulation";
        if !lib.windows(symbol.len()).any(|w| w == symbol) {
            return Err(Error::Io(format!(
                "{} does not export fmi3InstantiateCoSimulation",
                b.path.display()
            )));
        }
        let tuple = b.platform.fmi3_tuple();
        z.add_dir(&format!("binaries/{tuple}"));
        z.add_file(
            &format!(
                "binaries/{tuple}/{MODEL_IDENTIFIER}.{}",
                b.platform.extension()
            ),
            &lib,
        );
    }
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

/// [`build_fmu3_for`] this build's platform only (the tests' shorthand).
#[cfg(test)]
pub fn build_fmu3(out: &Path, cdylib: &Path) -> Result<()> {
    let host = crate::fmu::platforms::Platform::host()
        .ok_or_else(|| Error::Io(format!("{}: no FMI platform for this build", platform().0)))?;
    build_fmu3_for(
        out,
        &[Binary {
            platform: host,
            path: cdylib.to_path_buf(),
        }],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmu::platforms::Platform;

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
        let dll = dir.join("fake.dll");
        std::fs::write(&dll, b"MZ...fmi2Instantiate...").unwrap();
        let both = [
            Binary {
                platform: Platform::Linux64,
                path: fake.clone(),
            },
            Binary {
                platform: Platform::Win64,
                path: dll.clone(),
            },
        ];
        build_fmu_for(&out, &both).unwrap();
        let text = String::from_utf8_lossy(&std::fs::read(&out).unwrap()).into_owned();
        assert!(text.contains("binaries/linux64/weirsph.so"));
        assert!(text.contains("binaries/win64/weirsph.dll"));
        let swapped = [Binary {
            platform: Platform::Win64,
            path: fake.clone(),
        }];
        assert!(
            build_fmu_for(&out, &swapped).is_err(),
            "an ELF file is no dll"
        );
        assert!(String::from_utf8_lossy(&std::fs::read(&out).unwrap()).contains("win64"));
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
