//! Case B: the draining reservoir against the analytic solution.

use super::*;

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
