//! Case C: the weir with an upstream gate (the pressure and velocity
//! sections, the particle figure at 0.28 s).

use super::*;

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
    fluid_pressure_png(
        &mut sim,
        rho_g_h,
        &title,
        &opts.out.join("weir_gate_t0.28.png"),
    )?;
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
