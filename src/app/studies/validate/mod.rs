//! `weirsph validate <case>`: the paper's cases at its resolutions, with a
//! table against its reported values and its figures as PNG, one case per
//! file: [`tank`] (case A, Table 1 and Fig. 3), [`drain`] (case B against
//! the analytic solution, Figs. 5–6), [`weir_gate`] (case C, Figs. 7–8) and
//! [`weir`] (case D, the Lodomez nappes, head and discharge, Figs. 9–12).

use crate::plot::particle_figure::fluid_pressure_png;
use crate::plot::{Chart, Series, Style, PALETTE};
use crate::runner::{self, RunOptions, Summary};
use crate::studies::reference;
use crate::weir_answer::discharge_coefficients;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use weirsph::error::{Error, Result};
use weirsph::scene::Scene;
use weirsph::sph::particles::Kind;

pub mod drain;
pub mod tank;
pub mod weir;
pub mod weir_gate;

pub use drain::drain;
pub use tank::{tank, tank_final_states};
pub use weir::weir;
pub use weir_gate::weir_gate;

/// Options of a validation.
#[derive(Clone, Debug)]
pub struct ValidateOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Resolutions (default: the paper's).
    pub h_over_dx: Option<Vec<f64>>,
    /// Worker threads.
    pub threads: Option<usize>,
    /// Shorter end time (s), for quick checks.
    pub t_end: Option<f64>,
    /// Progress bar.
    pub progress: bool,
    /// Π_ij on (single-run cases: weir, weir-gate).
    pub correction: bool,
    /// CFL number instead of the scene's.
    pub cfl: Option<f64>,
}

fn io_err(p: &Path, e: std::io::Error) -> Error {
    Error::Io(format!("{}: {e}", p.display()))
}

/// Line chart of several time series sharing one time axis.
fn time_chart(
    title: &str,
    y_label: &str,
    t: &[f64],
    series: &[(&str, Vec<f64>)],
    path: &Path,
) -> Result<()> {
    let mut c = Chart::new(title, "t (s)", y_label);
    for (k, (label, y)) in series.iter().enumerate() {
        c.add(Series::new(
            label,
            t.to_vec(),
            y.clone(),
            PALETTE[k % PALETTE.len()],
            Style::Line { width: 2 },
        ));
    }
    c.save(path).map_err(|e| io_err(path, e))
}

fn write_json(out: &Path, v: &serde_json::Value) -> Result<()> {
    let jp = out.join("summary.json");
    std::fs::write(&jp, serde_json::to_string_pretty(v).unwrap_or_default())
        .map_err(|e| io_err(&jp, e))
}

fn scene_at(name: &str, opts: &ValidateOptions, n: Option<f64>) -> Result<Scene> {
    let mut scene = Scene::builtin(name)?;
    if let Some(n) = n {
        scene.set_h_over_dx(n)?;
    }
    if let Some(t) = opts.t_end {
        scene.set_t_end(t)?;
    }
    if let Some(c) = opts.cfl {
        scene.scheme.cfl = c;
        scene.validate()?;
    }
    Ok(scene)
}
