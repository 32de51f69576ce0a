//! `weirsph sweep domain`: how much of case D's domain the answer needs.
//!
//! Runs the weir with inflow (case D) at one resolution on the paper's
//! domain and on trimmed variants — a shorter reservoir (the inflow moved
//! towards the weir), a shorter downstream flume (the outflow moved
//! upstream), fewer dummy-wall layers — and compares the weir head and the
//! weir discharge, both averaged over the last `window` seconds, with the
//! paper-sized run. Writes `domain.csv` and `domain.md`.

use std::fmt::Write as _;
use std::path::PathBuf;
use weirsph::error::{Error, Result};
use weirsph::scene::Scene;
use weirsph::sph::particles::Kind;
use weirsph::Simulation;

/// Options of the domain study.
#[derive(Clone, Debug)]
pub struct DomainOptions {
    /// H/Δx of every run.
    pub h_over_dx: f64,
    /// End time (s).
    pub t_end: f64,
    /// Averaging window at the end (s).
    pub window: f64,
    /// Output folder.
    pub out: PathBuf,
    /// Threads.
    pub threads: Option<usize>,
}

/// One trimmed domain: what is changed from the paper's case D.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trim {
    /// Inflow threshold x (m); the paper has 0 (1.5 m upstream of the crest).
    pub inflow_x: f64,
    /// Outflow threshold x (m); the paper has 2.8.
    pub outflow_x: f64,
    /// Dummy-wall layers; the paper has 4.
    pub wall_layers: usize,
}

/// The paper's domain.
pub const PAPER: Trim = Trim {
    inflow_x: 0.0,
    outflow_x: 2.8,
    wall_layers: 4,
};

/// The variants measured: one change at a time, then combinations.
pub const VARIANTS: [Trim; 10] = [
    PAPER,
    Trim {
        wall_layers: 3,
        ..PAPER
    },
    Trim {
        inflow_x: 0.2,
        ..PAPER
    },
    Trim {
        inflow_x: 0.3,
        ..PAPER
    },
    Trim {
        inflow_x: 0.4,
        ..PAPER
    },
    Trim {
        outflow_x: 2.3,
        ..PAPER
    },
    Trim {
        outflow_x: 2.0,
        ..PAPER
    },
    Trim {
        outflow_x: 1.85,
        ..PAPER
    },
    Trim {
        inflow_x: 0.2,
        outflow_x: 2.0,
        wall_layers: 3,
    },
    Trim {
        inflow_x: 0.3,
        outflow_x: 2.0,
        wall_layers: 3,
    },
];

/// One run of the study.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DomainRow {
    /// Inflow threshold x (m).
    pub inflow_x: f64,
    /// Outflow threshold x (m).
    pub outflow_x: f64,
    /// Dummy-wall layers.
    pub wall_layers: usize,
    /// Mean weir head over the window (m).
    pub head: f64,
    /// Mean weir discharge over the window (m²/s).
    pub discharge: f64,
    /// Head relative to the paper-sized run.
    pub head_change: f64,
    /// Discharge relative to the paper-sized run.
    pub discharge_change: f64,
    /// Mean particle count (fluid + walls + buffers) over the run.
    pub particles: f64,
    /// Steps.
    pub steps: u64,
    /// Wall seconds.
    pub wall_s: f64,
}

/// Applies a trim to the paper's case D scene.
pub fn trimmed(paper: &Scene, t: Trim) -> Result<Scene> {
    let mut s = paper.clone();
    let old_in = s
        .inflow
        .as_ref()
        .map(|f| f.x)
        .ok_or_else(|| Error::Input("domain study: the scene has no inflow".into()))?;
    let shift = t.inflow_x - old_in;
    if let Some(f) = &mut s.inflow {
        f.x = t.inflow_x;
    }
    for f in s
        .fluid
        .iter_mut()
        .filter(|f| (f.x[0] - old_in).abs() < 1e-9)
    {
        f.x[0] = t.inflow_x;
    }
    if let Some(d) = &mut s.domain {
        d.x[0] += shift;
    }
    s.set_flume_length(t.outflow_x - t.inflow_x)?;
    s.scheme.wall_layers = t.wall_layers;
    s.validate()?;
    Ok(s)
}

fn one(paper: &Scene, t: Trim, opts: &DomainOptions) -> Result<DomainRow> {
    let mut scene = trimmed(paper, t)?;
    scene.set_h_over_dx(opts.h_over_dx)?;
    scene.set_t_end(opts.t_end)?;
    let mut sim = Simulation::new(scene)?;
    if let Some(n) = opts.threads {
        sim.set_threads(n)?;
    }
    let start = std::time::Instant::now();
    let (mut head, mut q, mut cnt, mut parts, mut samples) = (0.0, 0.0, 0usize, 0.0, 0usize);
    let dt_out = 0.01;
    let mut time = 0.0;
    while time < opts.t_end - 1e-12 {
        time = (time + dt_out).min(opts.t_end);
        sim.advance_to(time)?;
        let p = sim.particles();
        parts += (p.len() - p.count(Kind::Outflow)) as f64;
        samples += 1;
        if time >= opts.t_end - opts.window - 1e-9 {
            let o = sim.outputs();
            head += o.weir_head;
            q += o.weir_discharge;
            cnt += 1;
        }
    }
    let c = cnt.max(1) as f64;
    Ok(DomainRow {
        inflow_x: t.inflow_x,
        outflow_x: t.outflow_x,
        wall_layers: t.wall_layers,
        head: head / c,
        discharge: q / c,
        head_change: f64::NAN,
        discharge_change: f64::NAN,
        particles: parts / samples.max(1) as f64,
        steps: sim.steps(),
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// Runs every variant (the paper's first) and writes the tables.
pub fn run(paper: &Scene, opts: &DomainOptions) -> Result<Vec<DomainRow>> {
    std::fs::create_dir_all(&opts.out)?;
    let mut rows: Vec<DomainRow> = Vec::new();
    for (k, &t) in VARIANTS.iter().enumerate() {
        eprintln!(
            "sweep domain {}/{}: inflow x = {}, outflow x = {}, {} wall layers",
            k + 1,
            VARIANTS.len(),
            t.inflow_x,
            t.outflow_x,
            t.wall_layers
        );
        let mut r = one(paper, t, opts)?;
        let (h_base, q_base) = rows
            .first()
            .map_or((r.head, r.discharge), |b| (b.head, b.discharge));
        r.head_change = r.head / h_base - 1.0;
        r.discharge_change = r.discharge / q_base - 1.0;
        eprintln!(
            "  head {:.4} m ({:+.2} %), q {:.4} m²/s ({:+.2} %), {:.0} particles, {:.0} s",
            r.head,
            100.0 * r.head_change,
            r.discharge,
            100.0 * r.discharge_change,
            r.particles,
            r.wall_s
        );
        rows.push(r);
    }
    std::fs::write(opts.out.join("domain.csv"), csv(&rows))?;
    std::fs::write(opts.out.join("domain.md"), markdown(&rows, opts))?;
    Ok(rows)
}

fn csv(rows: &[DomainRow]) -> String {
    let mut s = String::from(
        "inflow_x,outflow_x,wall_layers,head,discharge,head_change,discharge_change,particles,steps,wall_s\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{:.6},{:.6},{:.6},{:.6},{:.1},{},{:.2}",
            r.inflow_x,
            r.outflow_x,
            r.wall_layers,
            r.head,
            r.discharge,
            r.head_change,
            r.discharge_change,
            r.particles,
            r.steps,
            r.wall_s
        );
    }
    s
}

fn markdown(rows: &[DomainRow], opts: &DomainOptions) -> String {
    let mut s = format!(
        "Case D at H/Δx = {}, {} s, means over the last {} s; changes against the paper's domain (first row).\n\n",
        opts.h_over_dx, opts.t_end, opts.window
    );
    s.push_str("| inflow x (m) | outflow x (m) | wall layers | head (m) | head change | weir q (m²/s) | q change | particles | wall s |\n|---|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.4} | {:+.2} % | {:.4} | {:+.2} % | {:.0} | {:.0} |",
            r.inflow_x,
            r.outflow_x,
            r.wall_layers,
            r.head,
            100.0 * r.head_change,
            r.discharge,
            100.0 * r.discharge_change,
            r.particles,
            r.wall_s
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trims_move_the_boundaries_and_keep_the_weir() {
        let paper = Scene::builtin(weirsph::scene::PAPER_WEIR).unwrap();
        let t = trimmed(
            &paper,
            Trim {
                inflow_x: 0.5,
                outflow_x: 2.0,
                wall_layers: 3,
            },
        )
        .unwrap();
        assert_eq!(t.inflow.as_ref().unwrap().x, 0.5);
        assert_eq!(t.outflow.as_ref().unwrap().x, 2.0);
        assert_eq!(t.scheme.wall_layers, 3);
        assert_eq!(t.weir, paper.weir);
        assert!(t.fluid.iter().any(|f| f.x == [0.5, 1.5]));
        // Removing the reservoir's first 0.5 m removes a third of its water.
        let area = |s: &Scene| {
            s.fluid
                .iter()
                .map(|f| (f.x[1] - f.x[0]) * (f.z[1] - f.z[0]))
                .sum::<f64>()
        };
        assert!((area(&t) / area(&paper) - 2.0 / 3.0).abs() < 1e-9);
        assert!(trimmed(
            &paper,
            Trim {
                outflow_x: 1.6,
                ..PAPER
            }
        )
        .is_err());
    }
}
