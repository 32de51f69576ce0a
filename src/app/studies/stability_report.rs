//! The reports of the stability study ([`crate::studies::stability`]):
//! `stability.csv`, `stability.md` (a markdown table ready for the docs) and
//! `stability.png` (one panel per factor and case: the case's accuracy
//! metric against the factor's value, marker colour by outcome; failed and
//! rejected runs marked along the top of the panel with their stop time).

use crate::plot::{Chart, Series, Style};
use crate::studies::stability::{Case, Factor, RunRecord, Tolerances, BASE_C0_FACTOR, BASE_CFL};
use std::fmt::Write as _;
use std::path::Path;
use weirsph::error::{Error, Result};

/// A number, or an empty field where it does not apply (never "NaN").
fn num(v: f64, prec: usize) -> String {
    if v.is_finite() {
        format!("{v:.prec$e}")
    } else {
        String::new()
    }
}

/// The value of the varied factor as the reports show it.
pub fn value_text(r: &RunRecord) -> String {
    match r.variant.factor {
        Factor::Baseline => "—".into(),
        Factor::HydrostaticCorrection | Factor::DensityDiffusion => {
            if r.variant.value != 0.0 { "on" } else { "off" }.into()
        }
        _ => format!("{}", r.variant.value),
    }
}

/// `stability.csv`: one row per run.
pub fn csv(records: &[RunRecord]) -> String {
    let mut s = String::from(
        "case,factor,value,c0,outcome,outcome_group,stop_t,cause,wall_s,steps,\
         e_pot_drift,max_density_variation,initial_density_variation,pressure_noise,level_error,cd_error\n",
    );
    for r in records {
        let m = &r.metrics;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{:.3},{},{},{},{},{},{},{}",
            r.variant.case.name(),
            r.variant.factor.name(),
            r.variant.value,
            num(r.c0, 4),
            r.outcome.label().replace(',', ";"),
            r.outcome.group(),
            r.stop_t.map(|t| format!("{t:.6}")).unwrap_or_default(),
            r.cause.as_deref().unwrap_or("").replace(',', ";"),
            r.wall_s,
            r.steps,
            num(m.e_pot_drift, 4),
            num(m.max_density_variation, 4),
            num(m.initial_density_variation, 4),
            num(m.pressure_noise, 4),
            num(m.level_error, 4),
            num(m.cd_error, 4),
        );
    }
    s
}

/// A signed number in fixed notation for the markdown table ("" if NaN).
fn fixed(v: f64, prec: usize, pct: bool) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if pct {
        format!("{:+.prec$} %", 100.0 * v)
    } else {
        format!("{v:+.prec$}")
    }
}

/// `stability.md`: the table, with the tolerances stated above it.
pub fn markdown(records: &[RunRecord], tol: &Tolerances) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Tolerances of \"accurate\": tank |E_pot drift| ≤ {:.2e} (2× the baseline's) and max Δρ/ρ0 ≤ {:.0} %; \
         weir |Cd error| ≤ {:.0} %, |level error| ≤ {:.0} %, max Δρ/ρ0 ≤ {:.0} %.\n",
        tol.tank_drift,
        100.0 * tol.tank_density,
        100.0 * tol.weir_cd,
        100.0 * tol.weir_level,
        100.0 * tol.weir_density
    );
    s.push_str(
        "| case | factor | value | c0 (m/s) | outcome | stop t (s) | cause | steps | wall s | E_pot drift | max Δρ/ρ0 | p noise | level err | Cd err |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in records {
        let m = &r.metrics;
        let cause = r
            .cause
            .as_deref()
            .unwrap_or("")
            .replace('|', "/")
            .replace("scene field ", "");
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {:.1} | {} | {} | {} | {} | {} |",
            r.variant.case.name(),
            r.variant.factor.name(),
            value_text(r),
            if r.c0.is_finite() {
                format!("{:.1}", r.c0)
            } else {
                String::new()
            },
            r.outcome.label(),
            r.stop_t.map(|t| format!("{t:.4}")).unwrap_or_default(),
            cause,
            r.steps,
            r.wall_s,
            fixed(m.e_pot_drift, 5, false),
            if m.max_density_variation.is_finite() {
                format!("{:.2} %", 100.0 * m.max_density_variation)
            } else {
                String::new()
            },
            if m.pressure_noise.is_finite() {
                format!("{:.4}", m.pressure_noise)
            } else {
                String::new()
            },
            fixed(m.level_error, 2, true),
            fixed(m.cd_error, 2, true),
        );
    }
    s
}

/// Outcome groups in the chart: label, colour.
const GROUPS: [(&str, [u8; 3]); 5] = [
    ("accurate", [44, 160, 44]),
    ("inaccurate", [255, 127, 14]),
    ("failed", [214, 39, 40]),
    ("rejected", [110, 110, 110]),
    ("bug", [148, 103, 189]),
];

/// The accuracy metric a case is plotted with.
fn metric(case: Case, r: &RunRecord) -> f64 {
    match case {
        Case::Tank => r.metrics.e_pot_drift.abs(),
        Case::Weir => r.metrics.cd_error.abs(),
    }
}

/// The x position of a run in a panel, if it belongs there.
fn x_of(panel: usize, r: &RunRecord, base_n: f64) -> Option<f64> {
    let v = &r.variant;
    match (panel, v.factor) {
        (0, Factor::Baseline) => Some(0.0),
        (0, Factor::HydrostaticCorrection) => Some(1.0),
        (0, Factor::DensityDiffusion) => Some(2.0),
        (1, Factor::Baseline) => Some(BASE_CFL),
        (1, Factor::Cfl) => Some(v.value),
        (2, Factor::Baseline) => Some(BASE_C0_FACTOR),
        (2, Factor::C0Factor) => Some(v.value),
        (3, Factor::Baseline) => Some(base_n),
        (3, Factor::HOverDx) => Some(v.value),
        _ => None,
    }
}

const PANELS: [(&str, bool); 4] = [
    ("0 baseline, 1 Pi off, 2 diffusion off", false),
    ("CFL", true),
    ("c0 / u_ref", true),
    ("H/dx", false),
];

/// The chart: a row of four panels per case, tiled into one image.
/// The dashed line in each panel is the accuracy tolerance of the plotted metric.
pub fn chart(records: &[RunRecord], tol: &Tolerances, base_n: [f64; 2]) -> (u32, u32, Vec<u8>) {
    let (pw, ph) = (440u32, 330u32);
    let cases = [Case::Tank, Case::Weir];
    let (w, h) = (pw * PANELS.len() as u32, ph * cases.len() as u32);
    let mut img = vec![255u8; (w * h * 3) as usize];
    for (row, &case) in cases.iter().enumerate() {
        let mine: Vec<&RunRecord> = records.iter().filter(|r| r.variant.case == case).collect();
        let finite: Vec<f64> = mine
            .iter()
            .filter(|r| matches!(r.outcome.group(), "accurate" | "inaccurate"))
            .map(|r| metric(case, r).max(1e-6))
            .filter(|v| v.is_finite())
            .collect();
        let lo = finite
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min)
            .min(1e-3)
            / 3.0;
        let hi = finite.iter().cloned().fold(0.0, f64::max).max(1e-2) * 30.0;
        let top = hi / 3.0;
        let tol_y = match case {
            Case::Tank => tol.tank_drift,
            Case::Weir => tol.weir_cd,
        };
        let y_label = match case {
            Case::Tank => "|E_pot drift|",
            Case::Weir => "|Cd error|",
        };
        for (col, &(x_label, log_x)) in PANELS.iter().enumerate() {
            let title = if col == 0 {
                format!("{}: switches", case.name())
            } else {
                format!("{}: {x_label}", case.name())
            };
            let mut c = Chart::new(&title, x_label, y_label)
                .size(pw, ph)
                .log_x(log_x)
                .log_y(true)
                .y_range(lo, hi);
            if col == 0 {
                c = c.x_range(-0.5, 4.0);
            }
            for (gname, colour) in GROUPS {
                let sel: Vec<(f64, f64, String)> = mine
                    .iter()
                    .filter(|r| r.outcome.group() == gname)
                    .filter_map(|r| {
                        let x = x_of(col, r, base_n[row])?;
                        let (y, lab) = match gname {
                            "accurate" | "inaccurate" => (metric(case, r).max(1e-6), String::new()),
                            "failed" => {
                                (top, r.stop_t.map(|t| format!("{t:.2}")).unwrap_or_default())
                            }
                            _ => (top, "rej.".into()),
                        };
                        y.is_finite().then_some((x, y, lab))
                    })
                    .collect();
                if sel.is_empty() && col != 0 {
                    continue;
                }
                let label = match (col, gname) {
                    (0, "failed") => "failed (at top, stop t)",
                    (0, "rejected") => "rejected (at top)",
                    (0, g) => g,
                    _ => "",
                };
                c.add(
                    Series::new(
                        label,
                        sel.iter().map(|p| p.0).collect(),
                        sel.iter().map(|p| p.1).collect(),
                        colour,
                        Style::Markers { radius: 5 },
                    )
                    .with_point_labels(sel.iter().map(|p| p.2.clone()).collect()),
                );
            }
            let xs: Vec<f64> = mine
                .iter()
                .filter_map(|r| x_of(col, r, base_n[row]))
                .collect();
            let (x0, x1) = if col == 0 {
                (-0.5, 4.0)
            } else {
                let lo = xs.iter().cloned().fold(f64::INFINITY, f64::min);
                let hi = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                if log_x {
                    (lo / 1.3, hi * 1.3)
                } else {
                    (lo - 1.0, hi + 1.0)
                }
            };
            c.add(Series::new(
                if col == 0 { "tolerance" } else { "" },
                vec![x0, x1],
                vec![tol_y; 2],
                [40, 40, 40],
                Style::Dashed { width: 1 },
            ));
            let buf = c.render();
            let (cw, chh) = c.dims();
            for y in 0..chh.min(ph) {
                let src = (y * cw * 3) as usize;
                let dst = (((row as u32 * ph + y) * w + col as u32 * pw) * 3) as usize;
                let n = (cw.min(pw) * 3) as usize;
                img[dst..dst + n].copy_from_slice(&buf[src..src + n]);
            }
        }
    }
    (w, h, img)
}

/// Writes `stability.csv`, `stability.md` and `stability.png` into `out`.
pub fn write_all(out: &Path, records: &[RunRecord], tol: &Tolerances) -> Result<()> {
    let io = |p: &Path, e: std::io::Error| Error::Io(format!("{}: {e}", p.display()));
    let p = out.join("stability.csv");
    std::fs::write(&p, csv(records)).map_err(|e| io(&p, e))?;
    let p = out.join("stability.md");
    std::fs::write(&p, markdown(records, tol)).map_err(|e| io(&p, e))?;
    let base_n = |case| crate::studies::stability::baseline(case, false).h_over_dx;
    let (w, h, img) = chart(records, tol, [base_n(Case::Tank), base_n(Case::Weir)]);
    let p = out.join("stability.png");
    crate::plot::png::write_rgb(&p, w, h, &img).map_err(|e| io(&p, e))?;
    Ok(())
}
