//! Running the matrix: one variant in its own thread-safe run, its trace
//! and record, and the whole study with its progress lines.

use super::*;

/// The record of one run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunRecord {
    /// What was run.
    pub variant: Variant,
    /// Its class.
    pub outcome: Outcome,
    /// The solver's stop time (s), if it stopped.
    pub stop_t: Option<f64>,
    /// The cause (solver stop or scene rejection), if any.
    pub cause: Option<String>,
    /// The sound speed c0 (m/s) the scene gives.
    pub c0: f64,
    /// Wall seconds of the stepping.
    pub wall_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Accuracy metrics.
    pub metrics: Metrics,
}

/// What [`simulate`] measured.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// Metrics.
    pub metrics: Metrics,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
    /// The solver's stop, if any.
    pub stop: Option<Error>,
    /// Non-finite outputs or diagnostics seen after the run (a bug), described.
    pub non_finite: Option<String>,
}

/// RMS over the fluid of |p(ρ) − ρ0 g (H − z)| / (ρ0 g H), H the initial surface.
fn pressure_noise(sim: &Simulation, eos: &Eos, g: f64, surface: f64, depth: f64) -> f64 {
    let p = sim.particles();
    let scale = eos.rho0 * g * depth;
    let (mut s2, mut n) = (0.0, 0usize);
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
        let dp = eos.pressure(p.rho[i]) - eos.rho0 * g * (surface - p.z[i]);
        s2 += (dp / scale).powi(2);
        n += 1;
    }
    if n > 0 {
        (s2 / n as f64).sqrt()
    } else {
        f64::NAN
    }
}

/// Runs one scene to its end (or the solver's stop), sampling every
/// `b.sample_interval`. A scene error at creation is returned as `Err`.
pub fn simulate(case: Case, scene: Scene, b: &Baseline, threads: usize) -> Result<Trace> {
    let t_end = scene.t_end();
    let g = scene.physics.g;
    let depth = scene.resolution.reference_depth;
    let surface = scene.fluid.iter().map(|f| f.z[1]).fold(f64::MIN, f64::max);
    let weir = scene.weir.clone();
    let mut sim = Simulation::new(scene.clone())?;
    sim.set_threads(threads)?;
    let eos = Eos::new(scene.physics.rho0, sim.c0(), scene.physics.gamma);
    let d0 = sim.diagnostics();
    let mut m = Metrics {
        initial_density_variation: d0.max_density_variation,
        max_density_variation: d0.max_density_variation,
        ..Metrics::default()
    };
    let (mut noise_sum, mut noise_n) = (0.0, 0usize);
    let (mut acc_level, mut acc_head, mut acc_q, mut acc_n) = (0.0, 0.0, 0.0, 0usize);
    let mut stop = None;
    let start = Instant::now();
    let mut t = 0.0;
    while t < t_end * (1.0 - 1e-12) {
        t = (t + b.sample_interval).min(t_end);
        if let Err(e) = sim.advance_to(t) {
            stop = Some(e);
            break;
        }
        let d = sim.diagnostics();
        m.max_density_variation = m.max_density_variation.max(d.max_density_variation);
        match case {
            Case::Tank if t >= 0.5 * t_end => {
                noise_sum += pressure_noise(&sim, &eos, g, surface, depth);
                noise_n += 1;
            }
            Case::Weir if t >= t_end - b.window - 1e-9 => {
                let o = sim.outputs();
                acc_level += o.upstream_level;
                acc_head += o.weir_head;
                acc_q += o.weir_discharge;
                acc_n += 1;
            }
            _ => {}
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let d = sim.diagnostics();
    let o = sim.outputs();
    let mut bad: Vec<String> = Vec::new();
    let named = [
        ("e_pot", d.e_pot),
        ("e_kin", d.e_kin),
        ("max_speed", d.max_speed),
        ("max_density_variation", d.max_density_variation),
        ("weir_head", o.weir_head),
        ("weir_discharge", o.weir_discharge),
        ("upstream_level", o.upstream_level),
        ("outflow_discharge", o.outflow_discharge),
        ("inflow_discharge", o.inflow_discharge),
    ];
    for (name, v) in named {
        if !v.is_finite() {
            bad.push(name.to_string());
        }
    }
    if d.probes
        .iter()
        .chain(o.probes.iter())
        .any(|v| !v.is_finite())
    {
        bad.push("probes".into());
    }
    m.e_pot_drift = (d.e_pot - d0.e_pot) / d0.e_pot;
    if noise_n > 0 {
        m.pressure_noise = noise_sum / noise_n as f64;
    }
    if let (Some(w), true) = (weir, acc_n > 0 && stop.is_none()) {
        let k = acc_n as f64;
        let (level, head, q) = (acc_level / k, acc_head / k, acc_q / k);
        let (cd_sph, cd_law) = crate::weir_answer::discharge_coefficients(q, head, w.height, g);
        m.level_error =
            (level - crate::studies::reference::WEIR_LEVEL) / crate::studies::reference::WEIR_LEVEL;
        m.cd_error = (cd_sph - cd_law) / cd_law;
    }
    Ok(Trace {
        metrics: m,
        steps: sim.steps(),
        wall_s,
        stop,
        non_finite: (!bad.is_empty())
            .then(|| format!("non-finite after the run: {}", bad.join(", "))),
    })
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into())
}

/// Runs and classifies one variant. Never panics: a panic inside the solver
/// is caught and recorded as [`Outcome::Bug`].
pub fn run_one(v: &Variant, b: &Baseline, tol: &Tolerances, threads: usize) -> RunRecord {
    let mut rec = RunRecord {
        variant: *v,
        outcome: Outcome::Rejected,
        stop_t: None,
        cause: None,
        c0: f64::NAN,
        wall_s: 0.0,
        steps: 0,
        metrics: Metrics::default(),
    };
    let scene = match scene_for(v, b) {
        Ok(s) => s,
        Err(e) => {
            rec.outcome = classify(v.case, Some(&e), &rec.metrics, tol);
            rec.cause = Some(e.to_string());
            return rec;
        }
    };
    rec.c0 = scene.c0();
    let res = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        simulate(v.case, scene, b, threads)
    }));
    match res {
        Err(p) => rec.outcome = Outcome::Bug(format!("panic: {}", panic_message(p.as_ref()))),
        Ok(Err(e)) => {
            rec.outcome = classify(v.case, Some(&e), &rec.metrics, tol);
            rec.cause = Some(e.to_string());
        }
        Ok(Ok(tr)) => {
            rec.metrics = tr.metrics;
            rec.steps = tr.steps;
            rec.wall_s = tr.wall_s;
            if let Some(Error::Unstable { t, cause }) = &tr.stop {
                rec.stop_t = Some(*t);
                rec.cause = Some(cause.to_string());
            }
            rec.outcome = match tr.non_finite {
                Some(msg) => Outcome::Bug(msg),
                None => classify(v.case, tr.stop.as_ref(), &rec.metrics, tol),
            };
        }
    }
    rec
}

/// Options of the study.
#[derive(Clone, Debug)]
pub struct StudyOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads per run (runs are sequential).
    pub threads: usize,
    /// End-time override (s) for both cases.
    pub t_end: Option<f64>,
    /// Shorter runs (tank t* = 8, weir 0.8 s).
    pub quick: bool,
}

/// What writes the study's reports: (output folder, records, tolerances).
pub type Report<'a> = &'a dyn Fn(&std::path::Path, &[RunRecord], &Tolerances) -> Result<()>;

/// Runs the whole matrix (baselines first: the tank's sets the drift
/// tolerance), prints a progress line per run on stderr, writes the reports
/// through `report` and returns the records. Errors if any run was a
/// [`Outcome::Bug`].
pub fn run(opts: &StudyOptions, report: Report) -> Result<Vec<RunRecord>> {
    std::fs::create_dir_all(&opts.out)?;
    let base = |case| {
        let mut b = baseline(case, opts.quick);
        if let Some(t) = opts.t_end {
            b.t_end = t;
            b.window = b.window.min(0.5 * t);
        }
        b
    };
    let mx = matrix();
    let tank_base = base(Case::Tank);
    let first = run_one(
        &mx[0],
        &tank_base,
        &Tolerances::from_tank_baseline(1.0),
        opts.threads,
    );
    let tol = Tolerances::from_tank_baseline(first.metrics.e_pot_drift);
    let mut records = Vec::with_capacity(mx.len());
    let total = mx.len();
    for (k, v) in mx.iter().enumerate() {
        let b = base(v.case);
        let rec = if k == 0 {
            RunRecord {
                outcome: classify(v.case, None, &first.metrics, &tol),
                ..first.clone()
            }
        } else {
            run_one(v, &b, &tol, opts.threads)
        };
        eprintln!(
            "stability [{:2}/{total}] {} {}={}: {}{} ({} steps, {:.1} s wall)",
            k + 1,
            v.case.name(),
            v.factor.name(),
            v.value,
            rec.outcome.label(),
            rec.stop_t
                .map(|t| format!(" at t = {t:.4} s"))
                .unwrap_or_default(),
            rec.steps,
            rec.wall_s
        );
        records.push(rec);
    }
    report(&opts.out, &records, &tol)?;
    let bugs: Vec<String> = records
        .iter()
        .filter(|r| r.outcome.group() == "bug")
        .map(|r| {
            format!(
                "{} {}={}: {}",
                r.variant.case.name(),
                r.variant.factor.name(),
                r.variant.value,
                r.outcome.label()
            )
        })
        .collect();
    if bugs.is_empty() {
        Ok(records)
    } else {
        Err(Error::Input(format!(
            "stability study found bugs: {}",
            bugs.join("; ")
        )))
    }
}
