//! Geometry setters (resolution, end time, the weir plate, the flume
//! length) and the computation box.

use super::{rehbock_discharge, rehbock_head, HOverDx, Scene};
use crate::error::{scene_err, Result};

impl Scene {
    /// Sets the resolution to H/Δx = `n` (clears an explicit `dx`).
    pub fn set_h_over_dx(&mut self, n: f64) -> Result<()> {
        self.resolution.h_over_dx = Some(HOverDx::Value(n));
        self.resolution.target_cd_error = None;
        self.resolution.dx = None;
        self.validate()
    }

    /// Sets the end time (s).
    pub fn set_t_end(&mut self, t: f64) -> Result<()> {
        self.time.t_end = Some(t);
        self.time.t_star_end = None;
        self.validate()
    }

    /// Moves and/or resizes the weir plate (a value ≤ 0 keeps that one): the
    /// bevelled wall block whose face is at the crest, the weir gauges, the
    /// upstream fluid block (to depth w + h0, h0 from (12) for the inflow's
    /// q, the discharge-law start) and the inflow depth follow.
    pub fn set_weir(&mut self, height: f64, crest_x: f64) -> Result<()> {
        let w = self
            .weir
            .clone()
            .ok_or_else(|| scene_err("weir", "the scene has no [weir] to change"))?;
        let h = if height > 0.0 { height } else { w.height };
        let x = if crest_x > 0.0 { crest_x } else { w.crest_x };
        if !(h.is_finite() && x.is_finite()) {
            return Err(scene_err("weir", "height and crest_x must be finite"));
        }
        let k = self
            .wall
            .iter()
            .position(|b| (b.x[0] - w.crest_x).abs() < 1e-9)
            .ok_or_else(|| scene_err("wall", "no wall block has its face at weir.crest_x"))?;
        let thick = self.wall[k].x[1] - self.wall[k].x[0];
        let b = &mut self.wall[k];
        b.x = [x, x + thick];
        b.z[1] = w.bed_z + h;
        b.anchor = Some([x, w.bed_z + h]);
        let q = self
            .inflow
            .as_ref()
            .map(|f| f.q)
            .unwrap_or_else(|| rehbock_discharge(self.physics.g, w.height, w.design_head));
        let h0 = rehbock_head(self.physics.g, h, q);
        for f in self
            .fluid
            .iter_mut()
            .filter(|f| (f.x[1] - w.crest_x).abs() < 1e-9)
        {
            f.x[1] = x;
            f.z[1] = w.bed_z + h + h0;
        }
        if let Some(inf) = &mut self.inflow {
            inf.depth = h + h0;
        }
        let wm = self.weir.as_mut().expect("checked above");
        wm.height = h;
        wm.crest_x = x;
        wm.design_head = h0;
        if self.outflow.as_ref().is_some_and(|o| o.x <= x + thick) {
            return Err(scene_err(
                "weir.crest_x",
                format!("the weir at x = {x} m must lie upstream of the outflow"),
            ));
        }
        self.validate()
    }

    /// Sets the flume length from the inflow to the outflow threshold (m).
    pub fn set_flume_length(&mut self, length: f64) -> Result<()> {
        let x_in = self.inflow.as_ref().map(|f| f.x).unwrap_or(0.0);
        let x_out = x_in + length;
        let crest = self.weir.as_ref().map(|w| w.crest_x).unwrap_or(x_in);
        if !(length.is_finite() && x_out > crest + 0.2) {
            return Err(scene_err(
                "flume_length",
                format!("must put the outflow at least 0.2 m past the weir, got {length} m"),
            ));
        }
        let o = self
            .outflow
            .as_mut()
            .ok_or_else(|| scene_err("outflow", "the scene has no outflow to move"))?;
        let old = o.x;
        o.x = x_out;
        if let Some(d) = &mut self.domain {
            d.x[1] += x_out - old;
        }
        for b in self.wall.iter_mut().filter(|b| b.x[1] >= old) {
            b.x[1] = b.x[1].max(x_out + 1.0);
        }
        self.validate()
    }

    /// The computation box [[x0, x1], [z0, z1]] (m): `domain`, or else the
    /// fluid blocks' bounds widened by (wall_layers + κ) Δx at the sides
    /// and the bottom and by the reference depth H at the top.
    pub fn domain_box(&self) -> [[f64; 2]; 2] {
        self.domain_box_at(self.dx())
    }

    pub(super) fn domain_box_at(&self, dx: f64) -> [[f64; 2]; 2] {
        if let Some(d) = &self.domain {
            return [d.x, d.z];
        }
        let m = (self.scheme.wall_layers as f64 + self.scheme.kappa) * dx;
        let f = &self.fluid;
        let x0 = f.iter().map(|f| f.x[0]).fold(f64::MAX, f64::min);
        let x1 = f.iter().map(|f| f.x[1]).fold(f64::MIN, f64::max);
        let z0 = f.iter().map(|f| f.z[0]).fold(f64::MAX, f64::min);
        let z1 = f.iter().map(|f| f.z[1]).fold(f64::MIN, f64::max);
        [
            [x0 - m, x1 + m],
            [z0 - m, z1 + self.resolution.reference_depth],
        ]
    }
}
