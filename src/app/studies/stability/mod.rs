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

use std::path::PathBuf;
use std::time::Instant;
use weirsph::error::{Error, Instability, Result};
use weirsph::scene::Scene;
use weirsph::simulation::Simulation;
use weirsph::sph::monaghan1994_eos::Eos;
use weirsph::sph::particles::Kind;

pub mod classify;
pub mod runs;

pub use classify::{classify, Metrics, Outcome, Tolerances};
pub use runs::{run, RunRecord, StudyOptions};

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
