//! SPH interpolation of the fluid at points (the pressure probes, the
//! nappe's colour function), read-only over a particle state.
//!
//! A query visits the fluid particles of the 5 × 5 cells around the point,
//! in cell order, and derives each one's pressure and volume from its
//! density by the EOS on the way. When the particles are stored in the
//! grid's cell order (after the step's sort) the grid's ranges index them
//! directly; when particles were added or removed since (the open
//! boundaries), [`FluidSampler::new`] indexes them by the same stable
//! counting sort, without moving them. Either way each sum runs over the
//! same particles in the same order as it would after a fresh sort, so the
//! results do not depend on whether the state was re-sorted first.

use crate::sph::colagrossi2003_kernel::Kernel;
use crate::sph::monaghan1994_eos::Eos;
use crate::sph::neighbours::CellGrid;
use crate::sph::particles::{Kind, Particles};
use std::borrow::Cow;

/// The fluid particles of a state, indexed by cell for queries at points.
pub struct FluidSampler<'a> {
    p: &'a Particles,
    kernel: &'a Kernel,
    eos: &'a Eos,
    grid: Cow<'a, CellGrid>,
    /// Slot in the grid's ranges → particle index, if not the identity.
    order: Option<Vec<usize>>,
}

impl<'a> FluidSampler<'a> {
    /// A sampler over `p`. `sorted`: the particles are stored in `grid`'s
    /// cell order (its ranges index them); otherwise they are indexed here
    /// over the same cells.
    pub fn new(
        p: &'a Particles,
        kernel: &'a Kernel,
        eos: &'a Eos,
        grid: &'a CellGrid,
        sorted: bool,
    ) -> FluidSampler<'a> {
        if sorted && grid.start.last() == Some(&p.len()) {
            return FluidSampler {
                p,
                kernel,
                eos,
                grid: Cow::Borrowed(grid),
                order: None,
            };
        }
        let mut own = grid.clone();
        let mut order = Vec::new();
        own.sort(&p.x, &p.z, &p.kind, &mut order);
        FluidSampler {
            p,
            kernel,
            eos,
            grid: Cow::Owned(own),
            order: Some(order),
        }
    }

    /// Calls `f(j, r²)` for each fluid particle j in the 5 × 5 cells around
    /// (x, z), in cell order; nothing outside the grid's box. (Between two
    /// sorts a particle may move up to about 2 Δx from the cell it was
    /// sorted into, more than the cell's side less the support: see
    /// `simulation/list_reuse.rs`.)
    #[inline]
    fn for_fluid_near(&self, x: f64, z: f64, mut f: impl FnMut(usize, f64)) {
        if !self.grid.contains(x, z) {
            return;
        }
        let p = self.p;
        for (a, b) in self.grid.wide_block_ranges(x, z) {
            for slot in a..b {
                let j = self.order.as_ref().map_or(slot, |o| o[slot]);
                if p.kind[j] == Kind::Fluid {
                    f(j, (x - p.x[j]).powi(2) + (z - p.z[j]).powi(2));
                }
            }
        }
    }

    /// Shepard-normalised SPH interpolation of the fluid's [p, u, w] at a
    /// point; `None` where no fluid particle is within the support.
    pub fn interpolate(&self, x: f64, z: f64) -> Option<[f64; 3]> {
        let (k, p) = (self.kernel, self.p);
        let mut num = [0.0; 3];
        let mut den = 0.0;
        self.for_fluid_near(x, z, |j, r2| {
            if r2 >= k.support2 {
                return;
            }
            let (pj, vj) = self.eos.derived(p.rho[j], p.mass[j]);
            let wv = k.w(r2) * vj;
            num[0] += pj * wv;
            num[1] += p.u[j] * wv;
            num[2] += p.w[j] * wv;
            den += wv;
        });
        (den > 0.0).then(|| num.map(|n| n / den))
    }

    /// The fluid pressure at a point (see [`Self::interpolate`]).
    pub fn pressure(&self, x: f64, z: f64) -> Option<f64> {
        self.interpolate(x, z).map(|f| f[0])
    }

    /// The linearly corrected SPH interpolation of the fluid pressure at
    /// (x, z): `a` of the kernel-weighted least-squares fit
    /// p ≈ a + bₓ (xⱼ − x) + b_z (zⱼ − z) over the fluid particles j in the
    /// support. Unlike the Shepard mean it reproduces a linear
    /// (hydrostatic) field where the support is one-sided (at the bed,
    /// under the surface, beside a wall). Falls back to the Shepard mean
    /// when the fit is ill-posed (the particles nearly on a line); `None`
    /// where no fluid particle is within the support.
    pub fn linear_pressure(&self, x: f64, z: f64) -> Option<f64> {
        let (k, p) = (self.kernel, self.p);
        // Moments in units of the smoothing length (well scaled).
        let inv_d = 1.0 / k.d;
        let mut m = [[0.0f64; 3]; 3];
        let mut r = [0.0f64; 3];
        self.for_fluid_near(x, z, |j, r2| {
            if r2 >= k.support2 {
                return;
            }
            let (pj, vj) = self.eos.derived(p.rho[j], p.mass[j]);
            let wv = k.w(r2) * vj;
            let e = [1.0, (p.x[j] - x) * inv_d, (p.z[j] - z) * inv_d];
            for (row, ei) in m.iter_mut().zip(e) {
                for (cell, ej) in row.iter_mut().zip(e) {
                    *cell += wv * ei * ej;
                }
            }
            for (ri, ei) in r.iter_mut().zip(e) {
                *ri += wv * pj * ei;
            }
        });
        if m[0][0] <= 0.0 {
            return None;
        }
        let det = det3(&m);
        // The determinant of a full interior support is O(m00³); a tiny one
        // means the particles nearly lie on a line: use the Shepard mean.
        if det.abs() <= 1e-6 * m[0][0].powi(3) {
            return self.pressure(x, z);
        }
        // Cramer's rule for the constant term.
        let mut m0 = m;
        for (row, ri) in m0.iter_mut().zip(r) {
            row[0] = ri;
        }
        Some(det3(&m0) / det)
    }

    /// The fluid's colour function Σ_f V_f W(x − x_f): about 1 inside the
    /// water, ½ at a free surface, 0 in air.
    pub fn colour(&self, x: f64, z: f64) -> f64 {
        let (k, p) = (self.kernel, self.p);
        let mut sum = 0.0;
        self.for_fluid_near(x, z, |j, r2| {
            sum += k.w(r2) * self.eos.derived(p.rho[j], p.mass[j]).1;
        });
        sum
    }
}

fn det3(m: &[[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 15 × 15 lattice of fluid at rest with a hydrostatic density, a
    /// few wall particles beside it.
    fn lattice(dx: f64) -> (Particles, Eos) {
        let eos = Eos::new(1000.0, 30.0, 7.0);
        let mut p = Particles::default();
        let top = 14.0 * dx;
        let mut id = 0;
        for j in 0..15 {
            for i in 0..15 {
                let (x, z) = ((i as f64 + 0.5) * dx, j as f64 * dx);
                let rho = eos.density(1000.0 * 9.81 * (top - z));
                p.push(x, z, 0.1, 0.0, rho, 1000.0 * dx * dx, Kind::Fluid, id);
                id += 1;
            }
        }
        for i in 0..15 {
            let x = (i as f64 + 0.5) * dx;
            p.push(x, -dx, 0.0, 0.0, 1000.0, 1000.0 * dx * dx, Kind::Wall, id);
            id += 1;
        }
        (p, eos)
    }

    #[test]
    fn interpolates_pressure_velocity_and_colour() {
        let dx = 0.01;
        let (mut p, eos) = lattice(dx);
        let kernel = Kernel::new(dx, 3.0);
        let mut grid = CellGrid::new([-0.05, 0.2], [-0.05, 0.2], 3.2 * dx);
        let mut order = Vec::new();
        grid.sort(&p.x, &p.z, &p.kind, &mut order);
        let mut scratch = Vec::new();
        p.permute(&order, &mut scratch);
        let s = FluidSampler::new(&p, &kernel, &eos, &grid, true);
        // Hydrostatic pressure at mid-depth, to the lattice's interpolation
        // error (a linear field is reproduced by the Shepard sum up to the
        // kernel's first moment, well under 1 % inside).
        let top = 14.0 * dx;
        let (x, z) = (0.075, 0.07);
        let f = s.interpolate(x, z).unwrap();
        let exact = 1000.0 * 9.81 * (top - z);
        assert!((f[0] - exact).abs() < 0.01 * exact, "{} vs {exact}", f[0]);
        assert!((f[1] - 0.1).abs() < 1e-12 && f[2].abs() < 1e-12, "{f:?}");
        assert!(s.interpolate(0.075, top + 4.0 * dx).is_none());
        let inside = s.colour(0.075, 0.07);
        let surface = s.colour(0.075, top + 0.5 * dx);
        assert!((inside - 1.0).abs() < 5e-3, "inside {inside}");
        assert!((surface - 0.5).abs() < 0.05, "surface {surface}");
        assert_eq!(s.colour(0.075, top + 3.5 * dx), 0.0);
        assert!(s.interpolate(5.0, 5.0).is_none());
    }

    /// Unsorted storage (particles appended or removed since the sort)
    /// gives the same bits as sorting first.
    #[test]
    fn an_unsorted_state_samples_as_a_sorted_one() {
        let dx = 0.01;
        let (mut p, eos) = lattice(dx);
        let kernel = Kernel::new(dx, 3.0);
        let mut grid = CellGrid::new([-0.05, 0.2], [-0.05, 0.2], 3.2 * dx);
        // Shuffle deterministically: reverse, then sample unsorted.
        let rev: Vec<usize> = (0..p.len()).rev().collect();
        let mut scratch = Vec::new();
        p.permute(&rev, &mut scratch);
        let pts = [(0.03, 0.02), (0.075, 0.07), (0.12, 0.13), (0.075, 0.145)];
        let unsorted: Vec<_> = {
            let s = FluidSampler::new(&p, &kernel, &eos, &grid, false);
            pts.iter()
                .map(|&(x, z)| (s.interpolate(x, z), s.colour(x, z)))
                .collect()
        };
        let mut order = Vec::new();
        grid.sort(&p.x, &p.z, &p.kind, &mut order);
        p.permute(&order, &mut scratch);
        let s = FluidSampler::new(&p, &kernel, &eos, &grid, true);
        let sorted: Vec<_> = pts
            .iter()
            .map(|&(x, z)| (s.interpolate(x, z), s.colour(x, z)))
            .collect();
        assert_eq!(format!("{unsorted:?}"), format!("{sorted:?}"));
    }
}
