//! The resolution: Δx from H/Δx (or `"auto"`, [`super::auto_resolution`]),
//! the particle estimate of a scene and its particle budget.

use super::{HOverDx, Scene, MIN_H_OVER_DX};
use crate::error::{scene_err, Result};

impl Scene {
    /// Particle spacing Δx (m).
    pub fn dx(&self) -> f64 {
        match (self.resolution.dx, self.h_over_dx()) {
            (Some(dx), _) => dx,
            (None, Some(n)) => self.resolution.reference_depth / n,
            (None, None) => self.resolution.reference_depth / 40.0,
        }
    }

    /// H/Δx as a number: the given one, or the one `"auto"` picks (None if
    /// not set, or if `"auto"` cannot pick; [`Scene::validate`] reports that).
    pub fn h_over_dx(&self) -> Option<f64> {
        match self.resolution.h_over_dx {
            Some(HOverDx::Value(n)) => Some(n),
            Some(HOverDx::Auto) => self.auto_resolution().ok().flatten().map(|c| c.h_over_dx),
            None => None,
        }
    }

    /// The choice of `h_over_dx = "auto"` (None for a numeric or absent H/Δx).
    pub fn auto_resolution(&self) -> Result<Option<crate::scene::auto_resolution::Choice>> {
        const FIELD: &str = "resolution.h_over_dx";
        if self.resolution.h_over_dx != Some(HOverDx::Auto) {
            return Ok(None);
        }
        if self.weir.is_none() {
            return Err(scene_err(
                FIELD,
                "\"auto\" needs a [weir]: its table is measured on the weir (case D)",
            ));
        }
        let target = self.resolution.target_cd_error.ok_or_else(|| {
            scene_err(
                "resolution.target_cd_error",
                "h_over_dx = \"auto\" needs the accepted discharge-coefficient error, e.g. target_cd_error = 0.02",
            )
        })?;
        let w = self.weir.as_ref().expect("checked above");
        crate::scene::auto_resolution::pick_for(target, w.design_head / w.height).map(Some)
    }

    /// An upper estimate of the particles [`crate::Simulation::new`] makes,
    /// from the geometry alone (nothing is allocated): the fluid blocks'
    /// lattices, the inflow buffer, and for each wall block `wall_layers`
    /// rows along the perimeter of its part near the domain (or its whole
    /// lattice, if smaller). Within a few % for `weir` (+2.4 % at
    /// H/Δx = 250: 165 k against 161 k). Infinite for a Δx so small that
    /// the counts overflow.
    pub fn estimated_particles(&self) -> f64 {
        self.particles_at(self.dx())
    }

    fn particles_at(&self, dx: f64) -> f64 {
        let cells = |len: f64| (len / dx + 1e-9).floor().max(0.0);
        let fluid: f64 = self
            .fluid
            .iter()
            .map(|f| cells(f.x[1] - f.x[0]) * cells(f.z[1] - f.z[0]))
            .sum();
        let inflow = self
            .inflow
            .as_ref()
            .map_or(0.0, |f| (f.depth / dx).round().max(1.0) * f.columns as f64);
        let d = self.domain_box_at(dx);
        let reach = (self.scheme.kappa + 1.0) * dx;
        let layers = self.scheme.wall_layers as f64;
        let walls: f64 = self
            .wall
            .iter()
            .map(|b| {
                let w = b.x[1].min(d[0][1] + reach) - b.x[0].max(d[0][0] - reach);
                let h = b.z[1].min(d[1][1] + reach) - b.z[0].max(d[1][0] - reach);
                if w <= 0.0 || h <= 0.0 {
                    return 0.0;
                }
                let lattice = (w / dx + 2.0) * (h / dx + 2.0);
                let band = 2.0 * (w + h) / dx * layers + 4.0 * layers * layers;
                lattice.min(band)
            })
            .sum();
        let n = fluid + inflow + walls;
        if n.is_finite() {
            n
        } else {
            f64::INFINITY
        }
    }

    /// The finest H/Δx whose [`Scene::estimated_particles`] stays within
    /// `scheme.max_particles` (None if not even H/Δx = 2 does).
    pub fn finest_h_over_dx(&self) -> Option<f64> {
        let budget = self.scheme.max_particles as f64;
        let h = self.resolution.reference_depth;
        let fits = |n: f64| self.particles_at(h / n) <= budget;
        if !fits(MIN_H_OVER_DX) {
            return None;
        }
        let (mut lo, mut hi) = (MIN_H_OVER_DX, 2.0 * MIN_H_OVER_DX);
        while fits(hi) {
            lo = hi;
            hi *= 2.0;
            if hi > 1e12 {
                return Some(lo);
            }
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if fits(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(lo)
    }

    /// Refuses a resolution whose [`Scene::estimated_particles`] exceeds
    /// `scheme.max_particles`, before anything is allocated (called first by
    /// [`crate::Simulation::new`]). The error is on `resolution.h_over_dx`
    /// (`resolution.dx` if Δx is given) and names the estimate, the budget
    /// and the finest H/Δx within it.
    pub fn check_particle_budget(&self) -> Result<()> {
        let n = self.estimated_particles();
        let budget = self.scheme.max_particles;
        if n <= budget as f64 {
            return Ok(());
        }
        let (field, what) = match self.resolution.dx {
            Some(dx) => ("resolution.dx", format!("Δx = {dx} m")),
            None => (
                "resolution.h_over_dx",
                format!(
                    "H/Δx = {}",
                    self.h_over_dx()
                        .unwrap_or(self.resolution.reference_depth / self.dx())
                ),
            ),
        };
        let finest = match self.finest_h_over_dx() {
            Some(f) => format!(
                "the finest within it for this scene is H/Δx = {}",
                f.floor()
            ),
            None => "not even H/Δx = 2 fits in it".to_string(),
        };
        Err(scene_err(
            field,
            format!(
                "{what} would make about {n:.0} particles (fluid, inflow buffer, wall layers), over the particle budget scheme.max_particles = {budget} (about 0.7 kB of memory each); {finest}"
            ),
        ))
    }
}
