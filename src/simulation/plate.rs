//! Loads on the weir plate and the free surface over the crest region:
//! the pressure along the plate's upstream face, its horizontal force and
//! its overturning moment about the plate's foot (per unit width), and the
//! water level at fixed stations.
//!
//! The pressure is sampled half a particle spacing upstream of the face
//! (the first fluid column) with a linearly corrected SPH interpolation
//! ([`FluidSampler::linear_pressure`](crate::sph::point_sampling::FluidSampler::linear_pressure)): the kernel-weighted least-squares fit of
//! p(x) = a + b·(x − x₀) over the fluid particles in the support. Unlike
//! the Shepard mean of [`Simulation::sample_points`] it reproduces a
//! linear (hydrostatic) field exactly where the support is one-sided, at
//! the bed and under the free surface; the Shepard mean reads low by about
//! ρ g Δx/2 over the bottom support and high under the surface, which
//! biases the moment by 2–3 % at H/Δx = 15. Above the water level at the
//! sampling line ([`Simulation::water_level`]) the pressure is 0 (the face
//! is dry there); it is never negative (gauge pressure against air).

use super::Simulation;

/// The loads on the weir plate (per unit width).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlateLoads {
    /// Horizontal force on the upstream face (N/m), positive downstream.
    pub force: f64,
    /// Overturning moment about the plate's foot (N·m/m).
    pub moment: f64,
    /// Heights (m) of the face samples: the midpoints of `n` equal
    /// segments from the bed to the crest.
    pub z_face: Vec<f64>,
    /// Pressure (Pa) at [`PlateLoads::z_face`], just upstream of the face.
    pub p_face: Vec<f64>,
}

/// Face samples used for the force and the moment: at least this many per
/// particle spacing (the integral resolves the pressure field, not `n`).
const SAMPLES_PER_DX: f64 = 4.0;

/// Midpoints of `n` equal segments of [lo, lo + len].
fn midpoints(lo: f64, len: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| lo + (k as f64 + 0.5) * len / n as f64)
        .collect()
}

impl Simulation {
    /// The plate loads with the face pressure at `n_face` points (≥ 1);
    /// all zeros for a scene without a weir. The force and the moment are
    /// the midpoint-rule integrals of the face pressure over at least
    /// four samples per particle spacing (and at least `n_face`), so they
    /// do not depend on `n_face`.
    pub fn plate_loads(&self, n_face: usize) -> PlateLoads {
        let n_face = n_face.max(1);
        let Some(w) = self.scene.weir.clone() else {
            return PlateLoads {
                z_face: vec![0.0; n_face],
                p_face: vec![0.0; n_face],
                ..Default::default()
            };
        };
        let x_s = w.crest_x - 0.5 * self.dx;
        let n_int = ((SAMPLES_PER_DX * w.height / self.dx).ceil() as usize).max(n_face);
        let z_face = midpoints(w.bed_z, w.height, n_face);
        let z_int = midpoints(w.bed_z, w.height, n_int);
        let level = self.water_level(x_s);
        let pts: Vec<(f64, f64)> = z_face.iter().chain(&z_int).map(|&z| (x_s, z)).collect();
        let sampler = self.sampler();
        let p: Vec<f64> = pts
            .iter()
            .map(|&(x, z)| (sampler.linear_pressure(x, z), z))
            .map(|(p, z)| match p {
                Some(p) if z < level && p.is_finite() => p.max(0.0),
                _ => 0.0,
            })
            .collect();
        let (p_face, p_int) = p.split_at(n_face);
        let dz = w.height / n_int as f64;
        let force = p_int.iter().sum::<f64>() * dz;
        let moment = p_int
            .iter()
            .zip(&z_int)
            .map(|(p, z)| p * (z - w.bed_z))
            .sum::<f64>()
            * dz;
        PlateLoads {
            force,
            moment,
            z_face,
            p_face: p_face.to_vec(),
        }
    }

    /// `m` (≥ 1) stations over the crest region: evenly from the head
    /// gauge (default crest − 4 h̄0) to the plate's upstream face; for a
    /// scene without a weir, evenly across the domain.
    pub fn surface_stations(&self, m: usize) -> Vec<f64> {
        let (a, b) = match &self.scene.weir {
            Some(w) => (
                w.head_gauge_x.unwrap_or(w.crest_x - 4.0 * w.design_head),
                w.crest_x - 0.5 * self.dx,
            ),
            None => {
                let [x, _] = self.domain();
                (x[0], x[1])
            }
        };
        match m {
            0 => Vec::new(),
            1 => vec![0.5 * (a + b)],
            _ => (0..m)
                .map(|k| a + (b - a) * k as f64 / (m - 1) as f64)
                .collect(),
        }
    }

    /// The water level ([`Simulation::water_level`]) at each x.
    pub fn surface_levels(&self, xs: &[f64]) -> Vec<f64> {
        xs.iter().map(|&x| self.water_level(x)).collect()
    }
}
