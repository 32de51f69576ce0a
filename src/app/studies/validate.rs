//! `weirsph validate <case>`: the paper's cases at its resolutions, with a
//! table against its reported values and its figures as PNG.

use weirsph::error::{Error, Result};
use crate::plot::particle_figure::fluid_pressure_png;
use crate::plot::{Chart, Series, Style, PALETTE};
use crate::studies::reference;
use crate::runner::{self, RunOptions, Summary};
use weirsph::scene::Scene;
use weirsph::sph::particles::Kind;
use crate::weir_answer::discharge_coefficients;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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

/// One row of the tank table.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TankRow {
    /// H/Δx.
    pub h_over_dx: f64,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Paper's fluid particles.
    pub paper_fluid_particles: Option<usize>,
    /// Drift with Π.
    pub drift_with: f64,
    /// Drift without Π.
    pub drift_without: f64,
    /// Paper's drift with Π.
    pub paper_drift: Option<f64>,
    /// |drift with Π| ≤ |paper's|.
    pub meets_paper: Option<bool>,
    /// max |ρ − ρ0|/ρ0 with Π.
    pub max_density_variation: f64,
    /// Steps.
    pub steps: u64,
    /// Wall seconds with Π.
    pub wall_s_with: f64,
    /// Wall seconds without Π.
    pub wall_s_without: f64,
    /// Pair interactions per second (with Π).
    pub pair_interactions_per_s: f64,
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

fn drift_series(series: &[crate::runner::Sample], t_scale: f64) -> (Vec<f64>, Vec<f64>) {
    let e0 = series.first().map(|d| d.d.e_pot).unwrap_or(1.0);
    series
        .iter()
        .map(|d| (d.d.t / t_scale, (d.d.e_pot - e0) / e0))
        .unzip()
}

/// Case A: Table 1 and Fig. 3.
pub fn tank(opts: &ValidateOptions) -> Result<Vec<TankRow>> {
    std::fs::create_dir_all(&opts.out).map_err(|e| io_err(&opts.out, e))?;
    let ladder = opts
        .h_over_dx
        .clone()
        .unwrap_or_else(|| reference::TANK_H_OVER_DX.to_vec());
    let mut rows = Vec::new();
    let mut chart = Chart::new(
        "Tank: potential-energy drift (paper Fig. 3)",
        "t* = t sqrt(g/H)",
        "[E_pot(t) - E_pot(0)] / E_pot(0)",
    );
    let mut summaries: Vec<Summary> = Vec::new();
    for (k, &n) in ladder.iter().enumerate() {
        let mut pair = Vec::new();
        for corr in [true, false] {
            let mut scene = scene_at("tank", opts, Some(n))?;
            if let Some(t) = opts.t_end {
                scene.set_t_end(t)?;
            }
            scene.scheme.hydrostatic_correction = corr;
            let tag = format!("h{n}_{}", if corr { "with" } else { "without" });
            eprintln!(
                "validate tank: H/dx = {n}, hydrostatic correction {}",
                if corr { "on" } else { "off" }
            );
            let ro = RunOptions {
                out: Some(opts.out.join(&tag)),
                progress: opts.progress,
                threads: opts.threads,
                snapshots: false,
            };
            let t_scale = scene.t_scale();
            let (s, series) = runner::run(scene, &ro)?;
            if let Some(e) = s.stop {
                eprintln!("validate tank: the run at H/dx = {n} stopped");
                return Err(e);
            }
            let (x, y) = drift_series(&series, t_scale);
            let color = PALETTE[k % PALETTE.len()];
            let style = if corr {
                Style::Line { width: 2 }
            } else {
                Style::Dashed { width: 2 }
            };
            chart.add(Series::new(
                &format!("H/dx={n} {}", if corr { "with Pi" } else { "no Pi" }),
                x,
                y,
                color,
                style,
            ));
            pair.push(s);
        }
        let (w, wo) = (&pair[0], &pair[1]);
        let idx = reference::TANK_H_OVER_DX
            .iter()
            .position(|&h| (h - n).abs() < 1e-9);
        let paper = reference::tank_drift(n);
        rows.push(TankRow {
            h_over_dx: n,
            fluid_particles: w.fluid_particles,
            paper_fluid_particles: idx.map(|i| reference::TANK_FLUID_PARTICLES[i]),
            drift_with: w.e_pot_drift,
            drift_without: wo.e_pot_drift,
            paper_drift: paper,
            meets_paper: paper.map(|p| w.e_pot_drift.abs() <= p.abs()),
            max_density_variation: w.max_density_variation,
            steps: w.steps,
            wall_s_with: w.wall_s,
            wall_s_without: wo.wall_s,
            pair_interactions_per_s: w.pair_interactions_per_s,
        });
        summaries.extend(pair);
    }
    let png = opts.out.join("tank_epot_drift.png");
    chart.save(&png).map_err(|e| io_err(&png, e))?;
    // Final states of the coarsest pair, to show the lifted free surface without Π.
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Tank (case A): E_pot drift at t* = {} against the paper's Table 1\n",
        summaries[0].t_star_end.round()
    );
    let _ = writeln!(md, "| H/Δx | fluid particles (paper) | drift with Π | paper | meets paper | drift without Π | max Δρ/ρ0 | steps | wall s (with / without) | pairs/s |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let _ =
            writeln!(
            md,
            "| {} | {} ({}) | {:+.6} | {} | {} | {:+.6} | {:.4} | {} | {:.1} / {:.1} | {:.1} M |",
            r.h_over_dx,
            r.fluid_particles,
            r.paper_fluid_particles.map(|v| v.to_string()).unwrap_or("-".into()),
            r.drift_with,
            r.paper_drift.map(|v| format!("{v:+.6}")).unwrap_or("-".into()),
            r.meets_paper.map(|b| if b { "yes" } else { "NO" }).unwrap_or("-"),
            r.drift_without,
            r.max_density_variation,
            r.steps,
            r.wall_s_with,
            r.wall_s_without,
            r.pair_interactions_per_s / 1e6
        );
    }
    let _ = writeln!(md, "\nFigure: `tank_epot_drift.png`; final states: `tank_final_with.png`, `tank_final_without.png`.");
    let tp = opts.out.join("tank_table.md");
    std::fs::write(&tp, &md).map_err(|e| io_err(&tp, e))?;
    let json = serde_json::json!({ "case": "tank", "rows": rows, "runs": summaries });
    let jp = opts.out.join("summary.json");
    std::fs::write(&jp, serde_json::to_string_pretty(&json).unwrap_or_default())
        .map_err(|e| io_err(&jp, e))?;
    print!("{md}");
    Ok(rows)
}

/// Writes the final particle states (with and without Π) of a coarse tank.
pub fn tank_final_states(n: f64, t_end: Option<f64>, out: &Path) -> Result<()> {
    for corr in [true, false] {
        let mut scene = Scene::builtin("tank")?;
        scene.set_h_over_dx(n)?;
        if let Some(t) = t_end {
            scene.set_t_end(t)?;
        }
        scene.scheme.hydrostatic_correction = corr;
        let h = scene.resolution.reference_depth;
        let rho_g_h = scene.physics.rho0 * scene.physics.g * h;
        let mut sim = weirsph::Simulation::new(scene.clone())?;
        sim.advance_to(scene.t_end())?;
        let _ = sim.diagnostics();
        let name = if corr { "with" } else { "without" };
        let title = format!(
            "Tank H/dx={n}, t*={:.0}, {} hydrostatic correction",
            scene.t_end() / scene.t_scale(),
            name
        );
        fluid_pressure_png(
            &mut sim,
            rho_g_h,
            &title,
            &out.join(format!("tank_final_{name}.png")),
        )?;
    }
    Ok(())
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

/// Case B: h/δ against t with the analytic curve (13)–(14), with and
/// without Π (the paper's Fig. 4), from the scene's discharge-law start,
/// and with Π from still water for comparison. Each run reports max
/// |h − h_an|/δ at the centre line and for the reservoir-mean level, and the
/// residual h/δ at the end.
pub fn drain(opts: &ValidateOptions) -> Result<serde_json::Value> {
    std::fs::create_dir_all(&opts.out).map_err(|e| io_err(&opts.out, e))?;
    let n = opts
        .h_over_dx
        .as_ref()
        .and_then(|v| v.first().copied())
        .unwrap_or(80.0);
    let (l, w, delta) = (
        reference::DRAIN_L,
        reference::DRAIN_W,
        reference::DRAIN_DELTA,
    );
    let mut chart = Chart::new("Drain: head over the crest (Fig. 4)", "t (s)", "h / delta");
    let mut results = Vec::new();
    let mut g = 9.81;
    let mut t_end = 7.5;
    // (tag, Π, start): the first run is the validated one.
    let runs = [
        ("with", true, "discharge_law"),
        ("without", false, "discharge_law"),
        ("still", true, "still"),
    ];
    for (k, (tag, corr, start)) in runs.into_iter().enumerate() {
        let mut scene = scene_at("drain", opts, Some(n))?;
        scene.scheme.hydrostatic_correction = corr;
        if let Some(wr) = &mut scene.weir {
            wr.start = start.to_string();
        }
        g = scene.physics.g;
        t_end = scene.t_end();
        let label = format!(
            "{}, {} start",
            if corr { "with Pi" } else { "no Pi" },
            if start == "still" {
                "still-water"
            } else {
                "discharge-law"
            }
        );
        eprintln!("validate drain: H/dx = {n}, {label}");
        let ro = RunOptions {
            out: Some(opts.out.join(tag)),
            progress: opts.progress,
            threads: opts.threads,
            snapshots: false,
        };
        let (s, series) = runner::run(scene, &ro)?;
        // With Π a stop is a failure of the validation; without Π (the
        // method the paper improves on) the stop is reported and its curve
        // drawn up to the stop.
        if let (Some(e), true) = (&s.stop, corr) {
            eprintln!("validate drain: the run {label} stopped");
            return Err(e.clone());
        }
        // Max |h − h_an|/δ of a head reading over the run.
        let max_error = |head: fn(&runner::Sample) -> f64| {
            series
                .iter()
                .map(|x| {
                    (head(x).max(0.0) - reference::drain_head(x.d.t, l, w, delta, g)).abs() / delta
                })
                .fold(0.0, f64::max)
        };
        let err = max_error(|x| x.o.weir_head);
        // The same against the reservoir-mean level (the horizontal surface
        // that (13) assumes; sloshing modes average out).
        let err_mean = max_error(|x| x.o.reservoir_head);
        let curve = |head: fn(&runner::Sample) -> f64| -> (Vec<f64>, Vec<f64>) {
            series
                .iter()
                .map(|x| (x.d.t, head(x).max(0.0) / delta))
                .unzip()
        };
        let (t, h) = curve(|x| x.o.weir_head);
        let residual = *h.last().unwrap_or(&0.0);
        if k < 2 {
            let (tm, hm) = curve(|x| x.o.reservoir_head);
            chart.add(Series::new(
                &format!("SPH mean level, {label}"),
                tm,
                hm,
                PALETTE[k + 4],
                Style::Dashed { width: 1 },
            ));
        }
        chart.add(Series::new(
            &format!("SPH H/dx={n}, {label}"),
            t,
            h,
            PALETTE[k + 1],
            Style::Line {
                width: if k == 0 { 2 } else { 1 },
            },
        ));
        results.push(serde_json::json!({
            "hydrostatic_correction": corr, "start": start,
            "max_abs_head_error_over_delta": err,
            "max_abs_mean_level_head_error_over_delta": err_mean,
            "head_ratio_end": residual, "analytic_head_ratio_end": reference::drain_head(t_end, l, w, delta, g) / delta,
            "wall_s": s.wall_s, "steps": s.steps, "fluid_particles_start": series.first().map(|x| x.d.fluid_particles),
            "stopped": s.error, "summary": s,
        }));
    }
    let ts: Vec<f64> = (0..=300).map(|i| t_end * i as f64 / 300.0).collect();
    let ha: Vec<f64> = ts
        .iter()
        .map(|&t| reference::drain_head(t, l, w, delta, g) / delta)
        .collect();
    chart.add(Series::new(
        "analytic (13)-(14)",
        ts,
        ha,
        PALETTE[0],
        Style::Dashed { width: 2 },
    ));
    chart.add(Series::new(
        "paper table",
        reference::DRAIN_TIME_S.to_vec(),
        reference::DRAIN_HEAD_RATIO.to_vec(),
        [0, 0, 0],
        Style::Markers { radius: 4 },
    ));
    let png = opts.out.join("drain_head.png");
    chart.save(&png).map_err(|e| io_err(&png, e))?;
    let v = serde_json::json!({ "case": "drain", "h_over_dx": n, "runs": results });
    write_json(&opts.out, &v)?;
    let f = |k: usize, key: &str| v["runs"][k][key].as_f64().unwrap_or(f64::NAN);
    println!(
        "drain H/dx={n}: with Pi max|h-h_an|/delta = {:.4} (centre line), {:.4} (reservoir mean), h/delta(end) = {:.3} (analytic {:.3}); without Pi h/delta(end) = {:.3}; with Pi from still water {:.4} (centre line), {:.4} (mean)",
        f(0, "max_abs_head_error_over_delta"),
        f(0, "max_abs_mean_level_head_error_over_delta"),
        f(0, "head_ratio_end"),
        f(0, "analytic_head_ratio_end"),
        f(1, "head_ratio_end"),
        f(2, "max_abs_head_error_over_delta"),
        f(2, "max_abs_mean_level_head_error_over_delta"),
    );
    Ok(v)
}

/// Metrics of a weir run against the paper (case D).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct WeirMetrics {
    /// H/Δx.
    pub h_over_dx: f64,
    /// Mean far-field (gauge) level over the last 0.5 s (m).
    pub upstream_level: f64,
    /// Its relative error against 0.52 m.
    pub level_error: f64,
    /// Mean head over the last 0.5 s (m).
    pub head: f64,
    /// Mean weir discharge over the last 0.5 s (m²/s).
    pub weir_discharge: f64,
    /// Its relative error against the inflow.
    pub discharge_error: f64,
    /// Discharge coefficient from the computed head: q / ((2/3) sqrt(2g) h^1.5).
    pub cd_sph: f64,
    /// (12)'s coefficient 0.611 + 0.075 h/w at the computed head.
    pub cd_law: f64,
    /// Relative difference.
    pub cd_error: f64,
    /// Mean |Z_sph − Z_upper| over −1 < X < 2 (in h0).
    pub upper_nappe_error: f64,
    /// Mean |Z_sph − Z_lower| over 0 < X < 1.5 (in h0).
    pub lower_nappe_error: f64,
    /// Columns compared (upper, lower).
    pub nappe_columns: (usize, usize),
    /// Wall seconds.
    pub wall_s: f64,
    /// Steps.
    pub steps: u64,
    /// Fluid particles at the start.
    pub fluid_particles_start: usize,
    /// Simulated time (s).
    pub t_end: f64,
}

/// Nappe profile errors (mean |ΔZ| in h0) of the current state; also returns the SPH profile points.
pub fn nappe_errors(
    sim: &mut weirsph::Simulation,
    crest_x: f64,
    crest_z: f64,
    h0: f64,
) -> ((f64, usize), (f64, usize), Vec<weirsph::sph::gauges::Column>) {
    let dx = sim.dx();
    // The solid under a column: the highest wall block containing x.
    let walls = sim.scene().wall.clone();
    let floor = |x: f64| {
        walls
            .iter()
            .filter(|b| b.x[0] <= x && x <= b.x[1])
            .map(|b| b.z[1])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let mut prof = weirsph::sph::gauges::surface_profiles(
        sim.particles(),
        crest_x - 1.0 * h0,
        crest_x + 2.0 * h0,
        dx,
        &floor,
    );
    // The lower nappe from the colour function, which a void inside the
    // jet (particle disorder near the crest) does not break: going down
    // from the upper surface, the first level where the colour falls below
    // ½ and stays below it for Δx, above the solid.
    let step = 0.25 * dx;
    for c in prof.iter_mut() {
        let (x, up) = (c.0, c.1);
        let bottom = floor(x).max(crest_z - 2.0 * h0);
        let n = ((up - bottom) / step).floor().max(0.0) as usize;
        let pts: Vec<(f64, f64)> = (0..=n).map(|k| (x, up - k as f64 * step)).collect();
        let col = sim.colour_at(&pts);
        let run = (dx / step).round() as usize;
        let mut lower = None;
        let mut was_wet = false;
        let mut k = 0;
        while k < col.len() {
            if col[k] >= 0.5 {
                was_wet = true;
            } else if was_wet {
                let end = (k + run).min(col.len());
                if end - k == run && col[k..end].iter().all(|&v| v < 0.5) {
                    // Linear interpolation of the ½ crossing.
                    let (a, b) = (col[k - 1], col[k]);
                    let f = (a - 0.5) / (a - b);
                    lower = Some(pts[k - 1].1 - f * step);
                    break;
                }
            }
            k += 1;
        }
        c.2 = lower;
    }
    let (mut su, mut nu, mut sl, mut nl) = (0.0, 0, 0.0, 0);
    for &(x, up, lo) in &prof {
        let xx = (x - crest_x) / h0;
        if xx > -1.0 && xx < 2.0 {
            su += ((up - crest_z) / h0 - reference::poly(&reference::LODOMEZ_UPPER, xx)).abs();
            nu += 1;
        }
        if xx > 0.0 && xx < 1.5 {
            if let Some(lo) = lo {
                sl += ((lo - crest_z) / h0 - reference::poly(&reference::LODOMEZ_LOWER, xx)).abs();
                nl += 1;
            }
        }
    }
    let m = |s: f64, n: usize| if n > 0 { s / n as f64 } else { f64::NAN };
    ((m(su, nu), nu), (m(sl, nl), nl), prof)
}

/// Case D: far-field level, discharge, discharge coefficient, nappes (Fig. 9),
/// particle pressure fields (Fig. 7).
pub fn weir(opts: &ValidateOptions) -> Result<WeirMetrics> {
    std::fs::create_dir_all(&opts.out).map_err(|e| io_err(&opts.out, e))?;
    let n = opts
        .h_over_dx
        .as_ref()
        .and_then(|v| v.first().copied())
        .unwrap_or(80.0);
    let mut scene = scene_at(weirsph::scene::PAPER_WEIR, opts, Some(n))?;
    scene.scheme.hydrostatic_correction = opts.correction;
    let t_end = scene.t_end();
    let wcfg = scene
        .weir
        .clone()
        .ok_or_else(|| Error::Input("weir scene has no [weir]".into()))?;
    let (crest_x, crest_z, h0, w) = (
        wcfg.crest_x,
        wcfg.bed_z + wcfg.height,
        wcfg.design_head,
        wcfg.height,
    );
    let g = scene.physics.g;
    let q_in = scene
        .inflow
        .as_ref()
        .map(|f| f.q)
        .unwrap_or(reference::WEIR_Q);
    let rho_g_h = scene.physics.rho0 * g * reference::WEIR_LEVEL;
    let mut sim = weirsph::Simulation::new(scene.clone())?;
    if let Some(t) = opts.threads {
        sim.set_threads(t)?;
    }
    let fluid0 = sim.particles().count(Kind::Fluid);
    let start = std::time::Instant::now();
    let mut prog = runner::Progress::new(&format!("validate weir H/dx={n}"), opts.progress);
    let mut marks: Vec<f64> = [0.3, 0.59, t_end]
        .into_iter()
        .filter(|&t| t <= t_end)
        .collect();
    marks.dedup();
    let dt_out = scene.time.output_interval.unwrap_or(0.01);
    let (mut acc_level, mut acc_q, mut acc_head, mut cnt) = (0.0, 0.0, 0.0, 0);
    let mut t = 0.0;
    let mut series_t = Vec::new();
    let mut series_h = Vec::new();
    let mut series_q = Vec::new();
    while t < t_end - 1e-12 {
        t = (t + dt_out).min(t_end);
        sim.advance_to(t)?;
        let o = sim.outputs();
        series_t.push(t);
        series_h.push(o.weir_head);
        series_q.push(o.weir_discharge);
        if t >= t_end - 0.5 - 1e-9 {
            acc_level += o.upstream_level;
            acc_q += o.weir_discharge;
            acc_head += o.weir_head;
            cnt += 1;
        }
        if let Some(&m) = marks.first() {
            if t >= m - 1e-9 {
                marks.remove(0);
                let title = format!("Weir H/dx={n}, t = {t:.2} s: p/(rho g H) (Fig. 7)");
                fluid_pressure_png(
                    &mut sim,
                    rho_g_h,
                    &title,
                    &opts.out.join(format!("weir_pressure_t{t:.2}.png")),
                )?;
            }
        }
        prog.update(t, t_end, sim.steps());
    }
    prog.finish();
    let wall_s = start.elapsed().as_secs_f64();
    let cntf = cnt.max(1) as f64;
    let (level, q, head) = (acc_level / cntf, acc_q / cntf, acc_head / cntf);
    let (cd_sph, cd_law) = discharge_coefficients(q, head, w, g);
    let ((eu, nu), (el, nl), prof) = nappe_errors(&mut sim, crest_x, crest_z, h0);
    // Fig. 9: SPH free surfaces against the Lodomez fits.
    let mut fig = Chart::new(
        &format!("Nappes at t = {t_end:.2} s, H/dx={n} (paper Fig. 9)"),
        "X = x/h0",
        "Z = z/h0",
    )
    .equal_aspect(true);
    let (ux, uz): (Vec<f64>, Vec<f64>) = prof
        .iter()
        .map(|&(x, u, _)| ((x - crest_x) / h0, (u - crest_z) / h0))
        .unzip();
    let (lx, lz): (Vec<f64>, Vec<f64>) = prof
        .iter()
        .filter_map(|&(x, _, l)| l.map(|l| ((x - crest_x) / h0, (l - crest_z) / h0)))
        .unzip();
    fig.add(Series::new(
        "SPH upper surface",
        ux,
        uz,
        PALETTE[0],
        Style::Markers { radius: 3 },
    ));
    fig.add(Series::new(
        "SPH lower nappe",
        lx,
        lz,
        PALETTE[1],
        Style::Markers { radius: 3 },
    ));
    let xs_u: Vec<f64> = (0..=60).map(|i| -1.0 + 3.0 * i as f64 / 60.0).collect();
    let zs_u: Vec<f64> = xs_u
        .iter()
        .map(|&x| reference::poly(&reference::LODOMEZ_UPPER, x))
        .collect();
    let xs_l: Vec<f64> = (0..=60).map(|i| 1.5 * i as f64 / 60.0).collect();
    let zs_l: Vec<f64> = xs_l
        .iter()
        .map(|&x| reference::poly(&reference::LODOMEZ_LOWER, x))
        .collect();
    fig.add(Series::new(
        "Lodomez 2014 upper (15)",
        xs_u,
        zs_u,
        PALETTE[2],
        Style::Line { width: 2 },
    ));
    fig.add(Series::new(
        "Lodomez 2014 lower (16)",
        xs_l,
        zs_l,
        PALETTE[3],
        Style::Line { width: 2 },
    ));
    let png = opts.out.join("weir_nappes.png");
    fig.save(&png).map_err(|e| io_err(&png, e))?;
    time_chart(
        &format!("Weir H/dx={n}: head and discharge"),
        "head (m), discharge (m2/s)",
        &series_t,
        &[("weir head", series_h), ("weir discharge", series_q)],
        &opts.out.join("weir_head_discharge.png"),
    )?;
    section_profiles(&mut sim, &prof, crest_x, crest_z, h0, &opts.out)?;
    let m = WeirMetrics {
        h_over_dx: n,
        upstream_level: level,
        level_error: (level - reference::WEIR_LEVEL) / reference::WEIR_LEVEL,
        head,
        weir_discharge: q,
        discharge_error: (q - q_in) / q_in,
        cd_sph,
        cd_law,
        cd_error: (cd_sph - cd_law) / cd_law,
        upper_nappe_error: eu,
        lower_nappe_error: el,
        nappe_columns: (nu, nl),
        wall_s,
        steps: sim.steps(),
        fluid_particles_start: fluid0,
        t_end,
    };
    write_json(
        &opts.out,
        &serde_json::json!({ "case": "weir", "metrics": m }),
    )?;
    println!("{}", serde_json::to_string_pretty(&m).unwrap_or_default());
    Ok(m)
}

/// Case C: the weir-gate state at 0.28 s (the paper's Fig. 5), with the
/// orifice (gate) discharge coefficient `Cd = q_gate / (a sqrt(2 g (h − z_c)))`
/// and the overflow's coefficient from (12)'s form.
pub fn weir_gate(opts: &ValidateOptions) -> Result<serde_json::Value> {
    std::fs::create_dir_all(&opts.out).map_err(|e| io_err(&opts.out, e))?;
    let n = opts.h_over_dx.as_ref().and_then(|v| v.first().copied());
    let mut scene = scene_at("weir-gate", opts, n)?;
    scene.scheme.hydrostatic_correction = opts.correction;
    let t_end = scene.t_end();
    let g = scene.physics.g;
    let (a, zc) = (0.02, 0.04);
    let wcfg = scene
        .weir
        .clone()
        .ok_or_else(|| Error::Input("weir-gate scene has no [weir]".into()))?;
    let mut sim = weirsph::Simulation::new(scene.clone())?;
    if let Some(t) = opts.threads {
        sim.set_threads(t)?;
    }
    let start = std::time::Instant::now();
    let names = sim.line_names();
    let gate_k = names
        .iter()
        .position(|s| s == "q_gate")
        .ok_or_else(|| Error::Input("no q_gate line".into()))?;
    let (mut t, mut acc_cd, mut acc_cw, mut cnt) = (0.0, 0.0, 0.0, 0);
    let (mut ts, mut qg, mut qw) = (Vec::new(), Vec::new(), Vec::new());
    while t < t_end - 1e-12 {
        t = (t + 0.01).min(t_end);
        sim.advance_to(t)?;
        let o = sim.outputs();
        let level = o.upstream_level;
        let q_gate = o.line_discharges.get(gate_k).copied().unwrap_or(0.0);
        ts.push(t);
        qg.push(q_gate);
        qw.push(o.weir_discharge);
        if t >= t_end - 0.1 - 1e-9 && level > zc {
            acc_cd += q_gate / (a * (2.0 * g * (level - zc)).sqrt());
            let h = (level - wcfg.height).max(1e-9);
            acc_cw += o.weir_discharge / (2.0 / 3.0 * (2.0 * g).sqrt() * h.powf(1.5));
            cnt += 1;
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let cd_gate = acc_cd / cnt.max(1) as f64;
    let cw = acc_cw / cnt.max(1) as f64;
    let rho_g_h = scene.physics.rho0 * g * scene.resolution.reference_depth;
    let title = format!("Weir + gate at t = {t_end:.2} s (paper Fig. 5)");
    fluid_pressure_png(&mut sim, rho_g_h, &title, &opts.out.join("weir_gate_t0.28.png"))?;
    time_chart(
        "Weir + gate: discharges",
        "q (m2/s)",
        &ts,
        &[("gate (underflow)", qg), ("weir (overflow)", qw)],
        &opts.out.join("weir_gate_discharges.png"),
    )?;
    let v = serde_json::json!({
        "case": "weir-gate", "h_over_dx": scene.resolution.reference_depth / sim.dx(), "t_end": t_end,
        "gate_discharge_coefficient": cd_gate, "weir_discharge_coefficient": cw,
        "upstream_level_end": sim.outputs().upstream_level, "wall_s": wall_s, "steps": sim.steps(),
        "fluid_particles_start": (scene.fluid[0].x[1] - scene.fluid[0].x[0]) * (scene.fluid[0].z[1] - scene.fluid[0].z[0]) / (sim.dx() * sim.dx()),
    });
    write_json(&opts.out, &v)?;
    println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    Ok(v)
}

/// The paper's Fig. 10: pressure p/(ρ g H_s) and horizontal velocity
/// U/sqrt(2 g h0) against height over the section depth, on section w-w
/// (through the crest, depth H_w above it) and m-m (through the lower-nappe
/// apex, depth H_m between the nappes). Reference measurements (Rajaratnam &
/// Muralidhar 1971) are not in the crate's reference set; the SPH profiles
/// are plotted in the paper's normalisation and written to `sections.csv`.
fn section_profiles(
    sim: &mut weirsph::Simulation,
    prof: &[(f64, f64, Option<f64>)],
    crest_x: f64,
    crest_z: f64,
    h0: f64,
    out: &Path,
) -> Result<()> {
    let g = sim.scene().physics.g;
    let rho0 = sim.scene().physics.rho0;
    let dx = sim.dx();
    let upper_at = |x: f64| {
        prof.iter()
            .min_by(|a, b| (a.0 - x).abs().total_cmp(&(b.0 - x).abs()))
            .map(|p| p.1)
    };
    let apex = prof
        .iter()
        .filter(|p| p.0 > crest_x)
        .filter_map(|p| p.2.map(|l| (p.0, l, p.1)))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    let mut sections = Vec::new();
    if let Some(top) = upper_at(crest_x + 0.5 * dx) {
        sections.push(("w-w", crest_x + 0.5 * dx, crest_z, top));
    }
    if let Some((xm, zm, top)) = apex {
        sections.push(("m-m", xm, zm, top));
    }
    let mut pc = Chart::new(
        "Sections (paper Fig. 10): pressure",
        "p / (rho g H_s)",
        "(z - z_0) / H_s",
    );
    let mut uc = Chart::new(
        "Sections (paper Fig. 10): velocity",
        "U / sqrt(2 g h0)",
        "(z - z_0) / H_s",
    );
    let mut csv = String::from("section,x,z,eta,p_norm,u_norm\n");
    for (k, (name, x, z0, top)) in sections.iter().enumerate() {
        let hs = top - z0;
        if hs <= dx {
            continue;
        }
        let pts: Vec<(f64, f64)> = (0..=20).map(|i| (*x, z0 + hs * i as f64 / 20.0)).collect();
        let vals = sim.sample_points(&pts);
        let (mut eta, mut pn, mut un) = (Vec::new(), Vec::new(), Vec::new());
        for ((_, z), v) in pts.iter().zip(vals) {
            if let Some([p, u, _]) = v {
                let e = (z - z0) / hs;
                eta.push(e);
                pn.push(p / (rho0 * g * hs));
                un.push(u / (2.0 * g * h0).sqrt());
                let _ = writeln!(
                    csv,
                    "{name},{x:.5},{z:.5},{e:.4},{:.5},{:.5}",
                    p / (rho0 * g * hs),
                    u / (2.0 * g * h0).sqrt()
                );
            }
        }
        pc.add(Series::new(
            &format!("{name} (H_s = {hs:.3} m)"),
            pn,
            eta.clone(),
            PALETTE[k],
            Style::LineMarkers {
                width: 2,
                radius: 3,
            },
        ));
        uc.add(Series::new(
            &format!("{name} (H_s = {hs:.3} m)"),
            un,
            eta,
            PALETTE[k],
            Style::LineMarkers {
                width: 2,
                radius: 3,
            },
        ));
    }
    let cp = out.join("sections.csv");
    std::fs::write(&cp, csv).map_err(|e| io_err(&cp, e))?;
    for (c, f) in [
        (pc, "weir_sections_pressure.png"),
        (uc, "weir_sections_velocity.png"),
    ] {
        let p = out.join(f);
        c.save(&p).map_err(|e| io_err(&p, e))?;
    }
    Ok(())
}
