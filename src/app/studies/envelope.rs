//! `weirsph sweep envelope`: does the weir survive what users send it? A
//! robustness matrix of steady runs (h/w × H/Δx, 30 s each) and unsteady
//! runs driven through [`Simulation::set_inflow`] as an FMU master would:
//! a flood wave, a step in q, the weir running dry and re-wetting. Each run
//! records whether it stopped (and the solver's reason), the largest density
//! deviation, the deepest wall contact and the head's range. Writes
//! `envelope.csv`, `envelope.md` and `envelope.png`.

use crate::plot::{Chart, Series, Style, PALETTE};
use crate::studies::rating_curve::{self, W};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;
use weirsph::error::{Error, Result};
use weirsph::scene::{rehbock_discharge, rehbock_head};
use weirsph::Simulation;

/// An inflow history q(t) (m²/s); h_in follows as w + h(q) by (12).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    /// Steady inflow from the discharge-law start.
    Steady,
    /// 0.1 → 0.3 → 0.1 m²/s as a raised-cosine wave over 20 s from t = 5 s.
    Flood,
    /// +50 % at t = 5 s.
    Step,
    /// Ramped to 0 over 2 s from t = 3 s, dry until 12 s, ramped back over
    /// 2 s: the weir runs dry, then the nappe re-forms.
    DryRewet,
}

impl Drive {
    /// Name in the tables.
    pub fn name(self) -> &'static str {
        match self {
            Drive::Steady => "steady",
            Drive::Flood => "flood 0.1-0.3-0.1",
            Drive::Step => "step +50 %",
            Drive::DryRewet => "dry and rewet",
        }
    }

    /// q(t) for a run whose base discharge is `q0`.
    pub fn q(self, t: f64, q0: f64) -> f64 {
        let ramp = |t: f64, t0: f64, len: f64| ((t - t0) / len).clamp(0.0, 1.0);
        match self {
            Drive::Steady => q0,
            Drive::Flood => {
                let s = ((t - 5.0) / 20.0).clamp(0.0, 1.0);
                0.1 + 0.2 * 0.5 * (1.0 - (2.0 * std::f64::consts::PI * s).cos())
            }
            Drive::Step => {
                if t >= 5.0 {
                    1.5 * q0
                } else {
                    q0
                }
            }
            Drive::DryRewet => q0 * (1.0 - ramp(t, 3.0, 2.0) + ramp(t, 12.0, 2.0)),
        }
    }
}

/// One run of the matrix.
#[derive(Clone, Debug, serde::Serialize)]
pub struct EnvelopeRow {
    /// Inflow history.
    pub drive: String,
    /// h/w of the start (steady: of the whole run).
    pub h_over_w: f64,
    /// H/Δx (H = w + the largest head the flume is laid out for).
    pub h_over_dx: f64,
    /// Simulated time reached (s).
    pub t_reached: f64,
    /// Planned end (s).
    pub t_end: f64,
    /// The solver's stop, if any.
    pub failure: Option<String>,
    /// Largest max |ρ − ρ0|/ρ0 over the samples.
    pub max_density_deviation: f64,
    /// Smallest and largest weir head over the run (m).
    pub head_range: [f64; 2],
    /// The head at the end (m) and (12)'s head for the inflow then.
    pub head_end: [f64; 2],
    /// Wall seconds.
    pub wall_s: f64,
    /// Steps.
    pub steps: u64,
}

/// Options.
#[derive(Clone, Debug)]
pub struct EnvelopeOptions {
    /// h/w values of the steady runs.
    pub heads: Vec<f64>,
    /// H/Δx values.
    pub ladder: Vec<f64>,
    /// Length of the steady runs (s).
    pub t_steady: f64,
    /// Run the steady runs.
    pub steady: bool,
    /// Run the unsteady drives.
    pub unsteady: bool,
    /// Output folder.
    pub out: PathBuf,
    /// Threads per run.
    pub threads: Option<usize>,
    /// Progress on stderr.
    pub progress: bool,
}

/// Runs one drive on the flume laid out for `geometry` (h/w), started at
/// `start` (h/w), to `t_end`, setting the inflow every output interval.
pub fn run_one(
    drive: Drive,
    start: f64,
    geometry: f64,
    h_over_dx: f64,
    t_end: f64,
    threads: Option<usize>,
) -> Result<EnvelopeRow> {
    let scene = rating_curve::flume(start, geometry, h_over_dx)?;
    let g = scene.physics.g;
    let q0 = rehbock_discharge(g, W, start * W);
    let dt_out = scene.time.output_interval.unwrap_or(0.025);
    let mut sim = Simulation::new(scene)?;
    if let Some(n) = threads {
        sim.set_threads(n)?;
    }
    let clock = Instant::now();
    let (mut dev, mut hmin, mut hmax) = (0.0f64, f64::INFINITY, f64::NEG_INFINITY);
    let mut failure = None;
    let mut k = 0u64;
    let mut q_now = q0;
    while sim.time() < t_end - 1e-9 {
        k += 1;
        let t = (k as f64 * dt_out).min(t_end);
        let q = drive.q(sim.time(), q0);
        if q != q_now {
            q_now = q;
            let h_in = W + rehbock_head(g, W, q);
            if let Err(e) = sim.set_inflow(q, h_in) {
                failure = Some(format!("set_inflow at t = {:.3} s: {e}", sim.time()));
                break;
            }
        }
        if let Err(e) = sim.advance_to(t) {
            failure = Some(e.to_string());
            break;
        }
        let (d, o) = sim.diagnostics_and_outputs();
        dev = dev.max(d.max_density_variation);
        // The first second is the start's transient.
        if t >= 1.0 {
            hmin = hmin.min(o.weir_head);
            hmax = hmax.max(o.weir_head);
        }
    }
    let o = sim.outputs();
    Ok(EnvelopeRow {
        drive: drive.name().into(),
        h_over_w: start,
        h_over_dx,
        t_reached: sim.time(),
        t_end,
        failure,
        max_density_deviation: dev,
        head_range: [hmin, hmax],
        head_end: [o.weir_head, rehbock_head(g, W, q_now)],
        wall_s: clock.elapsed().as_secs_f64(),
        steps: sim.steps(),
    })
}

/// The unsteady drives: (drive, start h/w, geometry h/w, end time).
pub fn unsteady_runs() -> Vec<(Drive, f64, f64, f64)> {
    let h_of_q = |q: f64| rehbock_head(9.81, W, q) / W;
    vec![
        (Drive::Flood, h_of_q(0.1), h_of_q(0.3), 30.0),
        (Drive::Step, h_of_q(0.2), h_of_q(0.3), 20.0),
        (Drive::DryRewet, h_of_q(0.2), h_of_q(0.2), 25.0),
    ]
}

const CSV_HEADER: &str = "drive,h_over_w,h_over_dx,t_reached,t_end,stopped,max_density_deviation,\
head_min,head_max,head_end,head_law_end,wall_s,steps,failure";

/// Runs the matrix and writes its files.
pub fn run(opts: &EnvelopeOptions) -> Result<Vec<EnvelopeRow>> {
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| Error::Io(format!("{}: {e}", opts.out.display())))?;
    let mut jobs: Vec<(Drive, f64, f64, f64, f64)> = Vec::new();
    for &n in &opts.ladder {
        if opts.steady {
            for &r in &opts.heads {
                jobs.push((Drive::Steady, r, r, n, opts.t_steady));
            }
        }
        if opts.unsteady {
            for (d, s, g, t) in unsteady_runs() {
                jobs.push((d, s, g, n, t));
            }
        }
    }
    let mut rows = Vec::new();
    let mut csv = format!("{CSV_HEADER}\n");
    for (k, &(d, s, g, n, t)) in jobs.iter().enumerate() {
        if opts.progress {
            eprint!(
                "sweep envelope [{}/{}]: {} h/w = {s:.3}, H/dx = {n}, {t} s … ",
                k + 1,
                jobs.len(),
                d.name()
            );
        }
        let r = run_one(d, s, g, n, t, opts.threads)?;
        if opts.progress {
            match &r.failure {
                None => eprintln!("ran ({:.0} s wall)", r.wall_s),
                Some(f) => eprintln!("STOPPED at {:.2} s: {f}", r.t_reached),
            }
        }
        let _ = writeln!(
            csv,
            "{},{:.4},{},{:.3},{},{},{:.4},{:.5},{:.5},{:.5},{:.5},{:.1},{},\"{}\"",
            r.drive,
            r.h_over_w,
            r.h_over_dx,
            r.t_reached,
            r.t_end,
            r.failure.is_some(),
            r.max_density_deviation,
            r.head_range[0],
            r.head_range[1],
            r.head_end[0],
            r.head_end[1],
            r.wall_s,
            r.steps,
            r.failure.clone().unwrap_or_default().replace('"', "'")
        );
        std::fs::write(opts.out.join("envelope.csv"), &csv)?;
        rows.push(r);
    }
    std::fs::write(opts.out.join("envelope.md"), table(&rows, opts))?;
    chart(&rows, opts)?;
    Ok(rows)
}

/// The matrix as a Markdown table: one row per drive (and h/w), one column
/// per H/Δx; a cell is "ran" with the largest density deviation, or the
/// stop's time and cause.
pub fn table(rows: &[EnvelopeRow], opts: &EnvelopeOptions) -> String {
    let mut s = String::from("| run | h/w |");
    for n in &opts.ladder {
        let _ = write!(s, " H/Δx {n} |");
    }
    s.push_str("\n|---|---|");
    s.push_str(&"---|".repeat(opts.ladder.len()));
    s.push('\n');
    let mut keys: Vec<(String, f64)> = Vec::new();
    for r in rows {
        let k = (r.drive.clone(), r.h_over_w);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    for (d, h) in keys {
        let _ = write!(s, "| {d} | {h:.2} |");
        for &n in &opts.ladder {
            match rows
                .iter()
                .find(|r| r.drive == d && r.h_over_w == h && r.h_over_dx == n)
            {
                Some(r) => match &r.failure {
                    None => {
                        let _ = write!(
                            s,
                            " ran, {:.0} s wall, max Δρ/ρ0 {:.1} % |",
                            r.wall_s,
                            100.0 * r.max_density_deviation
                        );
                    }
                    Some(f) => {
                        let _ = write!(s, " **stopped at {:.2} s**: {f} |", r.t_reached);
                    }
                },
                None => s.push_str(" – |"),
            }
        }
        s.push('\n');
    }
    s
}

/// Draws `envelope.png`: each run's largest density deviation, runs that
/// stopped labelled STOP at the fraction of their time they reached.
pub fn chart(rows: &[EnvelopeRow], opts: &EnvelopeOptions) -> Result<()> {
    let mut c = Chart::new(
        "Robustness: max density deviation",
        "h/w (steady, 30 s); flood, step, dry-rewet at 1.15, 1.3, 1.45",
        "max |rho - rho0| / rho0 over the run",
    )
    .y_range(0.0, 0.1);
    for (k, &n) in opts.ladder.iter().enumerate() {
        let pts: Vec<(f64, f64, String)> = rows
            .iter()
            .filter(|r| r.h_over_dx == n)
            .map(|r| {
                let x = match r.drive.as_str() {
                    "steady" => r.h_over_w,
                    "flood 0.1-0.3-0.1" => 1.15,
                    "step +50 %" => 1.3,
                    _ => 1.45,
                };
                let label = match &r.failure {
                    Some(_) => format!("STOP {:.0}%", 100.0 * r.t_reached / r.t_end),
                    None => String::new(),
                };
                (x, r.max_density_deviation, label)
            })
            .collect();
        c.add(
            Series::new(
                &format!("H/dx = {n}"),
                pts.iter().map(|p| p.0 + 0.015 * k as f64).collect(),
                pts.iter().map(|p| p.1).collect(),
                PALETTE[k % PALETTE.len()],
                Style::Markers { radius: 5 },
            )
            .with_point_labels(pts.iter().map(|p| p.2.clone()).collect()),
        );
    }
    let p = opts.out.join("envelope.png");
    c.save(&p)
        .map_err(|e| Error::Io(format!("{}: {e}", p.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drives_have_the_shapes_they_are_named_for() {
        let f = |t| Drive::Flood.q(t, 0.1);
        assert!((f(0.0) - 0.1).abs() < 1e-12 && (f(15.0) - 0.3).abs() < 1e-12);
        assert!((f(25.0) - 0.1).abs() < 1e-12 && (f(30.0) - 0.1).abs() < 1e-12);
        assert_eq!(Drive::Step.q(4.9, 0.2), 0.2);
        assert!((Drive::Step.q(5.0, 0.2) - 0.3).abs() < 1e-12);
        let d = |t| Drive::DryRewet.q(t, 0.2);
        assert_eq!(d(2.0), 0.2);
        assert_eq!(d(6.0), 0.0);
        assert_eq!(d(11.9), 0.0);
        assert!((d(13.0) - 0.1).abs() < 1e-12 && d(20.0) == 0.2);
    }
}
