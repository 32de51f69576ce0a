//! Command-line verbs: `run | validate | bench | sweep | fmu`, parsed with
//! clap (derive): each verb takes only the flags it uses, values are typed
//! (`--threads 2.7` is refused), and `weirsph <verb> --help` describes the
//! verb.

use crate::runner::{self, RunOptions};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::ffi::OsString;
use std::path::PathBuf;
use std::process::ExitCode;
use weirsph::error::Result;
use weirsph::scene::Scene;

mod verbs;
use verbs::{bench, fmu, run, sweep, validate};

/// The command line.
#[derive(Debug, Parser)]
#[command(
    name = "weirsph",
    version,
    about = "2-D weakly-compressible SPH for free-surface flow over sharp-crested weirs",
    arg_required_else_help = true,
    after_help = "Built-in scenes: weir (default), tank, drain, weir-gate, \
                  weir-paper (case D on the paper's domain).\n\
                  `weirsph <verb> --help` lists the flags of a verb."
)]
struct Cli {
    #[command(subcommand)]
    verb: Verb,
}

#[derive(Debug, Subcommand)]
enum Verb {
    /// Run a scene and write series.csv, summary.json, figures and VTK
    /// snapshots (for a weir scene, print the weir's answer)
    Run(RunArgs),
    /// Run one of the paper's validation cases with its tables and figures
    Validate(ValidateArgs),
    /// Time a number of steps per case with 1 and N threads (bench.json)
    Bench(BenchArgs),
    /// Studies: accuracy against cost, rating curve, robustness, domain, stability
    Sweep(SweepArgs),
    /// Build the FMI 2.0 co-simulation FMU from the release shared library
    Fmu(FmuArgs),
}

/// A positive, finite number.
fn positive(s: &str) -> std::result::Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite() && *x > 0.0)
        .ok_or_else(|| "expected a positive number".to_string())
}

/// A finite number of at least 0.
fn non_negative(s: &str) -> std::result::Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite() && *x >= 0.0)
        .ok_or_else(|| "expected a number of at least 0".to_string())
}

/// A whole number of at least 1.
fn at_least_one<T: std::str::FromStr + PartialOrd + From<u8>>(
    s: &str,
) -> std::result::Result<T, String> {
    s.trim()
        .parse::<T>()
        .ok()
        .filter(|n| *n >= T::from(1))
        .ok_or_else(|| "expected a whole number of at least 1".to_string())
}

/// One benchmark case, `scene@H/dx`.
fn bench_case(s: &str) -> std::result::Result<(String, f64), String> {
    let (name, n) = s
        .trim()
        .split_once('@')
        .ok_or_else(|| "expected scene@H/dx, e.g. weir@40".to_string())?;
    Ok((name.to_string(), positive(n)?))
}

/// `--threads`: worker threads.
#[derive(Debug, Args)]
struct Threads {
    /// Worker threads [default: all cores]
    #[arg(long, value_name = "N", value_parser = at_least_one::<usize>, allow_negative_numbers = true)]
    threads: Option<usize>,
}

/// `--quiet`.
#[derive(Debug, Args)]
struct Quiet {
    /// No progress output
    #[arg(long)]
    quiet: bool,
}

#[derive(Debug, Args)]
struct RunArgs {
    /// Built-in scene name or a scene file (TOML)
    #[arg(value_name = "SCENE|FILE.toml", default_value = weirsph::scene::DEFAULT_SCENE)]
    scene: String,
    /// Output folder [default: out/<scene>]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Resolution: water depth over particle spacing
    #[arg(long, value_name = "N", value_parser = positive, allow_negative_numbers = true)]
    h_over_dx: Option<f64>,
    /// End time (s) instead of the scene's
    #[arg(long, value_name = "S", value_parser = positive, allow_negative_numbers = true)]
    t_end: Option<f64>,
    /// CFL number instead of the scene's
    #[arg(long, value_name = "C", value_parser = positive, allow_negative_numbers = true)]
    cfl: Option<f64>,
    /// Switch off the hydrostatic correction Π_ij of the density diffusion
    #[arg(long)]
    no_hydrostatic_correction: bool,
    /// Switch off the density diffusion
    #[arg(long)]
    no_density_diffusion: bool,
    #[command(flatten)]
    threads: Threads,
    /// VTK snapshots are always written; accepted for old scripts
    #[arg(long, hide = true)]
    snapshots: bool,
    #[command(flatten)]
    quiet: Quiet,
}

/// The paper's validation cases.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum Case {
    /// Case A: hydrostatic tank
    Tank,
    /// Case B: draining tank
    Drain,
    /// Case D: the weir, on the paper's domain
    Weir,
    /// Case C: the weir with a gate
    WeirGate,
}

impl Case {
    fn name(self) -> &'static str {
        match self {
            Case::Tank => "tank",
            Case::Drain => "drain",
            Case::Weir => "weir",
            Case::WeirGate => "weir-gate",
        }
    }
}

#[derive(Debug, Args)]
struct ValidateArgs {
    /// Validation case
    #[arg(value_enum, default_value_t = Case::Tank)]
    case: Case,
    /// Output folder [default: out/validate-<case>]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// One resolution instead of the paper's (water depth over spacing)
    #[arg(long, value_name = "N", value_parser = positive, allow_negative_numbers = true)]
    h_over_dx: Option<f64>,
    /// Shorter end time (s), for quick checks
    #[arg(long, value_name = "S", value_parser = positive, allow_negative_numbers = true)]
    t_end: Option<f64>,
    /// CFL number instead of the scene's
    #[arg(long, value_name = "C", value_parser = positive, allow_negative_numbers = true)]
    cfl: Option<f64>,
    /// Switch off the hydrostatic correction Π_ij (single-run cases: weir, weir-gate)
    #[arg(long)]
    no_hydrostatic_correction: bool,
    #[command(flatten)]
    threads: Threads,
    #[command(flatten)]
    quiet: Quiet,
}

#[derive(Debug, Args)]
struct BenchArgs {
    /// Steps timed per case and thread count [default: 200]
    #[arg(long, value_name = "N", value_parser = at_least_one::<u64>, allow_negative_numbers = true)]
    steps: Option<u64>,
    /// Cases as scene@H/dx, comma-separated
    /// [default: tank@60,weir-paper@20,weir-paper@40,weir-paper@80]
    #[arg(long, value_name = "SCENE@N,…", value_delimiter = ',', value_parser = bench_case, allow_negative_numbers = true)]
    cases: Option<Vec<(String, f64)>>,
    /// Time 1 and N threads [default: 1 and 2]
    #[arg(long, value_name = "N", value_parser = at_least_one::<usize>, allow_negative_numbers = true)]
    threads: Option<usize>,
    /// Output folder for bench.json [default: out/bench]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Time the steps from this simulated time (s) on, after running up to
    /// it untimed [default: 0, the scene's start]
    #[arg(long, value_name = "S", value_parser = non_negative, allow_negative_numbers = true)]
    from: Option<f64>,
    /// Time each case and thread count this many times, the thread counts
    /// alternated; rows report the least wall time and the median
    /// [default: 1]
    #[arg(long, value_name = "N", value_parser = at_least_one::<usize>, allow_negative_numbers = true)]
    repeat: Option<usize>,
}

#[derive(Debug, Args)]
struct SweepArgs {
    /// The study [default: tank]
    #[command(subcommand)]
    study: Option<Study>,
}

#[derive(Debug, Subcommand)]
enum Study {
    /// Accuracy against cost of case A (the tank) over a ladder of resolutions
    Tank(LadderArgs),
    /// Accuracy against cost of case B (the draining tank)
    Drain(LadderArgs),
    /// Accuracy against cost of case D (the weir)
    Weir(LadderArgs),
    /// The rating curve: Cd against h/w, each run until settled
    Heads(HeadsArgs),
    /// Robustness: steady runs and a flood wave, a step, dry-and-rewet through set_inflow
    Envelope(EnvelopeArgs),
    /// Case D on trimmed domains (means over the last 1 s)
    Domain(DomainArgs),
    /// The stability matrix (target/sweep/stability, 1 thread by default)
    Stability(StabilityArgs),
}

/// Output folder flag of a sweep.
#[derive(Debug, Args)]
struct SweepOut {
    /// Output folder [default: out/sweep-<study>]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct LadderArgs {
    /// Resolutions H/dx, comma-separated [default: 10,15,20,30,40]
    #[arg(long, value_name = "N,…", value_delimiter = ',', value_parser = positive, allow_negative_numbers = true)]
    ladder: Option<Vec<f64>>,
    /// End time (s) instead of the case's
    #[arg(long, value_name = "S", value_parser = positive, allow_negative_numbers = true)]
    t_end: Option<f64>,
    #[command(flatten)]
    threads: Threads,
    #[command(flatten)]
    out: SweepOut,
}

#[derive(Debug, Args)]
struct HeadsArgs {
    /// Heads h/w, comma-separated [default: 0.1,0.2,0.33,0.5,0.73,1.0]
    #[arg(long, value_name = "H,…", value_delimiter = ',', value_parser = positive, allow_negative_numbers = true)]
    heads: Option<Vec<f64>>,
    /// Resolutions H/dx, comma-separated [default: 10,20,40]
    #[arg(long, value_name = "N,…", value_delimiter = ',', value_parser = positive, allow_negative_numbers = true)]
    ladder: Option<Vec<f64>>,
    /// Longest run (s): each run stops when settled or at this time
    #[arg(long, value_name = "MAX", value_parser = positive, allow_negative_numbers = true, default_value_t = 20.0)]
    t_end: f64,
    #[command(flatten)]
    threads: Threads,
    #[command(flatten)]
    out: SweepOut,
    #[command(flatten)]
    quiet: Quiet,
}

#[derive(Debug, Args)]
struct EnvelopeArgs {
    /// Heads h/w, comma-separated [default: 0.1,0.2,0.33,0.5,0.73,1.0]
    #[arg(long, value_name = "H,…", value_delimiter = ',', value_parser = positive, allow_negative_numbers = true)]
    heads: Option<Vec<f64>>,
    /// Resolutions H/dx, comma-separated [default: 10,15,20,40]
    #[arg(long, value_name = "N,…", value_delimiter = ',', value_parser = positive, allow_negative_numbers = true)]
    ladder: Option<Vec<f64>>,
    /// Length (s) of the steady runs
    #[arg(long, value_name = "S", value_parser = positive, allow_negative_numbers = true, default_value_t = 30.0)]
    t_end: f64,
    /// Only the steady runs (no flood wave, step, dry-and-rewet)
    #[arg(long, conflicts_with = "unsteady_only")]
    steady_only: bool,
    /// Only the unsteady runs (flood wave, step, dry-and-rewet)
    #[arg(long)]
    unsteady_only: bool,
    #[command(flatten)]
    threads: Threads,
    #[command(flatten)]
    out: SweepOut,
    #[command(flatten)]
    quiet: Quiet,
}

#[derive(Debug, Args)]
struct DomainArgs {
    /// Resolution H/dx
    #[arg(long, value_name = "N", value_parser = positive, allow_negative_numbers = true, default_value_t = 20.0)]
    h_over_dx: f64,
    /// End time (s)
    #[arg(long, value_name = "S", value_parser = positive, allow_negative_numbers = true, default_value_t = 5.0)]
    t_end: f64,
    #[command(flatten)]
    threads: Threads,
    #[command(flatten)]
    out: SweepOut,
}

#[derive(Debug, Args)]
struct StabilityArgs {
    /// A shorter matrix, for quick checks
    #[arg(long)]
    quick: bool,
    /// End time (s) instead of each run's
    #[arg(long, value_name = "S", value_parser = positive, allow_negative_numbers = true)]
    t_end: Option<f64>,
    /// Worker threads
    #[arg(long, value_name = "N", value_parser = at_least_one::<usize>, allow_negative_numbers = true, default_value_t = 1)]
    threads: usize,
    /// Output folder
    #[arg(long, value_name = "DIR", default_value = "target/sweep/stability")]
    out: PathBuf,
}

#[derive(Debug, Args)]
struct FmuArgs {
    /// Where to write the FMU [default: target/fmu/weirsph.fmu, under CARGO_TARGET_DIR if set]
    #[arg(long, value_name = "PATH")]
    out: Option<PathBuf>,
    /// Platforms to package, e.g. linux64,win64 [default: this one and those whose libraries are built]
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    platforms: Vec<crate::fmu::platforms::Platform>,
}

fn execute(cli: Cli) -> Result<()> {
    match cli.verb {
        Verb::Run(a) => run(a),
        Verb::Validate(a) => validate(a),
        Verb::Bench(a) => bench(a),
        Verb::Sweep(a) => sweep(a),
        Verb::Fmu(a) => fmu(a),
    }
}

/// Parses `args` (without the program name).
fn parse<I, T>(args: I) -> std::result::Result<Cli, clap::Error>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    Cli::try_parse_from(
        std::iter::once(OsString::from("weirsph")).chain(args.into_iter().map(Into::into)),
    )
}

/// Whether a clap "error" is a requested help or version text.
fn is_help(e: &clap::Error) -> bool {
    matches!(
        e.kind(),
        clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion
    )
}

/// The binary: parses the command line (without the program name), runs
/// the verb and returns the exit code. `--help` and `--version` print on
/// stdout and exit 0; a command-line error prints clap's message with the
/// usage on stderr and exits 1, as does a failed run (`weirsph: <error>`).
pub fn entry<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    match parse(args) {
        Ok(cli) => match execute(cli) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("weirsph: {e}");
                ExitCode::FAILURE
            }
        },
        Err(e) => {
            // Printing help to a closed pipe is no error worth reporting.
            let _ = e.print();
            if is_help(&e) {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;
    use weirsph::Error;

    /// Parses and runs a command line (without the program name)
    /// in-process, as `entry` does: `--help` is `Ok`, a command-line error
    /// is [`Error::Input`] with clap's message.
    fn main(args: &[String]) -> Result<()> {
        match parse(args) {
            Ok(cli) => execute(cli),
            Err(e) if is_help(&e) => Ok(()),
            Err(e) => Err(Error::Input(e.render().to_string())),
        }
    }

    fn args(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn the_command_is_consistent() {
        Cli::command().debug_assert();
    }

    /// `bench --from 0` is the default said aloud, and is taken; a
    /// negative or non-finite time is not.
    #[test]
    fn bench_from_takes_zero_and_refuses_negative_times() {
        let from = |v: &str| match parse(["bench", "--from", v]).map(|c| c.verb) {
            Ok(Verb::Bench(b)) => Ok(b.from),
            Ok(_) => unreachable!("bench parses as bench"),
            Err(e) => Err(e.kind()),
        };
        assert_eq!(from("0"), Ok(Some(0.0)));
        assert_eq!(from("1.5"), Ok(Some(1.5)));
        for bad in ["-0.1", "inf", "NaN", "soon"] {
            assert_eq!(
                from(bad),
                Err(clap::error::ErrorKind::ValueValidation),
                "{bad}"
            );
        }
    }

    #[test]
    fn help_after_a_verb_prints_the_usage_and_runs_nothing() {
        let dir = std::env::temp_dir().join(format!("weirsph-help-{}", std::process::id()));
        let a = args(&["run", "--out", dir.to_str().unwrap(), "--help"]);
        assert!(main(&a).is_ok());
        assert!(!dir.exists(), "a run was started");
        let bad = args(&["run", "--bogus"]);
        assert!(matches!(main(&bad), Err(Error::Input(m)) if m.contains("--bogus")));
    }

    #[test]
    fn documented_forms_parse() {
        for line in [
            "run",
            "run tank --h-over-dx 60",
            "run --h-over-dx 40 --t-end 6",
            "run weir-paper --threads 2 --quiet --snapshots",
            "run examples/scenes/weir.toml --out x --cfl 1.2 --no-hydrostatic-correction --no-density-diffusion",
            "validate",
            "validate tank --h-over-dx 40",
            "validate drain --h-over-dx 80",
            "validate weir --h-over-dx 80 --cfl 1.35 --t-end 1 --threads 2 --quiet",
            "validate weir-gate --no-hydrostatic-correction --out d",
            "bench --steps 300",
            "bench --steps 300 --cases weir@40,tank@60 --threads 2 --out b",
            "sweep",
            "sweep tank --ladder 10,15,20,30,40",
            "sweep drain --t-end 1 --threads 2 --out s",
            "sweep weir --ladder 10,15,20,30,40",
            "sweep heads --ladder 10,20,40 --threads 1",
            "sweep heads --heads 0.1,0.2,0.33,0.5,0.73,1.0 --t-end 20 --out h --quiet",
            "sweep envelope --ladder 10,15,20,40 --threads 1",
            "sweep envelope --heads 0.2 --t-end 30 --steady-only",
            "sweep envelope --ladder 10,15,20,40 --unsteady-only --threads 1",
            "sweep domain --h-over-dx 20",
            "sweep domain --t-end 5 --out d --threads 2",
            "sweep stability --threads 1",
            "sweep stability --quick --t-end 1 --out s",
            "fmu",
            "fmu --out x.fmu",
            "fmu --platforms linux64,win64",
        ] {
            if let Err(e) = parse(line.split_whitespace()) {
                panic!("`{line}`: {e}");
            }
        }
    }

    #[test]
    fn values_are_typed() {
        let Verb::Bench(b) = parse(["bench", "--cases", "weir@40,tank@60"]).unwrap().verb else {
            panic!()
        };
        assert_eq!(
            b.cases.unwrap(),
            [("weir".to_string(), 40.0), ("tank".to_string(), 60.0)]
        );
        let Verb::Sweep(s) = parse(["sweep", "heads", "--ladder", "10, 20,40"])
            .unwrap()
            .verb
        else {
            panic!()
        };
        let Some(Study::Heads(h)) = s.study else {
            panic!()
        };
        assert_eq!(h.ladder.unwrap(), [10.0, 20.0, 40.0]);
        assert_eq!(h.t_end, 20.0);
        for bad in [
            "run --threads 2.7",
            "run --threads 0",
            "run --t-end -1",
            "run --threads -2",
            "run --cfl nan",
            "bench --steps 2.5",
            "bench --cases weir",
            "sweep heads --ladder 10,x",
            "validate bogus",
            "sweep bogus",
            "run --steady-only",
            "bench --quiet",
            "fmu --threads 2",
            "fmu --platforms linux64,win32",
            "sweep tank --heads 0.2",
            "sweep envelope --steady-only --unsteady-only",
        ] {
            assert!(parse(bad.split_whitespace()).is_err(), "{bad}");
        }
    }
}
