//! [`Scene::validate`]: every value checked, table by table, in the
//! order of the scene file; the error names the first bad field.

use super::{HOverDx, Scene, MIN_H_OVER_DX};
use crate::error::{scene_err, Result};

/// A positive finite number.
fn pos(v: f64, field: &str) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(scene_err(
            field,
            format!("must be a positive finite number, got {v}"),
        ))
    }
}

/// A span [low, high] with low < high.
fn span(v: [f64; 2], field: &str) -> Result<()> {
    if v[0].is_finite() && v[1].is_finite() && v[1] > v[0] {
        Ok(())
    } else {
        Err(scene_err(
            field,
            format!("must be [low, high] with low < high, got {v:?}"),
        ))
    }
}

impl Scene {
    /// Checks every value; the error names the first bad field.
    pub fn validate(&self) -> Result<()> {
        if self.name.trim().is_empty() {
            return Err(scene_err("name", "must not be empty"));
        }
        self.validate_resolution()?;
        self.validate_physics()?;
        self.validate_scheme()?;
        self.validate_time()?;
        self.validate_blocks()?;
        self.validate_weir()?;
        self.validate_open_boundaries()
    }

    /// The `[resolution]` table (and `"auto"`, which must be able to pick).
    fn validate_resolution(&self) -> Result<()> {
        let r = &self.resolution;
        pos(r.reference_depth, "resolution.reference_depth")?;
        if r.h_over_dx == Some(HOverDx::Auto) {
            if r.dx.is_some() {
                return Err(scene_err(
                    "resolution.dx",
                    "cannot be combined with h_over_dx = \"auto\"",
                ));
            }
            self.auto_resolution()?;
        } else if r.target_cd_error.is_some() {
            return Err(scene_err(
                "resolution.target_cd_error",
                "only applies with h_over_dx = \"auto\"",
            ));
        }
        if let Some(HOverDx::Value(n)) = r.h_over_dx {
            pos(n, "resolution.h_over_dx")?;
            if n < MIN_H_OVER_DX {
                return Err(scene_err(
                    "resolution.h_over_dx",
                    format!(
                        "must be ≥ {MIN_H_OVER_DX} (the finest is bounded by scheme.max_particles), got {n}"
                    ),
                ));
            }
        }
        if let Some(dx) = r.dx {
            pos(dx, "resolution.dx")?;
        }
        Ok(())
    }

    /// The `[physics]` table.
    fn validate_physics(&self) -> Result<()> {
        let p = &self.physics;
        pos(p.g, "physics.g")?;
        pos(p.rho0, "physics.rho0")?;
        if !(p.gamma.is_finite() && p.gamma >= 1.0) {
            return Err(scene_err(
                "physics.gamma",
                format!("must be ≥ 1, got {}", p.gamma),
            ));
        }
        if let Some(c0) = p.c0 {
            pos(c0, "physics.c0")?;
        }
        pos(p.c0_factor, "physics.c0_factor")?;
        if let Some(u) = p.u_ref {
            pos(u, "physics.u_ref")?;
        }
        Ok(())
    }

    /// The `[scheme]` table.
    fn validate_scheme(&self) -> Result<()> {
        let s = &self.scheme;
        pos(s.kappa, "scheme.kappa")?;
        if !(1.5..=5.0).contains(&s.kappa) {
            return Err(scene_err(
                "scheme.kappa",
                format!("must be within 1.5..5, got {}", s.kappa),
            ));
        }
        pos(s.cfl, "scheme.cfl")?;
        if s.cfl > 5.0 {
            return Err(scene_err(
                "scheme.cfl",
                format!("must be ≤ 5, got {}", s.cfl),
            ));
        }
        pos(s.force_factor, "scheme.force_factor")?;
        if s.wall_layers == 0 || s.wall_layers > 10 {
            return Err(scene_err(
                "scheme.wall_layers",
                format!("must be within 1..10, got {}", s.wall_layers),
            ));
        }
        if !(s.wall_offset.is_finite() && (0.0..=1.0).contains(&s.wall_offset)) {
            return Err(scene_err(
                "scheme.wall_offset",
                format!("must be within 0..1 (in Δx), got {}", s.wall_offset),
            ));
        }
        pos(s.repulsion_radius, "scheme.repulsion_radius")?;
        if !(s.repulsion_strength.is_finite() && s.repulsion_strength >= 0.0) {
            return Err(scene_err("scheme.repulsion_strength", "must be ≥ 0"));
        }
        pos(s.max_density_deviation, "scheme.max_density_deviation")?;
        if s.max_particles == 0 {
            return Err(scene_err("scheme.max_particles", "must be ≥ 1"));
        }
        Ok(())
    }

    /// The `[time]` table.
    fn validate_time(&self) -> Result<()> {
        let t = &self.time;
        match (t.t_end, t.t_star_end) {
            (Some(v), _) => pos(v, "time.t_end")?,
            (None, Some(v)) => pos(v, "time.t_star_end")?,
            (None, None) => return Err(scene_err("time", "needs `t_end` (s) or `t_star_end`")),
        }
        if let Some(v) = t.output_interval {
            pos(v, "time.output_interval")?;
        }
        if let Some(v) = t.snapshot_interval {
            if !(v.is_finite() && v >= 0.0) {
                return Err(scene_err(
                    "time.snapshot_interval",
                    "must be ≥ 0 (0: first and last only)",
                ));
            }
        }
        Ok(())
    }

    /// The domain, the fluid and wall blocks, the probes.
    fn validate_blocks(&self) -> Result<()> {
        if let Some(d) = &self.domain {
            span(d.x, "domain.x")?;
            span(d.z, "domain.z")?;
        }
        if self.fluid.is_empty() {
            return Err(scene_err("fluid", "at least one [[fluid]] block is needed"));
        }
        for (i, f) in self.fluid.iter().enumerate() {
            span(f.x, &format!("fluid[{i}].x"))?;
            span(f.z, &format!("fluid[{i}].z"))?;
            if !(f.velocity[0].is_finite() && f.velocity[1].is_finite()) {
                return Err(scene_err(&format!("fluid[{i}].velocity"), "must be finite"));
            }
            if let Some(sf) = f.surface {
                if !sf.is_finite() {
                    return Err(scene_err(&format!("fluid[{i}].surface"), "must be finite"));
                }
            }
        }
        for (i, w) in self.wall.iter().enumerate() {
            span(w.x, &format!("wall[{i}].x"))?;
            span(w.z, &format!("wall[{i}].z"))?;
            if let Some(a) = w.anchor {
                if !(a[0].is_finite() && a[1].is_finite()) {
                    return Err(scene_err(&format!("wall[{i}].anchor"), "must be finite"));
                }
            }
        }
        for (i, p) in self.probe.iter().enumerate() {
            if p.name.is_empty() || p.name.contains(',') {
                return Err(scene_err(
                    &format!("probe[{i}].name"),
                    "must be non-empty without commas",
                ));
            }
            if !(p.x.is_finite() && p.z.is_finite()) {
                return Err(scene_err(&format!("probe[{i}]"), "x and z must be finite"));
            }
        }
        Ok(())
    }

    /// The `[weir]` table.
    fn validate_weir(&self) -> Result<()> {
        if let Some(w) = &self.weir {
            pos(w.height, "weir.height")?;
            pos(w.design_head, "weir.design_head")?;
            pos(w.discharge_window, "weir.discharge_window")?;
            if !w.crest_x.is_finite()
                || !w.bed_z.is_finite()
                || w.head_gauge_x.is_some_and(|x| !x.is_finite())
            {
                return Err(scene_err(
                    "weir",
                    "crest_x, bed_z and head_gauge_x must be finite",
                ));
            }
            if let Some(sp) = w.level_span {
                span(sp, "weir.level_span")?;
            }
            if w.start != "discharge_law" && w.start != "still" {
                return Err(scene_err(
                    "weir.start",
                    format!("must be \"discharge_law\" or \"still\", got {:?}", w.start),
                ));
            }
        }
        Ok(())
    }

    /// The inflow, the outflow, the sinks and the discharge lines.
    fn validate_open_boundaries(&self) -> Result<()> {
        if let Some(f) = &self.inflow {
            if !(f.q.is_finite() && f.q >= 0.0) {
                return Err(scene_err(
                    "inflow.q",
                    format!("must be finite and ≥ 0, got {}", f.q),
                ));
            }
            pos(f.depth, "inflow.depth")?;
            if !f.x.is_finite() || !f.bed_z.is_finite() {
                return Err(scene_err("inflow.x", "must be finite"));
            }
            if (f.columns as f64) < self.scheme.kappa {
                return Err(scene_err(
                    "inflow.columns",
                    format!("must be ≥ κ = {}", self.scheme.kappa),
                ));
            }
        }
        if let Some(o) = &self.outflow {
            if !o.x.is_finite() {
                return Err(scene_err("outflow.x", "must be finite"));
            }
            if (o.columns as f64) < self.scheme.kappa {
                return Err(scene_err(
                    "outflow.columns",
                    format!("must be ≥ κ = {}", self.scheme.kappa),
                ));
            }
        }
        for (i, k) in self.sink.iter().enumerate() {
            span(k.x, &format!("sink[{i}].x"))?;
            span(k.z, &format!("sink[{i}].z"))?;
        }
        for (i, l) in self.discharge_line.iter().enumerate() {
            span(l.z, &format!("discharge_line[{i}].z"))?;
            if !l.x.is_finite() || l.name.is_empty() || l.name.contains(',') {
                return Err(scene_err(
                    &format!("discharge_line[{i}]"),
                    "needs a finite x and a name without commas",
                ));
            }
        }
        Ok(())
    }
}
