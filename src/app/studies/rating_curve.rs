//! `weirsph sweep heads`: the weir's rating curve. The default `weir` scene
//! rebuilt for a head h over the plate of height w (depth w + h, inflow q
//! from (12) at h, design head h), run until its flow has settled (judged
//! from the series by [`crate::weir_answer`]), over a ladder of
//! resolutions. Writes `heads.csv` and `heads.png` (Cd against h/w with
//! (12), Rehbock and Kindsvater–Carter as lines, one marker series per
//! resolution labelled with its wall time) and `heads_cost.png` (|Cd error|
//! against wall time).

use crate::plot::{Chart, Series, Style, PALETTE};
use crate::runner::{self, Sample};
use crate::weir_answer::{self, WeirAnswer};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;
use weirsph::error::{Error, Result};
use weirsph::scene::{rehbock_discharge, Scene};
use weirsph::Simulation;

/// Weir height of the rating-curve scenes (m): the default scene's.
pub const W: f64 = 0.3;
/// Distance from the inflow to the head gauge (m), as in the trimmed
/// `weir` scene (0.2 → 0.62 m).
const INFLOW_TO_GAUGE: f64 = 0.42;
/// Flume length past the plate per head (the outflow lies max(0.38 m,
/// 5 h) downstream of the plate). Measured at h/w = 1, H/Δx 20: Cd −4.2 %
/// with 1.75 h (0.525 m), −3.2 % with 1.0 m, −1.1 % with 1.5 m (5 h),
/// −1.6 % with 2.0 m: a short tail backs the landing nappe up. The trimmed
/// `weir` scene's 0.38 m was measured at h/w 0.73 (`sweep domain`).
pub const TAIL_PER_HEAD: f64 = 5.0;
/// The default heads h/w.
pub const DEFAULT_HEADS: &[f64] = &[0.1, 0.2, 0.33, 0.5, 0.73, 1.0];
/// The default ladder of H/Δx (H = w + h, the upstream depth).
pub const DEFAULT_LADDER: &[f64] = &[10.0, 20.0, 40.0];

/// Rehbock's coefficient (ISO 1438) as a coefficient on the measured head:
/// Ce = 0.602 + 0.083 h/P on he = h + 0.0012 m, i.e. Ce (he/h)^1.5.
pub fn cd_rehbock(h: f64, w: f64) -> f64 {
    (0.602 + 0.083 * h / w) * ((h + 0.0012) / h).powf(1.5)
}

/// Kindsvater–Carter's coefficient for a full-width weir on the measured
/// head: Ce = 0.602 + 0.075 h/P on he = h + 0.001 m.
pub fn cd_kindsvater_carter(h: f64, w: f64) -> f64 {
    (0.602 + 0.075 * h / w) * ((h + 0.001) / h).powf(1.5)
}

/// (12)'s coefficient 0.611 + 0.075 h/w.
pub fn cd_law(h: f64, w: f64) -> f64 {
    0.611 + 0.075 * h / w
}

/// The `weir` scene for head `h_over_w`·w at resolution `h_over_dx` (H =
/// w + h): q from (12) at h, depth w + h, design head h. The plate moves
/// downstream with the head so that the head gauge (4 h upstream of the
/// crest) stays 0.42 m from the inflow; the outflow lies max(0.38 m, 5 h)
/// past the plate ([`TAIL_PER_HEAD`]). No probes.
pub fn scene_for_head(h_over_w: f64, h_over_dx: f64) -> Result<Scene> {
    flume(h_over_w, h_over_w, h_over_dx)
}

/// The flume of [`scene_for_head`] laid out for the head `geometry_h_over_w`
/// (crest and outflow positions, H = w + that head), started at the head
/// `start_h_over_w` (its q from (12), depth and discharge-law start): the
/// scene of an unsteady run whose heads reach `geometry_h_over_w`.
pub fn flume(start_h_over_w: f64, geometry_h_over_w: f64, h_over_dx: f64) -> Result<Scene> {
    for r in [start_h_over_w, geometry_h_over_w] {
        if !(r.is_finite() && r > 0.0 && r <= 2.0) {
            return Err(Error::Input(format!("h/w must lie in (0, 2], got {r}")));
        }
    }
    let mut s = Scene::builtin("weir")?;
    let g = s.physics.g;
    let hg = geometry_h_over_w * W;
    let h = start_h_over_w * W;
    let x_in = s.inflow.as_ref().map_or(0.2, |f| f.x);
    let crest = (x_in + INFLOW_TO_GAUGE + 4.0 * hg).max(1.5);
    if let Some(f) = &mut s.inflow {
        f.q = rehbock_discharge(g, W, h);
    }
    s.name = format!("weir-h{start_h_over_w}");
    s.description = format!("Sharp-crested weir, h/w = {start_h_over_w} (h = {h:.4} m, w = {W} m)");
    s.probe.clear();
    s.set_weir(W, crest)?;
    if let Some(wr) = &mut s.weir {
        wr.head_gauge_x = Some(crest - 4.0 * hg);
    }
    let thick = 0.12;
    s.set_flume_length(crest + thick + (TAIL_PER_HEAD * hg).max(0.38) - x_in)?;
    if let Some(d) = &mut s.domain {
        d.z[1] = d.z[1].max(W + hg + 0.3);
    }
    s.resolution.reference_depth = W + hg;
    s.set_h_over_dx(h_over_dx)?;
    s.time.snapshot_interval = None;
    s.validate()?;
    Ok(s)
}

/// Options of the rating-curve sweep.
#[derive(Clone, Debug)]
pub struct HeadsOptions {
    /// h/w values.
    pub heads: Vec<f64>,
    /// H/Δx values.
    pub ladder: Vec<f64>,
    /// Longest run (s) if the flow has not settled before.
    pub t_max: f64,
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads per run.
    pub threads: Option<usize>,
    /// Progress on stderr.
    pub progress: bool,
}

/// One point of the rating curve (a row of `heads.csv`).
#[derive(Clone, Debug, serde::Serialize)]
pub struct HeadRow {
    /// h/w of the scene (design head over weir height).
    pub h_over_w: f64,
    /// H/Δx (H = w + h).
    pub h_over_dx: f64,
    /// Δx (m).
    pub dx: f64,
    /// Inflow q from (12) at the design head (m²/s).
    pub q_in: f64,
    /// The answer over the last settled window.
    pub answer: WeirAnswer,
    /// Time at which the flow was judged settled, or the run's end (s).
    pub t_end: f64,
    /// Rehbock's Cd at the measured head.
    pub cd_rehbock: f64,
    /// Kindsvater–Carter's Cd at the measured head.
    pub cd_kindsvater_carter: f64,
    /// Wall seconds.
    pub wall_s: f64,
    /// Steps.
    pub steps: u64,
    /// Particles (fluid + wall) at the end.
    pub particles: usize,
    /// The solver's error if the run stopped.
    pub failure: Option<String>,
}

/// How often the settling test is made (s of flow).
const CHECK_EVERY: f64 = 0.5;

/// Runs `scene` until [`weir_answer::answer`] says settled (checked every
/// 0.5 s from two windows on) or `t_max`; returns the series, the answer
/// and the solver's error if it stopped.
pub fn run_until_settled(
    sim: &mut Simulation,
    t_max: f64,
) -> (Vec<Sample>, WeirAnswer, Option<Error>) {
    let scene = sim.scene().clone();
    let dt_out = scene.time.output_interval.unwrap_or(0.025);
    let w = scene.weir.as_ref().map_or(W, |w| w.height);
    let has_out = scene.outflow.is_some();
    let win = weir_answer::SETTLE_WINDOW;
    let dx = sim.dx();
    let mut series = vec![runner::sample(sim)];
    let mut next_check = 2.0 * win;
    let mut k = 0u64;
    loop {
        k += 1;
        let t = (k as f64 * dt_out).min(t_max);
        if let Err(e) = sim.advance_to(t) {
            let a = weir_answer::answer(&series, win, w, scene.physics.g, has_out).at_spacing(dx);
            return (series, a, Some(e));
        }
        series.push(runner::sample(sim));
        if t >= next_check - 1e-9 || t >= t_max - 1e-9 {
            next_check += CHECK_EVERY;
            let a = weir_answer::answer(&series, win, w, scene.physics.g, has_out).at_spacing(dx);
            if a.settled || t >= t_max - 1e-9 {
                return (series, a, None);
            }
        }
    }
}

/// One point of the curve.
pub fn one(h_over_w: f64, h_over_dx: f64, opts: &HeadsOptions) -> Result<HeadRow> {
    let scene = scene_for_head(h_over_w, h_over_dx)?;
    let q_in = scene.inflow.as_ref().map_or(0.0, |f| f.q);
    let mut sim = Simulation::new(scene)?;
    if let Some(n) = opts.threads {
        sim.set_threads(n)?;
    }
    let start = Instant::now();
    let (_, a, err) = run_until_settled(&mut sim, opts.t_max);
    let h = a.head.max(1e-9);
    Ok(HeadRow {
        h_over_w,
        h_over_dx,
        dx: sim.dx(),
        q_in,
        t_end: sim.time(),
        cd_rehbock: cd_rehbock(h, W),
        cd_kindsvater_carter: cd_kindsvater_carter(h, W),
        answer: a,
        wall_s: start.elapsed().as_secs_f64(),
        steps: sim.steps(),
        particles: sim.particles().len(),
        failure: err.map(|e| e.to_string()),
    })
}

/// The CSV header of `heads.csv`.
pub const CSV_HEADER: &str = "h_over_w,h_over_dx,dx,q_in,head,discharge,cd,cd_law,cd_error,\
cd_rehbock,cd_kindsvater_carter,settled,window_t0,window_t1,t_end,wall_s,steps,particles,failure";

fn csv_row(r: &HeadRow) -> String {
    let a = &r.answer;
    format!(
        "{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{},{:.3},{:.3},{:.3},{:.2},{},{},\"{}\"",
        r.h_over_w,
        r.h_over_dx,
        r.dx,
        r.q_in,
        a.head,
        a.discharge,
        a.cd,
        a.cd_law,
        a.cd_error,
        r.cd_rehbock,
        r.cd_kindsvater_carter,
        a.settled,
        a.window[0],
        a.window[1],
        r.t_end,
        r.wall_s,
        r.steps,
        r.particles,
        r.failure.clone().unwrap_or_default().replace('"', "'")
    )
}

/// Runs the sweep and writes its files.
pub fn run(opts: &HeadsOptions) -> Result<Vec<HeadRow>> {
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| Error::Io(format!("{}: {e}", opts.out.display())))?;
    let mut rows = Vec::new();
    let mut csv = String::from(CSV_HEADER);
    csv.push('\n');
    for &n in &opts.ladder {
        for &r in &opts.heads {
            if opts.progress {
                eprint!("sweep heads: h/w = {r}, H/dx = {n} … ");
            }
            let row = one(r, n, opts)?;
            if opts.progress {
                eprintln!(
                    "{} ({:.1} s wall, to t = {:.1} s){}",
                    row.answer,
                    row.wall_s,
                    row.t_end,
                    row.failure
                        .as_ref()
                        .map(|f| format!(" STOPPED: {f}"))
                        .unwrap_or_default()
                );
            }
            let _ = writeln!(csv, "{}", csv_row(&row));
            std::fs::write(opts.out.join("heads.csv"), &csv)?;
            rows.push(row);
        }
    }
    charts(&rows, opts)?;
    Ok(rows)
}

/// Draws `heads.png` and `heads_cost.png` from the rows.
pub fn charts(rows: &[HeadRow], opts: &HeadsOptions) -> Result<()> {
    // Under-resolved heads are far off; they are drawn at the chart's edge
    // with their error written beside them.
    let (lo, hi) = (0.55, 0.75);
    let mut c = Chart::new(
        &format!("Weir rating curve (w = {W} m), labels: wall s"),
        "h/w (measured head)",
        "Cd = q / ((2/3) sqrt(2g) h^1.5)",
    )
    .y_range(lo, hi);
    let hs: Vec<f64> = (0..=100).map(|i| 0.05 + 1.0 * i as f64 / 100.0).collect();
    let law = |f: fn(f64, f64) -> f64| hs.iter().map(|&r| f(r * W, W)).collect::<Vec<f64>>();
    type Law = (&'static str, fn(f64, f64) -> f64, [u8; 3], Style);
    let laws: [Law; 3] = [
        (
            "(12): 0.611 + 0.075 h/w",
            cd_law,
            [0, 0, 0],
            Style::Line { width: 2 },
        ),
        (
            "Rehbock (ISO 1438)",
            cd_rehbock,
            [120, 120, 120],
            Style::Dashed { width: 2 },
        ),
        (
            "Kindsvater-Carter",
            cd_kindsvater_carter,
            [170, 120, 60],
            Style::Dashed { width: 1 },
        ),
    ];
    for (label, f, color, style) in laws {
        c.add(Series::new(label, hs.clone(), law(f), color, style));
    }
    let mut cost = Chart::new(
        "Rating curve: |Cd error| vs wall time",
        "wall time per run (s)",
        "|Cd error| against (12)",
    )
    .log_x(true)
    .log_y(true);
    for (k, &n) in opts.ladder.iter().enumerate() {
        let pts: Vec<&HeadRow> = rows
            .iter()
            .filter(|r| r.h_over_dx == n && r.failure.is_none() && r.answer.head > 0.0)
            .collect();
        let col = PALETTE[k % PALETTE.len()];
        c.add(
            Series::new(
                &format!("SPH H/dx = {n}"),
                pts.iter().map(|r| r.answer.head / W).collect(),
                pts.iter().map(|r| r.answer.cd.clamp(lo, hi)).collect(),
                col,
                Style::Markers { radius: 4 },
            )
            .with_point_labels(
                pts.iter()
                    .map(|r| {
                        if (lo..=hi).contains(&r.answer.cd) {
                            format!("{:.0}", r.wall_s)
                        } else {
                            format!("{:+.0}%", 100.0 * r.answer.cd_error)
                        }
                    })
                    .collect(),
            ),
        );
        cost.add(
            Series::new(
                &format!("H/dx = {n}"),
                pts.iter().map(|r| r.wall_s.max(1e-3)).collect(),
                pts.iter()
                    .map(|r| r.answer.cd_error.abs().max(1e-4))
                    .collect(),
                col,
                Style::Markers { radius: 4 },
            )
            .with_point_labels(pts.iter().map(|r| format!("{}", r.h_over_w)).collect()),
        );
    }
    for (chart, name) in [(c, "heads.png"), (cost, "heads_cost.png")] {
        let p = opts.out.join(name);
        chart
            .save(&p)
            .map_err(|e| Error::Io(format!("{}: {e}", p.display())))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_laws_agree_within_a_percent_from_a_third_and_part_at_small_heads() {
        for r in [0.33, 0.5, 0.73, 1.0] {
            let h = r * W;
            let l = cd_law(h, W);
            assert!((cd_rehbock(h, W) / l - 1.0).abs() < 0.01, "{r}");
            assert!((cd_kindsvater_carter(h, W) / l - 1.0).abs() < 0.01, "{r}");
        }
        // At h = 3 cm the empirical laws' head correction (surface tension,
        // viscosity: what (12) and an inviscid model leave out) adds 3.5–4.7 %.
        let h = 0.1 * W;
        let l = cd_law(h, W);
        assert!((0.045..0.048).contains(&(cd_rehbock(h, W) / l - 1.0)));
        assert!((0.034..0.036).contains(&(cd_kindsvater_carter(h, W) / l - 1.0)));
    }

    #[test]
    fn the_scene_for_a_head_carries_that_head_by_the_law() {
        for r in [0.1, 0.33, 0.73, 1.0] {
            let s = scene_for_head(r, 20.0).unwrap();
            let w = s.weir.as_ref().unwrap();
            let h = r * W;
            assert!((w.design_head - h).abs() < 1e-9, "{r}: {}", w.design_head);
            let f = s.inflow.as_ref().unwrap();
            assert!((f.depth - (W + h)).abs() < 1e-9);
            assert!((f.q - rehbock_discharge(s.physics.g, W, h)).abs() < 1e-12);
            // The head gauge is 0.42 m or more downstream of the inflow.
            assert!(w.crest_x - 4.0 * h - f.x >= INFLOW_TO_GAUGE - 1e-9);
            assert!((s.resolution.reference_depth / s.dx() - 20.0).abs() < 1e-9);
        }
        assert!(scene_for_head(0.0, 20.0).is_err());
        assert!(scene_for_head(f64::NAN, 20.0).is_err());
    }
}
