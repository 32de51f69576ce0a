//! Loads on the weir plate and the free surface over the crest region:
//! the pressure along the plate's upstream face, its horizontal force and
//! its overturning moment about the plate's foot (per unit width), and the
//! water level at fixed stations.
//!
//! The pressure is sampled half a particle spacing upstream of the face
//! (the first fluid column) with a linearly corrected SPH interpolation
//! ([`linear_pressure`]): the kernel-weighted least-squares fit of
//! p(x) = a + b·(x − x₀) over the fluid particles in the support. Unlike
//! the Shepard mean of [`Simulation::sample_points`] it reproduces a
//! linear (hydrostatic) field exactly where the support is one-sided, at
//! the bed and under the free surface; the Shepard mean reads low by about
//! ρ g Δx/2 over the bottom support and high under the surface, which
//! biases the moment by 2–3 % at H/Δx = 15. Above the water level at the
//! sampling line ([`Simulation::water_level`]) the pressure is 0 (the face
//! is dry there); it is never negative (gauge pressure against air).

use super::Simulation;
use crate::sph::operators::{interpolate_pressure, Params, View};
use crate::sph::particles::Kind;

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

/// The linearly corrected SPH interpolation of the fluid pressure at
/// (x, z): `a` of the kernel-weighted least-squares fit
/// p ≈ a + bₓ (xⱼ − x) + b_z (zⱼ − z) over the fluid particles j in the
/// support. Falls back to the Shepard mean when the fit is ill-posed
/// (fewer than a handful of particles, all on a line); `None` where no
/// fluid particle is within the support.
pub(crate) fn linear_pressure(v: &View, prm: &Params, x: f64, z: f64) -> Option<f64> {
    let k = &prm.kernel;
    if !v.grid.contains(x, z) {
        return None;
    }
    // Moments in units of the smoothing length (well scaled).
    let inv_d = 1.0 / k.d;
    let mut m = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    for (a, b) in v.grid.block_ranges(x, z) {
        for j in a..b {
            if v.kind[j] != Kind::Fluid {
                continue;
            }
            let (dx, dz) = (v.x[j] - x, v.z[j] - z);
            let r2 = dx * dx + dz * dz;
            if r2 >= k.support2 {
                continue;
            }
            let wv = k.w(r2) * v.vol[j];
            let e = [1.0, dx * inv_d, dz * inv_d];
            for (row, ei) in m.iter_mut().zip(e) {
                for (cell, ej) in row.iter_mut().zip(e) {
                    *cell += wv * ei * ej;
                }
            }
            for (ri, ei) in r.iter_mut().zip(e) {
                *ri += wv * v.p[j] * ei;
            }
        }
    }
    if m[0][0] <= 0.0 {
        return None;
    }
    let det = det3(&m);
    // The determinant of a full interior support is O(m00³); a tiny one
    // means the particles nearly lie on a line: use the Shepard mean.
    if det.abs() <= 1e-6 * m[0][0].powi(3) {
        return interpolate_pressure(v, prm, x, z);
    }
    // Cramer's rule for the constant term.
    let mut m0 = m;
    for (row, ri) in m0.iter_mut().zip(r) {
        row[0] = ri;
    }
    Some(det3(&m0) / det)
}

fn det3(m: &[[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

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
    pub fn plate_loads(&mut self, n_face: usize) -> PlateLoads {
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
        let p: Vec<f64> = self
            .at_points(&pts, linear_pressure)
            .into_iter()
            .zip(&pts)
            .map(|(p, &(_, z))| match p {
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
