//! `weirsph sweep <case>`: accuracy against cost over a ladder of
//! resolutions, with Π on and off; writes `sweep.csv` and a log–log chart of
//! error against wall time, one marker per run labelled by H/Δx.
//!
//! Errors: tank |E_pot drift| at the end time; drain max |h − h_an|/δ; weir
//! mean upper-nappe distance / h0 and the discharge-coefficient error
//! against (12).

use crate::plot::{Chart, Series, Style, PALETTE};
use crate::runner::{self, RunOptions};
use crate::studies::reference;
use crate::studies::validate::{self, ValidateOptions};
use std::fmt::Write as _;
use std::path::PathBuf;
use weirsph::error::{Error, Result};
use weirsph::scene::Scene;

/// Options of a sweep.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Case: tank, drain or weir.
    pub case: String,
    /// H/Δx ladder.
    pub ladder: Vec<f64>,
    /// End time override (s).
    pub t_end: Option<f64>,
    /// Output folder.
    pub out: PathBuf,
    /// Threads.
    pub threads: Option<usize>,
}

/// One run of the sweep.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SweepRow {
    /// Case.
    pub case: String,
    /// H/Δx.
    pub h_over_dx: f64,
    /// Π on.
    pub hydrostatic_correction: bool,
    /// The case's main error (see the module docs).
    pub error: f64,
    /// A second error (weir: Cd error; others: NaN).
    pub error2: f64,
    /// Wall seconds.
    pub wall_s: f64,
    /// Steps.
    pub steps: u64,
    /// The solver's error if the run stopped early.
    pub failure: Option<String>,
}

/// The default ladder of a case.
pub fn default_ladder(case: &str) -> Vec<f64> {
    match case {
        "tank" => vec![10.0, 15.0, 20.0, 30.0, 40.0],
        "drain" => vec![10.0, 15.0, 20.0, 30.0, 40.0],
        _ => vec![10.0, 15.0, 20.0, 30.0, 40.0],
    }
}

fn one(case: &str, n: f64, corr: bool, opts: &SweepOptions) -> Result<SweepRow> {
    let tag = format!("{case}_h{n}_{}", if corr { "with" } else { "without" });
    let dir = opts.out.join(&tag);
    let (error, error2, wall_s, steps, failure) = match case {
        "tank" | "drain" => {
            let mut scene = Scene::builtin(case)?;
            scene.set_h_over_dx(n)?;
            if let Some(t) = opts.t_end {
                scene.set_t_end(t)?;
            }
            scene.scheme.hydrostatic_correction = corr;
            let ro = RunOptions {
                out: Some(dir),
                progress: false,
                threads: opts.threads,
                snapshots: false,
            };
            let (s, series) = runner::run(scene, &ro)?;
            let err = if case == "tank" {
                s.e_pot_drift.abs()
            } else {
                let (l, w, d) = (
                    reference::DRAIN_L,
                    reference::DRAIN_W,
                    reference::DRAIN_DELTA,
                );
                series
                    .iter()
                    .map(|x| {
                        (x.o.weir_head.max(0.0) - reference::drain_head(x.d.t, l, w, d, 9.81)).abs()
                            / d
                    })
                    .fold(0.0, f64::max)
            };
            (err, f64::NAN, s.wall_s, s.steps, s.error)
        }
        "weir" => {
            let vo = ValidateOptions {
                out: dir,
                h_over_dx: Some(vec![n]),
                threads: opts.threads,
                t_end: opts.t_end,
                progress: false,
                correction: corr,
                cfl: None,
            };
            match validate::weir(&vo) {
                Ok(m) => (
                    m.upper_nappe_error,
                    m.cd_error.abs(),
                    m.wall_s,
                    m.steps,
                    None,
                ),
                Err(e) => (f64::NAN, f64::NAN, 0.0, 0, Some(e.to_string())),
            }
        }
        other => {
            return Err(Error::Input(format!(
                "sweep: unknown case `{other}` (tank, drain, weir)"
            )))
        }
    };
    Ok(SweepRow {
        case: case.into(),
        h_over_dx: n,
        hydrostatic_correction: corr,
        error,
        error2,
        wall_s,
        steps,
        failure,
    })
}

/// Runs the sweep.
pub fn run(opts: &SweepOptions) -> Result<Vec<SweepRow>> {
    std::fs::create_dir_all(&opts.out)?;
    let mut rows = Vec::new();
    for &n in &opts.ladder {
        for corr in [true, false] {
            eprintln!(
                "sweep {}: H/dx = {n}, correction {}",
                opts.case,
                if corr { "on" } else { "off" }
            );
            rows.push(one(&opts.case, n, corr, opts)?);
        }
    }
    let mut csv =
        String::from("case,h_over_dx,hydrostatic_correction,error,error2,wall_s,steps,failure\n");
    for r in &rows {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{:.3},{},{}",
            r.case,
            r.h_over_dx,
            r.hydrostatic_correction,
            fmt_or_empty(r.error),
            fmt_or_empty(r.error2),
            r.wall_s,
            r.steps,
            r.failure.as_deref().unwrap_or("").replace(',', ";")
        );
    }
    std::fs::write(opts.out.join("sweep.csv"), csv)?;
    let label = match opts.case.as_str() {
        "tank" => "|E_pot drift|",
        "drain" => "max |h - h_an| / delta",
        _ => "mean upper-nappe |dZ| (h0)",
    };
    let mut c = Chart::new(
        &format!("{}: error against cost", opts.case),
        "wall time (s)",
        label,
    )
    .log_x(true)
    .log_y(true);
    for (k, corr) in [true, false].into_iter().enumerate() {
        let sel: Vec<&SweepRow> = rows
            .iter()
            .filter(|r| r.hydrostatic_correction == corr && r.failure.is_none())
            .collect();
        let s = Series::new(
            if corr { "with Pi" } else { "without Pi" },
            sel.iter().map(|r| r.wall_s).collect(),
            sel.iter().map(|r| r.error).collect(),
            PALETTE[k],
            Style::LineMarkers {
                width: 1,
                radius: 4,
            },
        )
        .with_point_labels(sel.iter().map(|r| format!("{}", r.h_over_dx)).collect());
        c.add(s);
    }
    c.save(&opts.out.join("sweep.png"))?;
    Ok(rows)
}

/// A number, or an empty field where it does not apply (never "NaN").
fn fmt_or_empty(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.6e}")
    } else {
        String::new()
    }
}
