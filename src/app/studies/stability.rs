//! `weirsph sweep stability`: where the scheme stays stable and accurate.
//!
//! A fixed matrix ([`matrix`]) of short, coarse runs of the hydrostatic tank
//! (case A) and the weir (case D), varying one factor at a time around a
//! baseline: Π on/off, density diffusion on/off, CFL, c0 (in multiples of the
//! expected maximum speed sqrt(2 g H)) and H/Δx. Every run is classified
//! ([`Outcome`]) as stable and accurate, stable but inaccurate (and how),
//! failed (the solver's own [`Error::Unstable`], mapped by its cause), or
//! rejected up front (a scene error when the simulation is built). A panic,
//! any other error, or a non-finite output after a stop is a bug
//! ([`Outcome::Bug`]); [`run`] returns an error if one happens.
//!
//! Reports (CSV, markdown, chart) are written by the `report` the caller
//! passes to [`run`] (the CLI passes `stability_report::write_all`), so
//! that the study does not depend on its reports.

use weirsph::error::{Error, Instability, Result};
use weirsph::scene::Scene;
use weirsph::simulation::Simulation;
use weirsph::sph::monaghan1994_eos::Eos;
use weirsph::sph::particles::Kind;
use std::path::PathBuf;
use std::time::Instant;

/// The two cases of the study.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Case {
    /// Case A: the hydrostatic tank (built-in scene `tank`).
    Tank,
    /// Case D: the weir with steady inflow (built-in scene `weir-paper`).
    Weir,
}

impl Case {
    /// The case's name in the reports.
    pub fn name(self) -> &'static str {
        match self {
            Case::Tank => "tank",
            Case::Weir => "weir",
        }
    }

    /// The built-in scene it runs (the weir on the paper's domain, as
    /// `validate weir`).
    pub fn scene(self) -> &'static str {
        match self {
            Case::Tank => "tank",
            Case::Weir => weirsph::scene::PAPER_WEIR,
        }
    }
}

/// The factor a run varies (one at a time around the baseline).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Factor {
    /// The baseline itself (Π on, diffusion on, CFL 0.8, c0 = 10 u_ref).
    Baseline,
    /// `scheme.hydrostatic_correction` (value 0 = off, 1 = on).
    HydrostaticCorrection,
    /// `scheme.density_diffusion` (value 0 = off, 1 = on).
    DensityDiffusion,
    /// `scheme.cfl`.
    Cfl,
    /// `physics.c0_factor`: c0 in multiples of u_ref = sqrt(2 g H).
    C0Factor,
    /// `resolution.h_over_dx`.
    HOverDx,
}

impl Factor {
    /// Short name used in the reports.
    pub fn name(self) -> &'static str {
        match self {
            Factor::Baseline => "baseline",
            Factor::HydrostaticCorrection => "pi",
            Factor::DensityDiffusion => "density_diffusion",
            Factor::Cfl => "cfl",
            Factor::C0Factor => "c0_factor",
            Factor::HOverDx => "h_over_dx",
        }
    }
}

/// One run of the matrix: a case and the one factor changed from its baseline.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Variant {
    /// Case.
    pub case: Case,
    /// The factor varied.
    pub factor: Factor,
    /// Its value (switches: 0 off, 1 on; baseline: 0).
    pub value: f64,
}

/// Baseline settings of a case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Baseline {
    /// H/Δx.
    pub h_over_dx: f64,
    /// End time (s).
    pub t_end: f64,
    /// Interval between samples of the diagnostics (s).
    pub sample_interval: f64,
    /// Weir: the last `window` seconds over which level, head and discharge are averaged.
    pub window: f64,
}

/// Baseline CFL (the scheme's default).
pub const BASE_CFL: f64 = 0.8;
/// Baseline c0 factor (the scheme's default).
pub const BASE_C0_FACTOR: f64 = 10.0;
/// CFL values of the matrix besides the baseline's 0.8 (the tank's limit lies between 1.35 and 1.5;
/// the case-D scenes run at 1.2).
pub const CFL_VALUES: [f64; 7] = [0.25, 0.5, 1.2, 1.35, 1.5, 2.0, 3.0];
/// Tank c0 factors besides 10: 1.5 is rejected up front (the still column
/// would be compressed by 14 %, beyond the tank's 10 % bound).
pub const TANK_C0_FACTORS: [f64; 5] = [1.5, 2.0, 3.0, 5.0, 20.0];
/// Weir c0 factors besides 10: 0.8 is rejected up front (31 % initial
/// compression against the weir scene's 25 % bound).
pub const WEIR_C0_FACTORS: [f64; 4] = [0.8, 2.0, 5.0, 20.0];
/// Resolutions besides the baseline's.
pub const H_OVER_DX_VALUES: [f64; 2] = [10.0, 20.0];

/// The baseline of a case; `quick` shortens the runs (a smoke test).
pub fn baseline(case: Case, quick: bool) -> Baseline {
    match (case, quick) {
        // t* = 25 (t* = t sqrt(g/H), H = 0.5 m): about 6 s wall at H/Δx = 15 on 1 thread.
        (Case::Tank, false) => Baseline {
            h_over_dx: 15.0,
            t_end: 25.0 * (0.5f64 / 9.81).sqrt(),
            sample_interval: 0.05,
            window: 0.0,
        },
        (Case::Tank, true) => Baseline {
            h_over_dx: 15.0,
            t_end: 8.0 * (0.5f64 / 9.81).sqrt(),
            sample_interval: 0.05,
            window: 0.0,
        },
        // 1.5 s: the nappe has hit the bed (0.4 s) and the windowed weir
        // discharge has caught up with the inflow (≈ 1 s); level, head and
        // discharge are averaged over 1.1–1.5 s. About 3 s wall at H/Δx = 15.
        // (The full case D runs to 3.01 s and averages over the last 0.5 s.)
        (Case::Weir, false) => Baseline {
            h_over_dx: 15.0,
            t_end: 1.5,
            sample_interval: 0.01,
            window: 0.4,
        },
        (Case::Weir, true) => Baseline {
            h_over_dx: 15.0,
            t_end: 0.8,
            sample_interval: 0.01,
            window: 0.2,
        },
    }
}

/// The fixed matrix: per case the baseline, Π off, diffusion off, the CFL
/// values, the c0 factors and the resolutions (29 runs).
pub fn matrix() -> Vec<Variant> {
    let mut m = Vec::new();
    for case in [Case::Tank, Case::Weir] {
        let v = |factor, value| Variant {
            case,
            factor,
            value,
        };
        m.push(v(Factor::Baseline, 0.0));
        m.push(v(Factor::HydrostaticCorrection, 0.0));
        m.push(v(Factor::DensityDiffusion, 0.0));
        m.extend(CFL_VALUES.iter().map(|&c| v(Factor::Cfl, c)));
        let c0s: &[f64] = match case {
            Case::Tank => &TANK_C0_FACTORS,
            Case::Weir => &WEIR_C0_FACTORS,
        };
        m.extend(c0s.iter().map(|&c| v(Factor::C0Factor, c)));
        m.extend(H_OVER_DX_VALUES.iter().map(|&n| v(Factor::HOverDx, n)));
    }
    m
}

/// The scene of a variant: the built-in scene at the baseline, with the one factor changed.
pub fn scene_for(v: &Variant, b: &Baseline) -> Result<Scene> {
    let mut s = Scene::builtin(v.case.scene())?;
    let n = if v.factor == Factor::HOverDx {
        v.value
    } else {
        b.h_over_dx
    };
    s.set_h_over_dx(n)?;
    s.set_t_end(b.t_end)?;
    s.time.output_interval = Some(b.sample_interval);
    s.scheme.cfl = BASE_CFL;
    s.physics.c0 = None;
    s.physics.c0_factor = BASE_C0_FACTOR;
    match v.factor {
        Factor::Baseline | Factor::HOverDx => {}
        Factor::HydrostaticCorrection => s.scheme.hydrostatic_correction = v.value != 0.0,
        Factor::DensityDiffusion => s.scheme.density_diffusion = v.value != 0.0,
        Factor::Cfl => s.scheme.cfl = v.value,
        Factor::C0Factor => s.physics.c0_factor = v.value,
    }
    s.validate()?;
    Ok(s)
}

/// Accuracy metrics of a run (NaN where they do not apply or were not reached).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Metrics {
    /// [E_pot(end) − E_pot(0)] / E_pot(0), as `runner` computes `e_pot_drift`
    /// (at the stop for a failed run).
    pub e_pot_drift: f64,
    /// max over the samples of max |ρ − ρ0|/ρ0 over the fluid (for a failed
    /// run the samples before the stop; the stop's own deviation is in its cause).
    pub max_density_variation: f64,
    /// max |ρ − ρ0|/ρ0 of the initial state (the static compression ρ0 g H / (γ B)).
    pub initial_density_variation: f64,
    /// Tank: RMS over the fluid of |p(ρ) − ρ0 g (H − z)| / (ρ0 g H), mean
    /// over the samples of the second half of the run: the deviation from
    /// the hydrostatic rest state.
    pub pressure_noise: f64,
    /// Weir: relative error of the mean far-field level over the window against 0.52 m.
    pub level_error: f64,
    /// Weir: relative error of the discharge coefficient from the window's
    /// mean head and weir discharge against (12).
    pub cd_error: f64,
}

impl Default for Metrics {
    fn default() -> Self {
        Metrics {
            e_pot_drift: f64::NAN,
            max_density_variation: f64::NAN,
            initial_density_variation: f64::NAN,
            pressure_noise: f64::NAN,
            level_error: f64::NAN,
            cd_error: f64::NAN,
        }
    }
}

/// The class of a solver stop ([`Error::Unstable`]'s [`Instability`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum FailureClass {
    /// The density deviation exceeded the bound.
    DensityBound,
    /// A fluid particle penetrated a wall.
    WallPenetration,
    /// A fluid particle left the domain.
    LeftDomain,
    /// A non-finite state, time step or output (a blow-up).
    NonFinite,
    /// Particles clustered beyond the neighbour lists.
    Clustered,
}

impl FailureClass {
    /// The class of a solver stop.
    pub fn of(cause: &Instability) -> FailureClass {
        match cause {
            Instability::DensityBound { .. } => FailureClass::DensityBound,
            Instability::WallPenetration { .. } => FailureClass::WallPenetration,
            Instability::LeftDomain { .. } => FailureClass::LeftDomain,
            Instability::NonFiniteState { .. }
            | Instability::TimeStep { .. }
            | Instability::NonFiniteOutput { .. } => FailureClass::NonFinite,
            Instability::Clustered { .. } => FailureClass::Clustered,
        }
    }

    /// Short name used in the reports.
    pub fn name(self) -> &'static str {
        match self {
            FailureClass::DensityBound => "density bound",
            FailureClass::WallPenetration => "wall penetration",
            FailureClass::LeftDomain => "left domain",
            FailureClass::NonFinite => "non-finite (blow-up)",
            FailureClass::Clustered => "clustered",
        }
    }
}

/// How a stable run is inaccurate (the first failed tolerance, in this order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Inaccuracy {
    /// The still column is already compressed by more than the density
    /// tolerance (c0 too small for the depth).
    Compressible,
    /// Density variation beyond the tolerance during the run.
    PressureNoise,
    /// E_pot drift > +tolerance: the column lifts.
    Swelling,
    /// E_pot drift < −tolerance: the column sinks.
    Sinking,
    /// Weir: discharge-coefficient error beyond the tolerance.
    Discharge,
    /// Weir: far-field level error beyond the tolerance.
    Level,
}

impl Inaccuracy {
    /// Short name used in the reports.
    pub fn name(self) -> &'static str {
        match self {
            Inaccuracy::Compressible => "compressible",
            Inaccuracy::PressureNoise => "pressure noise",
            Inaccuracy::Swelling => "swelling",
            Inaccuracy::Sinking => "sinking",
            Inaccuracy::Discharge => "discharge",
            Inaccuracy::Level => "level",
        }
    }
}

/// The outcome of one run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub enum Outcome {
    /// Reached the end time within every tolerance.
    Accurate,
    /// Reached the end time outside a tolerance.
    Inaccurate(Inaccuracy),
    /// Stopped by the solver's own error.
    Failed(FailureClass),
    /// Rejected with a scene error before the first step.
    Rejected,
    /// A panic, an unexpected error, or non-finite outputs after a stop.
    Bug(String),
}

impl Outcome {
    /// The outcome's group: accurate, inaccurate, failed, rejected or bug.
    pub fn group(&self) -> &'static str {
        match self {
            Outcome::Accurate => "accurate",
            Outcome::Inaccurate(_) => "inaccurate",
            Outcome::Failed(_) => "failed",
            Outcome::Rejected => "rejected",
            Outcome::Bug(_) => "bug",
        }
    }

    /// The label of the reports, e.g. "stable, inaccurate: swelling".
    pub fn label(&self) -> String {
        match self {
            Outcome::Accurate => "stable, accurate".into(),
            Outcome::Inaccurate(i) => format!("stable, inaccurate: {}", i.name()),
            Outcome::Failed(f) => format!("failed: {}", f.name()),
            Outcome::Rejected => "rejected up front".into(),
            Outcome::Bug(m) => format!("BUG: {m}"),
        }
    }
}

/// Accuracy tolerances of the classification.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Tolerances {
    /// Tank: |E_pot drift| (set to 2× the baseline run's).
    pub tank_drift: f64,
    /// Tank: max |ρ − ρ0|/ρ0 (1 %, the c0 = 10 u_ref design target).
    pub tank_density: f64,
    /// Weir: max |ρ − ρ0|/ρ0 (the nappe's impact on the dry bed spikes the
    /// density; the baseline reaches 3.6 %).
    pub weir_density: f64,
    /// Weir: |Cd error| (5 %).
    pub weir_cd: f64,
    /// Weir: |level error| (2 %).
    pub weir_level: f64,
}

impl Tolerances {
    /// The study's tolerances given the tank baseline's E_pot drift.
    pub fn from_tank_baseline(drift: f64) -> Tolerances {
        Tolerances {
            tank_drift: 2.0 * drift.abs(),
            tank_density: 0.01,
            weir_density: 0.1,
            weir_cd: 0.05,
            weir_level: 0.02,
        }
    }
}

/// Classifies a run from its stop (if any) and metrics.
pub fn classify(case: Case, stop: Option<&Error>, m: &Metrics, tol: &Tolerances) -> Outcome {
    match stop {
        Some(Error::Unstable { cause, .. }) => {
            return Outcome::Failed(FailureClass::of(cause))
        }
        Some(Error::Scene { .. }) => return Outcome::Rejected,
        Some(e) => return Outcome::Bug(format!("unexpected error: {e}")),
        None => {}
    }
    // |v| beyond the tolerance; a NaN metric counts as beyond (never accurate).
    let out = |v: f64, tol: f64| !(v.abs() <= tol);
    match case {
        Case::Tank => {
            if out(m.initial_density_variation, tol.tank_density) {
                Outcome::Inaccurate(Inaccuracy::Compressible)
            } else if out(m.max_density_variation, tol.tank_density) {
                Outcome::Inaccurate(Inaccuracy::PressureNoise)
            } else if m.e_pot_drift > tol.tank_drift {
                Outcome::Inaccurate(Inaccuracy::Swelling)
            } else if out(m.e_pot_drift, tol.tank_drift) {
                Outcome::Inaccurate(Inaccuracy::Sinking)
            } else {
                Outcome::Accurate
            }
        }
        Case::Weir => {
            if out(m.initial_density_variation, tol.weir_density) {
                Outcome::Inaccurate(Inaccuracy::Compressible)
            } else if out(m.max_density_variation, tol.weir_density) {
                Outcome::Inaccurate(Inaccuracy::PressureNoise)
            } else if out(m.cd_error, tol.weir_cd) {
                Outcome::Inaccurate(Inaccuracy::Discharge)
            } else if out(m.level_error, tol.weir_level) {
                Outcome::Inaccurate(Inaccuracy::Level)
            } else {
                Outcome::Accurate
            }
        }
    }
}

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
        m.level_error = (level - crate::studies::reference::WEIR_LEVEL) / crate::studies::reference::WEIR_LEVEL;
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
