//! The discharge law (12) of a sharp-crested weir (Rehbock) and the
//! inflow a scene accepts ([`InflowLimits`], [`Scene::check_inflow`]).

use super::{Scene, INFLOW_HEADROOM, INFLOW_MAX_MACH};
use crate::error::{Error, Result};

/// The discharge law (12): q per unit width (m²/s) of a full-width
/// sharp-crested weir of height `w` under head `h0`.
pub fn rehbock_discharge(g: f64, w: f64, h0: f64) -> f64 {
    if h0 <= 0.0 {
        return 0.0;
    }
    2.0 * (2.0 * g).sqrt() / 3.0 * (0.611 + 0.075 * h0 / w) * h0.powf(1.5)
}

/// The head h0 that (12) gives for discharge `q` (bisection).
pub fn rehbock_head(g: f64, w: f64, q: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 10.0 * w.max(1.0));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if rehbock_discharge(g, w, mid) < q {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The inflow a scene accepts ([`Scene::inflow_limits`]); depths are above
/// the inflow bed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InflowLimits {
    /// Shallowest h_in (m): the weir crest (0 without a weir): the
    /// reservoir behind a weir never drains below its crest, and an inflow
    /// below the reservoir's surface is flooded by it.
    pub depth_min: f64,
    /// Deepest h_in (m), also the highest reservoir level (12) may give:
    /// the domain top less [`INFLOW_HEADROOM`] of the height above the bed.
    pub depth_max: f64,
    /// Fastest inflow q/h_in (m/s): [`INFLOW_MAX_MACH`] · c0.
    pub speed_max: f64,
    /// Largest q (m²/s): the least of the discharge (12) with the
    /// reservoir at `depth_max` (with a weir) and `speed_max · depth_max`.
    pub q_max: f64,
    /// Weir crest above the inflow bed (m), with a weir.
    pub crest: Option<f64>,
    /// Domain top (m).
    pub top: f64,
    /// Inflow bed (m).
    pub bed: f64,
}

impl Scene {
    /// What the scene's inflow accepts (None without an inflow), from the
    /// geometry and c0 alone (see [`InflowLimits`]).
    pub fn inflow_limits(&self) -> Option<InflowLimits> {
        let f = self.inflow.as_ref()?;
        let top = self.domain_box()[1][1];
        let depth_max = (1.0 - INFLOW_HEADROOM) * (top - f.bed_z);
        let speed_max = INFLOW_MAX_MACH * self.c0();
        let weir = self
            .weir
            .as_ref()
            .map(|w| (w.height, w.bed_z + w.height - f.bed_z));
        let q_speed = speed_max * depth_max.max(0.0);
        let q_law = weir.map_or(f64::INFINITY, |(w, crest)| {
            rehbock_discharge(self.physics.g, w, depth_max - crest)
        });
        Some(InflowLimits {
            depth_min: weir.map_or(0.0, |(_, crest)| crest.max(0.0)),
            depth_max,
            speed_max,
            q_max: q_law.min(q_speed),
            crest: weir.map(|(_, c)| c),
            top,
            bed: f.bed_z,
        })
    }

    /// Checks an inflow (q m²/s, h_in m) at spacing `dx` against
    /// [`Scene::inflow_limits`] and the checks that tie q, h_in and Δx
    /// together: the inflow speed q/(rows Δx) ≤ c0/10 (rows =
    /// max(1, round(h_in/Δx)), the buffer's rows); with a weir, the
    /// reservoir level that (12) gives for q at most Δx above the buffer's
    /// top. A buffer under the reservoir's surface by more has the
    /// reservoir spill back over it and out of the domain (measured on
    /// `weir`, 3 s: 1.25 Δx under ran, 2 Δx under stopped, at H/Δx 10 and
    /// 20). Only the inputs are checked, not the water standing at the
    /// inflow now: a master lowering h_in with q faster than the reservoir
    /// drains puts the buffer under it for a while. An error names the
    /// value, the bound and why.
    pub fn check_inflow(&self, q: f64, h_in: f64, dx: f64) -> Result<()> {
        // Bounds rounded for display (modelDescription.xml) pass.
        const SLACK: f64 = 1e-9;
        let bad = |m: String| Err(Error::Input(m));
        if !(q.is_finite() && q >= 0.0) {
            return bad(format!(
                "inflow discharge q must be finite and ≥ 0, got {q}"
            ));
        }
        if !(h_in.is_finite() && h_in > 0.0) {
            return bad(format!(
                "inflow depth h_in must be finite and > 0, got {h_in}"
            ));
        }
        let Some(l) = self.inflow_limits() else {
            return Ok(());
        };
        let headroom = format!(
            "the domain top z = {} m less {:.0} % headroom above the inflow bed z = {} m",
            l.top,
            100.0 * INFLOW_HEADROOM,
            l.bed
        );
        if h_in > l.depth_max + SLACK {
            return bad(format!(
                "inflow depth h_in = {h_in} m is above {:.4} m, the deepest this scene accepts: {headroom}",
                l.depth_max
            ));
        }
        if h_in < l.depth_min - SLACK {
            return bad(format!(
                "inflow depth h_in = {h_in} m is below the weir crest, {:.4} m above the inflow bed: the reservoir, which never drains below the crest, would flood the inflow",
                l.depth_min
            ));
        }
        if q > l.q_max + SLACK {
            let why = if l.crest.is_some() && l.q_max < l.speed_max * l.depth_max {
                format!("by the discharge law (12) a larger q holds the reservoir above {:.4} m, {headroom}", l.depth_max)
            } else {
                format!(
                    "a larger q needs an inflow faster than c0/10 = {:.4} m/s even at the deepest h_in",
                    l.speed_max
                )
            };
            return bad(format!(
                "inflow discharge q = {q} m²/s is above {:.4} m²/s, the largest this scene accepts: {why}",
                l.q_max
            ));
        }
        let rows = (h_in / dx).round().max(1.0);
        let depth = rows * dx;
        let u = q / depth;
        if u > l.speed_max + SLACK {
            return bad(format!(
                "inflow speed q/h_in = {u:.4} m/s (q = {q} m²/s over {rows} rows of Δx = {dx:.5} m for h_in = {h_in} m) exceeds c0/10 = {:.4} m/s, the weakly-compressible limit: raise h_in or lower q",
                l.speed_max
            ));
        }
        if let (Some(crest), Some(w)) = (l.crest, &self.weir) {
            let level = crest + rehbock_head(self.physics.g, w.height, q);
            if level > depth + dx + SLACK {
                return bad(format!(
                    "the reservoir that q = {q} m²/s holds by the discharge law (12) stands {level:.4} m above the inflow bed, more than Δx = {dx:.5} m over the inflow's top row at {depth:.4} m (h_in = {h_in} m): the reservoir would spill back over the inflow buffer; raise h_in to at least {level:.4} m or lower q"
                ));
            }
        }
        Ok(())
    }
}
