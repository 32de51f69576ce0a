//! The `weirsph` command line: `run | validate | bench | sweep | fmu`.
//!
//! Everything here is built into the binary only: the CLI ([`cli`]), the run
//! driver and its outputs ([`runner`], [`series`], [`weir_answer`]), the
//! studies ([`studies`]), the charts ([`plot`]) and the FMU packager
//! ([`fmu`]). The library crate (`src/lib.rs`) is the solver, the scene, the
//! simulation and the C/FMI shells; this binary uses it as any Rust user
//! would, through `weirsph::…`.
use std::process::ExitCode;

mod cli;
mod fmu;
mod plot;
mod runner;
mod series;
mod studies;
mod weir_answer;

#[cfg(test)]
mod tests;

fn main() -> ExitCode {
    cli::entry(std::env::args_os().skip(1))
}
