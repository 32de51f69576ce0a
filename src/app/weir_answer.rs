//! The weir's answer from a run's series: head, gauged discharge and the
//! discharge coefficient over the last window, and whether the flow had
//! settled there.
//!
//! The upstream level sloshes with a period of about 1 s (the reservoir's
//! first mode) and the nappe takes a few seconds to feed the downstream
//! flow, so a single sample is not the answer. The window is
//! [`SETTLE_WINDOW`] long (two sloshing periods, so the means average it
//! out) and the flow counts as settled there when, over that window,
//! - the gauged weir discharge is the inflow within [`TOL_WEIR_Q`] (no
//!   water is still being stored upstream),
//! - the downstream flow reaches the inflow within [`TOL_OUTFLOW_Q`]
//!   (scenes with an outflow), and
//! - the mean head differs from the previous window's by at most
//!   [`TOL_HEAD`] (a 0.5 % head change moves Cd by 0.75 %).
//!
//! The tolerances were set from the weir scene at H/Δx 20 and 40 run to 6 s:
//! 2 s means of the gauged discharge scatter by ±0.3 % about the inflow once
//! settled, the outflow by ±0.9 %, the head by ±0.45 % between windows.

use crate::series::Sample;

/// Window over which the answer is averaged (s).
pub const SETTLE_WINDOW: f64 = 2.0;
/// Accepted |mean weir discharge / mean inflow − 1| in a settled window.
pub const TOL_WEIR_Q: f64 = 0.01;
/// Accepted |mean outflow / mean inflow − 1| in a settled window.
pub const TOL_OUTFLOW_Q: f64 = 0.015;
/// Accepted relative change of the mean head from the previous window.
pub const TOL_HEAD: f64 = 0.005;
pub use weirsph::sph::gauges::MIN_HEAD_OVER_DX;

/// The weir's answer over a window (`summary.json` → `weir`).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct WeirAnswer {
    /// Mean weir head over the window (m).
    pub head: f64,
    /// Mean gauged weir discharge over the window (m²/s).
    pub discharge: f64,
    /// Discharge coefficient of the measured head and discharge,
    /// q / ((2/3) sqrt(2g) h^1.5).
    pub cd: f64,
    /// (12)'s coefficient 0.611 + 0.075 h/w at the measured head.
    pub cd_law: f64,
    /// (cd − cd_law) / cd_law.
    pub cd_error: f64,
    /// Mean inflow discharge over the window (m²/s; 0 without an inflow).
    pub inflow: f64,
    /// Mean outflow discharge over the window (m²/s).
    pub outflow: f64,
    /// [t0, t1] of the window (s).
    pub window: [f64; 2],
    /// Whether the flow had settled in the window (see the module docs).
    pub settled: bool,
    /// Why not, if not settled (empty when settled).
    pub unsettled_because: String,
    /// The head in particle spacings, h/Δx (0 when not known); below
    /// [`MIN_HEAD_OVER_DX`] the answer is under-resolved.
    pub head_over_dx: f64,
}

impl WeirAnswer {
    /// The answer with its resolution: the head in spacings `dx`.
    pub fn at_spacing(mut self, dx: f64) -> WeirAnswer {
        self.head_over_dx = if dx > 0.0 { self.head / dx } else { 0.0 };
        self
    }

    /// Whether the head spans too few spacings for Cd (see [`MIN_HEAD_OVER_DX`]).
    pub fn under_resolved(&self) -> bool {
        self.head_over_dx > 0.0 && self.head_over_dx < MIN_HEAD_OVER_DX
    }
}

/// The discharge coefficient of a weir run, `q / ((2/3) sqrt(2g) h^1.5)` from
/// the measured discharge `q` (m²/s) and head `h` (m), and (12)'s coefficient
/// `0.611 + 0.075 h/w` at that head, for a weir of height `w` (m).
pub fn discharge_coefficients(q: f64, head: f64, w: f64, g: f64) -> (f64, f64) {
    let cd_sph = q / (2.0 / 3.0 * (2.0 * g).sqrt() * head.max(1e-9).powf(1.5));
    (cd_sph, 0.611 + 0.075 * head / w)
}

/// |e| ≤ tol, false for NaN (a missing window is not settled).
fn within(e: f64, tol: f64) -> bool {
    e.abs() <= tol
}

/// Mean of `f` over the samples with t in (t0, t1]; NaN if none.
fn mean(series: &[Sample], t0: f64, t1: f64, f: impl Fn(&Sample) -> f64) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in series
        .iter()
        .filter(|x| x.d.t > t0 + 1e-9 && x.d.t <= t1 + 1e-9)
    {
        s += f(x);
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

/// The answer over the last `window` seconds of `series`, for a weir of
/// height `w` (m) under gravity `g`; `has_outflow` adds the downstream
/// criterion. A run shorter than two windows is judged on what it has
/// (the head criterion then compares with the part before the window).
pub fn answer(series: &[Sample], window: f64, w: f64, g: f64, has_outflow: bool) -> WeirAnswer {
    let t1 = series.last().map_or(0.0, |s| s.d.t);
    let t0 = (t1 - window).max(0.0);
    let head = mean(series, t0, t1, |s| s.o.weir_head);
    let discharge = mean(series, t0, t1, |s| s.o.weir_discharge);
    let inflow = mean(series, t0, t1, |s| s.o.inflow_discharge);
    let outflow = mean(series, t0, t1, |s| s.o.outflow_discharge);
    let head_before = mean(series, (t0 - window).max(0.0), t0, |s| s.o.weir_head);
    let (cd, cd_law) = discharge_coefficients(discharge, head, w, g);
    let mut why = Vec::new();
    if t1 <= t0 || head.is_nan() {
        why.push("no samples".to_string());
    }
    if inflow > 0.0 {
        let e = discharge / inflow - 1.0;
        if !within(e, TOL_WEIR_Q) {
            why.push(format!(
                "weir discharge {:+.1} % off the inflow (> {:.1} %)",
                100.0 * e,
                100.0 * TOL_WEIR_Q
            ));
        }
        let e = outflow / inflow - 1.0;
        if has_outflow && !within(e, TOL_OUTFLOW_Q) {
            why.push(format!(
                "outflow {:+.1} % off the inflow (> {:.1} %)",
                100.0 * e,
                100.0 * TOL_OUTFLOW_Q
            ));
        }
    }
    let dh = head / head_before - 1.0;
    if head > 0.0 && head_before.is_nan() {
        why.push(format!(
            "no window of {window:.2} s before this one to compare the head with"
        ));
    } else if head > 0.0 && !within(dh, TOL_HEAD) {
        why.push(format!(
            "head changed {:+.2} % from the window before (> {:.1} %)",
            100.0 * dh,
            100.0 * TOL_HEAD
        ));
    }
    let fin = |v: f64| if v.is_finite() { v } else { 0.0 };
    WeirAnswer {
        head: fin(head),
        discharge: fin(discharge),
        cd: fin(cd),
        cd_law: fin(cd_law),
        cd_error: fin((cd - cd_law) / cd_law),
        inflow: fin(inflow),
        outflow: fin(outflow),
        window: [t0, t1],
        settled: why.is_empty(),
        unsettled_because: why.join("; "),
        head_over_dx: 0.0,
    }
}

impl std::fmt::Display for WeirAnswer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "weir over t = {:.2}–{:.2} s: head {:.4} m, discharge {:.4} m²/s (inflow {:.4}), \
             Cd {:.4} against (12) {:.4} ({:+.2} %); ",
            self.window[0],
            self.window[1],
            self.head,
            self.discharge,
            self.inflow,
            self.cd,
            self.cd_law,
            100.0 * self.cd_error
        )?;
        if self.settled {
            write!(f, "settled")?;
        } else {
            write!(f, "not settled: {}", self.unsettled_because)?;
        }
        if self.under_resolved() {
            write!(
                f,
                "; UNDER-RESOLVED: the head spans {:.1} spacings (< {MIN_HEAD_OVER_DX}), \
                 where Cd reads 7–60 % high; raise h_over_dx",
                self.head_over_dx
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(f: impl Fn(f64) -> (f64, f64, f64, f64)) -> Vec<Sample> {
        (0..=400)
            .map(|k| {
                let t = k as f64 * 0.025;
                let (h, q, qi, qo) = f(t);
                let mut s = Sample::default();
                s.d.t = t;
                s.o.weir_head = h;
                s.o.weir_discharge = q;
                s.o.inflow_discharge = qi;
                s.o.outflow_discharge = qo;
                s
            })
            .collect()
    }

    #[test]
    fn a_steady_weir_with_sloshing_is_settled_and_gives_the_laws_cd() {
        let (g, w, h) = (9.81, 0.3, 0.2);
        let q = 2.0 / 3.0 * (2.0 * g as f64).sqrt() * (0.611 + 0.075 * h / w) * h.powf(1.5);
        // A 1 s sloshing of 1 % in the head, whole periods in the window.
        let s = series(|t| {
            let sl = (2.0 * std::f64::consts::PI * t).sin();
            (h * (1.0 + 0.01 * sl), q, q, q)
        });
        let a = answer(&s, 2.0, w, g, true);
        assert!(a.settled, "{a}");
        assert_eq!(a.window, [8.0, 10.0]);
        assert!(a.cd_error.abs() < 1e-4, "{a}");
        assert!((a.cd_law - (0.611 + 0.075 * h / w)).abs() < 1e-5);
        // 0.2 m over spacings of 0.02 m is 10 spacings: resolved; over 0.05 m, 4.
        let fine = a.clone().at_spacing(0.02);
        assert!((fine.head_over_dx - 10.0).abs() < 0.02 && !fine.under_resolved());
        assert!(!fine.to_string().contains("UNDER-RESOLVED"));
        let coarse = a.at_spacing(0.05);
        assert!(coarse.under_resolved(), "{coarse}");
        assert!(coarse.to_string().contains("UNDER-RESOLVED"), "{coarse}");
    }

    #[test]
    fn a_rising_head_or_a_missing_outflow_is_not_settled() {
        let (g, w) = (9.81, 0.3);
        let rising = series(|t| (0.1 + 0.01 * t, 0.1, 0.1, 0.1));
        let a = answer(&rising, 2.0, w, g, true);
        assert!(!a.settled && a.unsettled_because.contains("head"), "{a}");
        let dry_downstream = series(|_| (0.2, 0.1, 0.1, 0.05));
        let a = answer(&dry_downstream, 2.0, w, g, true);
        assert!(!a.settled && a.unsettled_because.contains("outflow"), "{a}");
        // Without an outflow boundary the downstream criterion is off.
        assert!(answer(&dry_downstream, 2.0, w, g, false).settled);
        let storing = series(|_| (0.2, 0.09, 0.1, 0.1));
        let a = answer(&storing, 2.0, w, g, true);
        assert!(
            !a.settled && a.unsettled_because.contains("weir discharge"),
            "{a}"
        );
    }
}
