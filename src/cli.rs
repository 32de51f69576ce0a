//! Command-line verbs: `run | validate | bench | sweep | fmu`.

use crate::error::{Error, Result};
use crate::runner::{self, RunOptions};
use crate::scene::Scene;
use std::path::PathBuf;

const USAGE: &str = "usage: weirsph <verb> [args]
  run <scene|file.toml> [--out DIR] [--h-over-dx N] [--t-end S] [--no-hydrostatic-correction]
                        [--no-density-diffusion] [--cfl C] [--threads N] [--snapshots] [--quiet]
  bench [--steps N] [--cases tank@60,weir@40,…] [--threads N] [--out DIR]
  sweep <tank|drain|weir> [--ladder 10,15,20] [--t-end S] [--out DIR]
  sweep heads [--heads 0.1,0.2,0.33,0.5,0.73,1.0] [--ladder 10,20,40] [--t-end MAX] [--threads N] [--out DIR]
                          the rating curve: each run until settled (default t-end 20 s at most)
  sweep envelope [--heads 0.1,0.2,0.33,0.5,0.73,1.0] [--ladder 10,15,20,40] [--t-end 30] [--steady-only | --unsteady-only]
                          robustness: steady runs and a flood wave, a step, dry-and-rewet through set_inflow
  sweep domain [--h-over-dx 20] [--t-end 5] [--out DIR]   case D on trimmed domains (means over the last 1 s)
  sweep stability [--quick] [--t-end S] [--threads N] [--out DIR]   (default 1 thread, target/sweep/stability)
  fmu [--out PATH]        build the FMI 2.0 co-simulation FMU (default target/fmu/weirsph.fmu)
  validate <tank|drain|weir|weir-gate> [--out DIR] [--h-over-dx N] [--t-end S] [--cfl C] [--threads N]
built-in scenes: weir (default), tank, drain, weir-gate, weir-paper (case D on the paper's domain)";

/// Parsed common flags.
#[derive(Default)]
struct Flags {
    positional: Vec<String>,
    out: Option<PathBuf>,
    h_over_dx: Option<f64>,
    t_end: Option<f64>,
    no_corr: bool,
    no_diff: bool,
    threads: Option<usize>,
    snapshots: bool,
    quiet: bool,
    steps: Option<u64>,
    cases: Option<String>,
    ladder: Option<String>,
    heads: Option<String>,
    cfl: Option<f64>,
    quick: bool,
    steady_only: bool,
    unsteady_only: bool,
}

fn parse(args: &[String]) -> Result<Flags> {
    let mut f = Flags::default();
    let mut it = args.iter();
    let num = |name: &str, v: Option<&String>| -> Result<f64> {
        let v = v.ok_or_else(|| Error::Input(format!("{name} needs a value")))?;
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && *x > 0.0)
            .ok_or_else(|| Error::Input(format!("{name}: `{v}` is not a positive number")))
    };
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => {
                f.out =
                    Some(PathBuf::from(it.next().ok_or_else(|| {
                        Error::Input("--out needs a folder".into())
                    })?))
            }
            "--h-over-dx" => f.h_over_dx = Some(num("--h-over-dx", it.next())?),
            "--t-end" => f.t_end = Some(num("--t-end", it.next())?),
            "--cfl" => f.cfl = Some(num("--cfl", it.next())?),
            "--threads" => f.threads = Some(num("--threads", it.next())? as usize),
            "--no-hydrostatic-correction" => f.no_corr = true,
            "--no-density-diffusion" => f.no_diff = true,
            "--snapshots" => f.snapshots = true,
            "--quiet" => f.quiet = true,
            "--quick" => f.quick = true,
            "--steady-only" => f.steady_only = true,
            "--unsteady-only" => f.unsteady_only = true,
            "--ladder" => {
                f.ladder = Some(
                    it.next()
                        .ok_or_else(|| {
                            Error::Input("--ladder needs H/dx values, e.g. 10,20,40".into())
                        })?
                        .clone(),
                )
            }
            "--heads" => {
                f.heads = Some(
                    it.next()
                        .ok_or_else(|| {
                            Error::Input("--heads needs h/w values, e.g. 0.2,0.5".into())
                        })?
                        .clone(),
                )
            }
            "--steps" => f.steps = Some(num("--steps", it.next())? as u64),
            "--cases" => {
                f.cases = Some(
                    it.next()
                        .ok_or_else(|| Error::Input("--cases needs scene@H/dx,…".into()))?
                        .clone(),
                )
            }
            s if s.starts_with("--") => {
                return Err(Error::Input(format!("unknown flag {s}\n{USAGE}")))
            }
            s => f.positional.push(s.to_string()),
        }
    }
    Ok(f)
}

fn apply(scene: &mut Scene, f: &Flags) -> Result<()> {
    if let Some(n) = f.h_over_dx {
        scene.set_h_over_dx(n)?;
    }
    if let Some(t) = f.t_end {
        scene.set_t_end(t)?;
    }
    if f.no_corr {
        scene.scheme.hydrostatic_correction = false;
    }
    if f.no_diff {
        scene.scheme.density_diffusion = false;
    }
    if let Some(c) = f.cfl {
        scene.scheme.cfl = c;
        scene.validate()?;
    }
    Ok(())
}

/// `sweep stability`: the stability matrix, then a one-line summary per outcome group.
fn stability(f: &Flags) -> Result<()> {
    let o = crate::stability::StudyOptions {
        out: f
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("target/sweep/stability")),
        threads: f.threads.unwrap_or(1),
        t_end: f.t_end,
        quick: f.quick,
    };
    let rows = crate::stability::run(&o)?;
    for g in ["accurate", "inaccurate", "failed", "rejected"] {
        let n = rows.iter().filter(|r| r.outcome.group() == g).count();
        println!("{g}: {n}");
    }
    eprintln!("stability outputs in {}", o.out.display());
    Ok(())
}

/// A comma-separated list of positive numbers.
fn list(flag: &str, v: &str) -> Result<Vec<f64>> {
    v.split(',')
        .map(|x| {
            x.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0)
                .ok_or_else(|| Error::Input(format!("{flag}: `{x}` is not a positive number")))
        })
        .collect()
}

/// `sweep envelope`: the robustness matrix.
fn envelope(f: &Flags) -> Result<()> {
    if f.steady_only && f.unsteady_only {
        return Err(Error::Input(
            "--steady-only and --unsteady-only leave nothing to run".into(),
        ));
    }
    let o = crate::envelope::EnvelopeOptions {
        heads: match &f.heads {
            Some(h) => list("--heads", h)?,
            None => crate::rating_curve::DEFAULT_HEADS.to_vec(),
        },
        ladder: match &f.ladder {
            Some(l) => list("--ladder", l)?,
            None => vec![10.0, 15.0, 20.0, 40.0],
        },
        t_steady: f.t_end.unwrap_or(30.0),
        steady: !f.unsteady_only,
        unsteady: !f.steady_only,
        out: f
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out/sweep-envelope")),
        threads: f.threads,
        progress: !f.quiet,
    };
    let rows = crate::envelope::run(&o)?;
    let stopped = rows.iter().filter(|r| r.failure.is_some()).count();
    println!("{} runs, {} stopped", rows.len(), stopped);
    print!("{}", crate::envelope::table(&rows, &o));
    eprintln!("sweep outputs in {}", o.out.display());
    Ok(())
}

/// `sweep heads`: the rating curve.
fn heads(f: &Flags, ladder: Vec<f64>) -> Result<()> {
    let o = crate::rating_curve::HeadsOptions {
        heads: match &f.heads {
            Some(h) => list("--heads", h)?,
            None => crate::rating_curve::DEFAULT_HEADS.to_vec(),
        },
        ladder,
        t_max: f.t_end.unwrap_or(20.0),
        out: f
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out/sweep-heads")),
        threads: f.threads,
        progress: !f.quiet,
    };
    let rows = crate::rating_curve::run(&o)?;
    for r in &rows {
        println!(
            "h/w={} H/dx={} head={:.4} q={:.4} Cd={:.4} (12)={:.4} err={:+.2}% settled={} t={:.1}s wall={:.1}s {}",
            r.h_over_w,
            r.h_over_dx,
            r.answer.head,
            r.answer.discharge,
            r.answer.cd,
            r.answer.cd_law,
            100.0 * r.answer.cd_error,
            r.answer.settled,
            r.t_end,
            r.wall_s,
            r.failure.clone().unwrap_or_default()
        );
    }
    eprintln!("sweep outputs in {}", o.out.display());
    Ok(())
}

/// Entry point of the binary.
pub fn main(args: &[String]) -> Result<()> {
    let Some(verb) = args.first() else {
        return Err(Error::Input(USAGE.to_string()));
    };
    // `weirsph <verb> --help` prints the usage, as `weirsph help` does.
    if args[1..].iter().any(|a| a == "--help" || a == "-h") {
        println!("{USAGE}");
        return Ok(());
    }
    let f = parse(&args[1..])?;
    match verb.as_str() {
        "run" => {
            let name = f
                .positional
                .first()
                .map(String::as_str)
                .unwrap_or(crate::scene::DEFAULT_SCENE);
            let mut scene = Scene::load(name)?;
            apply(&mut scene, &f)?;
            let out = f
                .out
                .clone()
                .unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
            let opts = RunOptions {
                out: Some(out.clone()),
                progress: !f.quiet,
                threads: f.threads,
                snapshots: true,
            };
            let (s, _) = runner::run(scene, &opts)?;
            println!("{}", serde_json::to_string_pretty(&s).unwrap_or_default());
            eprintln!("outputs in {}", out.display());
            if let Some(w) = &s.weir {
                eprintln!("{w}");
            }
            match s.stop {
                Some(e) => Err(e),
                None => Ok(()),
            }
        }
        "validate" => {
            let case = f.positional.first().map(String::as_str).unwrap_or("tank");
            let out = f
                .out
                .clone()
                .unwrap_or_else(|| PathBuf::from("out").join(format!("validate-{case}")));
            let opts = crate::validate::ValidateOptions {
                out: out.clone(),
                h_over_dx: f.h_over_dx.map(|n| vec![n]),
                threads: f.threads,
                t_end: f.t_end,
                progress: !f.quiet,
                correction: !f.no_corr,
                cfl: f.cfl,
            };
            match case {
                "tank" => {
                    let rows = crate::validate::tank(&opts)?;
                    crate::validate::tank_final_states(rows[0].h_over_dx, f.t_end, &out)?;
                }
                "drain" => {
                    crate::validate::drain(&opts)?;
                }
                "weir" => {
                    crate::validate::weir(&opts)?;
                }
                "weir-gate" => {
                    crate::validate::weir_gate(&opts)?;
                }
                other => {
                    return Err(Error::Input(format!(
                        "unknown validation case `{other}` (cases: tank, drain, weir, weir-gate)"
                    )))
                }
            }
            eprintln!("validation outputs in {}", out.display());
            Ok(())
        }
        "bench" => {
            let mut o = crate::bench::BenchOptions::default();
            if let Some(out) = &f.out {
                o.out = out.clone();
            }
            if let Some(n) = f.steps {
                o.steps = n;
            }
            if let Some(c) = &f.cases {
                o.cases = crate::bench::parse_cases(c)?;
            }
            if let Some(t) = f.threads {
                o.threads = vec![1, t];
                o.threads.dedup();
            }
            crate::bench::run(&o)?;
            eprintln!("bench outputs in {}", o.out.display());
            Ok(())
        }
        "sweep" => {
            let case = f
                .positional
                .first()
                .cloned()
                .unwrap_or_else(|| "tank".into());
            if case == "domain" {
                let o = crate::domain_study::DomainOptions {
                    h_over_dx: f.h_over_dx.unwrap_or(20.0),
                    t_end: f.t_end.unwrap_or(5.0),
                    window: 1.0,
                    out: f
                        .out
                        .clone()
                        .unwrap_or_else(|| PathBuf::from("out/sweep-domain")),
                    threads: f.threads,
                };
                crate::domain_study::run(&Scene::builtin(crate::scene::PAPER_WEIR)?, &o)?;
                eprintln!("sweep outputs in {}", o.out.display());
                return Ok(());
            }
            if case == "stability" {
                return stability(&f);
            }
            let ladder = match &f.ladder {
                Some(l) => list("--ladder", l)?,
                None if case == "heads" => crate::rating_curve::DEFAULT_LADDER.to_vec(),
                None => crate::sweep::default_ladder(&case),
            };
            if case == "heads" {
                return heads(&f, ladder);
            }
            if case == "envelope" {
                return envelope(&f);
            }
            let o = crate::sweep::SweepOptions {
                out: f
                    .out
                    .clone()
                    .unwrap_or_else(|| PathBuf::from("out").join(format!("sweep-{case}"))),
                case,
                ladder,
                t_end: f.t_end,
                threads: f.threads,
            };
            let rows = crate::sweep::run(&o)?;
            for r in rows {
                println!(
                    "{} H/dx={} Pi={} error={:.4e} error2={:.4e} wall={:.1}s {}",
                    r.case,
                    r.h_over_dx,
                    r.hydrostatic_correction,
                    r.error,
                    r.error2,
                    r.wall_s,
                    r.failure.unwrap_or_default()
                );
            }
            eprintln!("sweep outputs in {}", o.out.display());
            Ok(())
        }
        "fmu" => {
            let out = f
                .out
                .clone()
                .unwrap_or_else(crate::fmu_package::default_output);
            let lib = crate::fmu_package::default_cdylib()?;
            crate::fmu_package::build_fmu(&out, &lib)?;
            println!("{}", out.display());
            Ok(())
        }
        "help" | "--help" | "-h" => {
            println!("{USAGE}");
            Ok(())
        }
        v => Err(Error::Input(format!("unknown verb `{v}`\n{USAGE}"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn help_after_a_verb_prints_the_usage_and_runs_nothing() {
        let dir = std::env::temp_dir().join(format!("weirsph-help-{}", std::process::id()));
        let args: Vec<String> = ["run", "--out", dir.to_str().unwrap(), "--help"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert!(main(&args).is_ok());
        assert!(!dir.exists(), "a run was started");
        let bad: Vec<String> = ["run", "--bogus"].iter().map(|s| s.to_string()).collect();
        assert!(matches!(main(&bad), Err(Error::Input(m)) if m.contains("--bogus")));
    }
}
