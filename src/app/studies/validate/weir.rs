//! Case D: the weir with inflow (the Lodomez nappe profiles, the head
//! and discharge against the laws (12)–(13)).

use super::*;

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
) -> (
    (f64, usize),
    (f64, usize),
    Vec<weirsph::sph::gauges::Column>,
) {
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
