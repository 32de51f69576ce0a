//! Builds the FMU (`target/fmu/weirsph.fmu` by default) from the release
//! cdylib; a stand-in for `weirsph fmu [--out PATH]`, used by `fmu/build.sh`.
//!
//! ```text
//! cargo build --release
//! cargo run --release --example package_fmu -- [--out PATH] [--cdylib PATH]
//! ```
use std::path::PathBuf;
use std::process::ExitCode;
use weirsph::fmu_package::{build_fmu, default_cdylib, default_output};

fn main() -> ExitCode {
    let mut out = default_output();
    let mut cdylib = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match (a.as_str(), args.next()) {
            ("--out", Some(v)) => out = PathBuf::from(v),
            ("--cdylib", Some(v)) => cdylib = Some(PathBuf::from(v)),
            _ => {
                eprintln!("usage: package_fmu [--out PATH] [--cdylib PATH]");
                return ExitCode::FAILURE;
            }
        }
    }
    let result = cdylib
        .map_or_else(default_cdylib, Ok)
        .and_then(|lib| build_fmu(&out, &lib).map(|()| lib));
    match result {
        Ok(lib) => {
            println!("{} (from {})", out.display(), lib.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("package_fmu: {e}");
            ExitCode::FAILURE
        }
    }
}
