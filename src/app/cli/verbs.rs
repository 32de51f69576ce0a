//! What each verb does with its parsed arguments ([`super::Verb`]).

use super::*;

/// `--out` or `default`.
fn out_or(out: &Option<PathBuf>, default: impl FnOnce() -> PathBuf) -> PathBuf {
    out.clone().unwrap_or_else(default)
}

pub(super) fn run(a: RunArgs) -> Result<()> {
    let mut scene = Scene::load(&a.scene)?;
    if let Some(n) = a.h_over_dx {
        scene.set_h_over_dx(n)?;
    }
    if let Some(t) = a.t_end {
        scene.set_t_end(t)?;
    }
    if a.no_hydrostatic_correction {
        scene.scheme.hydrostatic_correction = false;
    }
    if a.no_density_diffusion {
        scene.scheme.density_diffusion = false;
    }
    if let Some(c) = a.cfl {
        scene.scheme.cfl = c;
        scene.validate()?;
    }
    let out = out_or(&a.out, || PathBuf::from("out").join(&scene.name));
    let opts = RunOptions {
        out: Some(out.clone()),
        progress: !a.quiet.quiet,
        threads: a.threads.threads,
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

pub(super) fn validate(a: ValidateArgs) -> Result<()> {
    let case = a.case.name();
    let out = out_or(&a.out, || {
        PathBuf::from("out").join(format!("validate-{case}"))
    });
    let opts = crate::studies::validate::ValidateOptions {
        out: out.clone(),
        h_over_dx: a.h_over_dx.map(|n| vec![n]),
        threads: a.threads.threads,
        t_end: a.t_end,
        progress: !a.quiet.quiet,
        correction: !a.no_hydrostatic_correction,
        cfl: a.cfl,
    };
    match a.case {
        Case::Tank => {
            let rows = crate::studies::validate::tank(&opts)?;
            crate::studies::validate::tank_final_states(rows[0].h_over_dx, a.t_end, &out)?;
        }
        Case::Drain => {
            crate::studies::validate::drain(&opts)?;
        }
        Case::Weir => {
            crate::studies::validate::weir(&opts)?;
        }
        Case::WeirGate => {
            crate::studies::validate::weir_gate(&opts)?;
        }
    }
    eprintln!("validation outputs in {}", out.display());
    Ok(())
}

pub(super) fn bench(a: BenchArgs) -> Result<()> {
    let mut o = crate::studies::bench::BenchOptions::default();
    if let Some(out) = a.out {
        o.out = out;
    }
    if let Some(n) = a.steps {
        o.steps = n;
    }
    if let Some(c) = a.cases {
        o.cases = c;
    }
    if let Some(t) = a.threads {
        o.threads = vec![1, t];
        o.threads.dedup();
    }
    if let Some(t) = a.from {
        o.from = t;
    }
    if let Some(r) = a.repeat {
        o.repeat = r;
    }
    crate::studies::bench::run(&o)?;
    eprintln!("bench outputs in {}", o.out.display());
    Ok(())
}

/// `sweep tank|drain|weir`: accuracy against cost.
fn ladder_sweep(case: &str, a: LadderArgs) -> Result<()> {
    let o = crate::studies::sweep::SweepOptions {
        out: out_or(&a.out.out, || {
            PathBuf::from("out").join(format!("sweep-{case}"))
        }),
        case: case.to_string(),
        ladder: a
            .ladder
            .unwrap_or_else(|| crate::studies::sweep::default_ladder(case)),
        t_end: a.t_end,
        threads: a.threads.threads,
    };
    let rows = crate::studies::sweep::run(&o)?;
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

/// `sweep heads`: the rating curve.
pub(super) fn heads(a: HeadsArgs) -> Result<()> {
    let o = crate::studies::rating_curve::HeadsOptions {
        heads: a
            .heads
            .unwrap_or_else(|| crate::studies::rating_curve::DEFAULT_HEADS.to_vec()),
        ladder: a
            .ladder
            .unwrap_or_else(|| crate::studies::rating_curve::DEFAULT_LADDER.to_vec()),
        t_max: a.t_end,
        out: out_or(&a.out.out, || PathBuf::from("out/sweep-heads")),
        threads: a.threads.threads,
        progress: !a.quiet.quiet,
    };
    let rows = crate::studies::rating_curve::run(&o)?;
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

/// `sweep envelope`: the robustness matrix.
pub(super) fn envelope(a: EnvelopeArgs) -> Result<()> {
    let o = crate::studies::envelope::EnvelopeOptions {
        heads: a
            .heads
            .unwrap_or_else(|| crate::studies::rating_curve::DEFAULT_HEADS.to_vec()),
        ladder: a.ladder.unwrap_or_else(|| vec![10.0, 15.0, 20.0, 40.0]),
        t_steady: a.t_end,
        steady: !a.unsteady_only,
        unsteady: !a.steady_only,
        out: out_or(&a.out.out, || PathBuf::from("out/sweep-envelope")),
        threads: a.threads.threads,
        progress: !a.quiet.quiet,
    };
    let rows = crate::studies::envelope::run(&o)?;
    let stopped = rows.iter().filter(|r| r.failure.is_some()).count();
    println!("{} runs, {} stopped", rows.len(), stopped);
    print!("{}", crate::studies::envelope::table(&rows, &o));
    eprintln!("sweep outputs in {}", o.out.display());
    Ok(())
}

/// `sweep domain`: case D on trimmed domains.
pub(super) fn domain(a: DomainArgs) -> Result<()> {
    let o = crate::studies::domain_study::DomainOptions {
        h_over_dx: a.h_over_dx,
        t_end: a.t_end,
        window: 1.0,
        out: out_or(&a.out.out, || PathBuf::from("out/sweep-domain")),
        threads: a.threads.threads,
    };
    crate::studies::domain_study::run(&Scene::builtin(weirsph::scene::PAPER_WEIR)?, &o)?;
    eprintln!("sweep outputs in {}", o.out.display());
    Ok(())
}

/// `sweep stability`: the stability matrix, then a one-line summary per outcome group.
pub(super) fn stability(a: StabilityArgs) -> Result<()> {
    let o = crate::studies::stability::StudyOptions {
        out: a.out,
        threads: a.threads,
        t_end: a.t_end,
        quick: a.quick,
    };
    let rows = crate::studies::stability::run(&o, &crate::studies::stability_report::write_all)?;
    for g in ["accurate", "inaccurate", "failed", "rejected"] {
        let n = rows.iter().filter(|r| r.outcome.group() == g).count();
        println!("{g}: {n}");
    }
    eprintln!("stability outputs in {}", o.out.display());
    Ok(())
}

pub(super) fn sweep(a: SweepArgs) -> Result<()> {
    let default = || LadderArgs {
        ladder: None,
        t_end: None,
        threads: Threads { threads: None },
        out: SweepOut { out: None },
    };
    match a.study {
        None => ladder_sweep("tank", default()),
        Some(Study::Tank(l)) => ladder_sweep("tank", l),
        Some(Study::Drain(l)) => ladder_sweep("drain", l),
        Some(Study::Weir(l)) => ladder_sweep("weir", l),
        Some(Study::Heads(h)) => heads(h),
        Some(Study::Envelope(e)) => envelope(e),
        Some(Study::Domain(d)) => domain(d),
        Some(Study::Stability(s)) => stability(s),
    }
}

pub(super) fn fmu(a: FmuArgs) -> Result<()> {
    let out = out_or(&a.out, crate::fmu::package::default_output);
    let binaries = crate::fmu::platforms::for_cli(&a.platforms)?;
    crate::fmu::package::build_fmu_for(&out, &binaries)?;
    let names: Vec<&str> = binaries.iter().map(|b| b.platform.name()).collect();
    println!("{} ({})", out.display(), names.join(", "));
    let out3 = crate::fmu::package::fmi3_output(&out);
    crate::fmu::package::build_fmu3_for(&out3, &binaries)?;
    let tuples: Vec<&str> = binaries.iter().map(|b| b.platform.fmi3_tuple()).collect();
    println!("{} ({})", out3.display(), tuples.join(", "));
    Ok(())
}
