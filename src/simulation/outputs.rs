//! What a simulation reports of its current state: the co-simulation
//! [`Outputs`], the [`Diagnostics`], water levels, the stored volume and SPH
//! interpolation at points.

use super::{Diagnostics, Outputs, Simulation};
use crate::error::Result;
use crate::sph::gauges;
use crate::sph::particles::Kind;
use crate::sph::point_sampling::FluidSampler;

impl Simulation {
    /// The co-simulation outputs at the current state.
    pub fn outputs(&self) -> Outputs {
        self.diagnostics_and_outputs().1
    }

    /// [`Simulation::diagnostics`] and [`Simulation::outputs`] of the current
    /// state, from one evaluation of the derived fields and probes.
    pub fn diagnostics_and_outputs(&self) -> (Diagnostics, Outputs) {
        let d = self.diagnostics();
        let diag = d.clone();
        let q = self.window_discharges();
        let mut o = Outputs {
            t: d.t,
            fluid_particles: d.fluid_particles,
            probes: d.probes,
            ..Default::default()
        };
        if let Some(w) = &self.scene.weir {
            let gx = w.head_gauge_x.unwrap_or(w.crest_x - 4.0 * w.design_head);
            o.upstream_level = self.water_level(gx);
            o.weir_head = o.upstream_level - (w.bed_z + w.height);
            o.weir_discharge = q.get(2).copied().unwrap_or(0.0);
            if let Some(sp) = w.level_span {
                let prof = gauges::surface_profiles(&self.p, sp[0], sp[1], self.dx, &|_| {
                    f64::NEG_INFINITY
                });
                if !prof.is_empty() {
                    let mean = prof.iter().map(|c| c.1).sum::<f64>() / prof.len() as f64;
                    o.reservoir_head = mean - (w.bed_z + w.height);
                }
            }
        }
        o.outflow_discharge = q.get(1).copied().unwrap_or(0.0);
        o.inflow_discharge = q.first().copied().unwrap_or(0.0);
        o.line_discharges = q.get(2..).map(|v| v.to_vec()).unwrap_or_default();
        // After a stop on a non-finite state, report zeros rather than NaN
        // (the stop itself was reported as an error).
        let fin = |v: &mut f64| {
            if !v.is_finite() {
                *v = 0.0;
            }
        };
        for v in [
            &mut o.weir_head,
            &mut o.weir_discharge,
            &mut o.upstream_level,
            &mut o.outflow_discharge,
            &mut o.inflow_discharge,
        ] {
            fin(v);
        }
        o.probes
            .iter_mut()
            .chain(o.line_discharges.iter_mut())
            .for_each(fin);
        (diag, o)
    }

    /// Stored fluid volume (m²): fluid particles × their cell volume m/ρ0.
    pub fn fluid_volume(&self) -> f64 {
        let rho0 = self.eos.rho0;
        (0..self.p.len())
            .filter(|&i| self.p.kind[i] == Kind::Fluid)
            .map(|i| self.p.mass[i] / rho0)
            .sum()
    }

    /// Water level (m) at x.
    pub fn water_level(&self, x: f64) -> f64 {
        let bed = self.scene.weir.as_ref().map(|w| w.bed_z).unwrap_or(0.0);
        gauges::water_level(&self.p, x, self.dx, bed)
    }

    /// SPH interpolation of the fluid's [p, u, w] at points (None where dry).
    pub fn sample_points(&self, pts: &[(f64, f64)]) -> Vec<Option<[f64; 3]>> {
        let s = self.sampler();
        pts.iter().map(|&(x, z)| s.interpolate(x, z)).collect()
    }

    /// The fluid's colour function Σ V W (≈ 1 in water, ½ at a free
    /// surface, 0 in air) at points.
    pub fn colour_at(&self, pts: &[(f64, f64)]) -> Vec<f64> {
        let s = self.sampler();
        pts.iter().map(|&(x, z)| s.colour(x, z)).collect()
    }

    /// Point queries on the current state (read-only: the particles are
    /// indexed by cell without being moved if the open boundaries added or
    /// removed some since the step's sort).
    pub(super) fn sampler(&self) -> FluidSampler<'_> {
        FluidSampler::new(
            &self.p,
            &self.prm.kernel,
            &self.eos,
            &self.grid,
            !self.stale,
        )
    }

    /// Brings [`Simulation::pressures`] (and the walls' and inflow buffer's
    /// extrapolated densities) up to the current state, for particle
    /// snapshots: re-sorts the particles if the open boundaries added or
    /// removed some since the step, then evaluates the EOS and the
    /// extrapolation. Fails, as the next step would, if the particles
    /// cluster beyond the neighbour lists' capacity.
    pub fn evaluate_fields(&mut self) -> Result<()> {
        if self.stale {
            self.sort(None)?;
        }
        self.derive();
        Ok(())
    }

    /// Integral quantities and probes at the current state.
    pub fn diagnostics(&self) -> Diagnostics {
        let g = self.prm.g;
        let rho0 = self.eos.rho0;
        let p = &self.p;
        let mut d = Diagnostics {
            t: self.time,
            steps: self.steps,
            max_z: f64::MIN,
            ..Default::default()
        };
        for i in 0..p.len() {
            match p.kind[i] {
                Kind::Fluid => {
                    d.fluid_particles += 1;
                    d.e_pot += g * p.mass[i] * p.z[i];
                    let v2 = p.u[i] * p.u[i] + p.w[i] * p.w[i];
                    d.e_kin += 0.5 * p.mass[i] * v2;
                    d.max_speed = d.max_speed.max(v2.sqrt());
                    d.max_density_variation =
                        d.max_density_variation.max((p.rho[i] - rho0).abs() / rho0);
                    d.max_z = d.max_z.max(p.z[i]);
                }
                _ => d.wall_particles += 1,
            }
        }
        let s = self.sampler();
        d.probes = self
            .scene
            .probe
            .iter()
            .map(|pr| s.pressure(pr.x, pr.z).unwrap_or(0.0))
            .collect();
        d
    }
}
