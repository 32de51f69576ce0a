//! Case A: the hydrostatic tank (Table 1: the potential-energy drift with
//! and without Π at four resolutions; Fig. 3; the final states).

use super::*;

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
