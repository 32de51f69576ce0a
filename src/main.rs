//! The `weirsph` command line.
use std::process::ExitCode;

fn main() -> ExitCode {
    weirsph::cli::entry(std::env::args_os().skip(1))
}
