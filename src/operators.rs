//! The per-particle physical operators, as pure *gather* functions: each
//! reads the neighbours of particle `i` and returns what `i` needs; nothing
//! is written to shared state. The loops and their execution policy live in
//! [`crate::simulation`].

use crate::colagrossi2003_kernel::Kernel;
use crate::ferrari2009_diffusion as ferrari;
use crate::hu_adams2006_pressure as hu_adams;
use crate::mahdavi2015_walls::repulsion;
use crate::neighbours::{CellGrid, NeighbourList};
use crate::particles::Kind;

/// Constants every operator needs.
#[derive(Clone, Copy, Debug)]
pub struct Params {
    /// The kernel.
    pub kernel: Kernel,
    /// Gravity (m/s², acting in −z).
    pub g: f64,
    /// Apply Π_ij.
    pub hydrostatic_correction: bool,
    /// Apply the density diffusion at all.
    pub density_diffusion: bool,
    /// Wall repulsion on.
    pub repulsion: bool,
    /// Repulsion range (m).
    pub repulsion_r0: f64,
    /// Peak repulsion acceleration (m/s²).
    pub repulsion_a: f64,
}

/// Read-only view of the particle state at one Runge–Kutta stage, with the
/// derived per-particle fields (pressure, volume, sound speed, ρ/c²).
#[derive(Clone, Copy)]
pub struct View<'a> {
    /// Cell grid (particles sorted by cell).
    pub grid: &'a CellGrid,
    /// Neighbour lists of this step (radius support + skin).
    pub nbrs: &'a NeighbourList,
    /// Horizontal position.
    pub x: &'a [f64],
    /// Vertical position.
    pub z: &'a [f64],
    /// Horizontal velocity.
    pub u: &'a [f64],
    /// Vertical velocity.
    pub w: &'a [f64],
    /// Density.
    pub rho: &'a [f64],
    /// Mass.
    pub mass: &'a [f64],
    /// Kind.
    pub kind: &'a [Kind],
    /// Pressure.
    pub p: &'a [f64],
    /// Volume m/ρ.
    pub vol: &'a [f64],
    /// Sound speed (8).
    pub c: &'a [f64],
    /// ρ/c².
    pub roc2: &'a [f64],
}

/// Rates of one fluid particle: Dρ/Dt, Du/Dt, Dw/Dt, and the number of
/// neighbours within the support (for the pair-interaction count).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rates {
    /// Dρ/Dt.
    pub drho: f64,
    /// Du/Dt.
    pub du: f64,
    /// Dw/Dt.
    pub dw: f64,
    /// Neighbours inside the support.
    pub pairs: u32,
}

/// Continuity (7) with Ferrari diffusion and Π_ij, and momentum (10) with
/// gravity and wall repulsion, for fluid particle `i`.
#[inline]
pub fn fluid_rates(v: &View, prm: &Params, i: usize) -> Rates {
    let k = &prm.kernel;
    let (xi, zi, ui, wi) = (v.x[i], v.z[i], v.u[i], v.w[i]);
    let (rho_i, p_i, vol_i, c_i, roc2_i) = (v.rho[i], v.p[i], v.vol[i], v.c[i], v.roc2[i]);
    let corr = if prm.hydrostatic_correction { 1.0 } else { 0.0 };
    let mut div = 0.0;
    let mut diff = 0.0;
    let mut ax = 0.0;
    let mut az = 0.0;
    let mut rx = 0.0;
    let mut rz = 0.0;
    let mut pairs = 0u32;
    for &j in v.nbrs.of(i) {
        let j = j as usize;
        {
            let dx = xi - v.x[j];
            let dz = zi - v.z[j];
            let r2 = dx * dx + dz * dz;
            if r2 >= k.support2 {
                continue;
            }
            pairs += 1;
            let f = k.grad_factor(r2);
            let vol_j = v.vol[j];
            // Continuity: ρ_i Σ V_j (u_i − u_j)·∇_i W_ij.
            div += vol_j * ((ui - v.u[j]) * dx + (wi - v.w[j]) * dz) * f;
            if prm.density_diffusion {
                // n_ij·∇_i W_ij = −F r (n_ij = −x_ij / r).
                let n_dot_grad = -f * r2.sqrt();
                let pi =
                    corr * ferrari::hydrostatic_correction(prm.g, roc2_i, v.roc2[j], zi, v.z[j]);
                diff += ferrari::pair_term(c_i, v.c[j], vol_j, rho_i, v.rho[j], pi, n_dot_grad);
            }
            let pt = hu_adams::pair_pressure(rho_i, v.rho[j], p_i, v.p[j]);
            let ff = hu_adams::pair_force_factor(vol_i, vol_j, pt, f);
            ax += ff * dx;
            az += ff * dz;
            if prm.repulsion && v.kind[j] == Kind::WallFirst {
                let fr = repulsion(r2, prm.repulsion_r0, prm.repulsion_a);
                rx += fr * dx;
                rz += fr * dz;
            }
        }
    }
    let inv_m = 1.0 / v.mass[i];
    Rates {
        drho: rho_i * div - diff,
        du: -ax * inv_m + rx,
        dw: -az * inv_m + rz - prm.g,
        pairs,
    }
}

/// Dummy-wall pressure for wall particle `i`: the hydrostatic extrapolation
/// `Σ_f (p_f + ρ_f g (z_f − z_i)) W V_f / Σ_f W V_f` over fluid neighbours f
/// (the same form as the inflow rule (11)); 0 without fluid neighbours.
#[inline]
pub fn wall_pressure(v: &View, prm: &Params, i: usize) -> f64 {
    let k = &prm.kernel;
    let (xi, zi) = (v.x[i], v.z[i]);
    let mut num = 0.0;
    let mut den = 0.0;
    for &j in v.nbrs.of(i) {
        let j = j as usize;
        {
            if v.kind[j] != Kind::Fluid {
                continue;
            }
            let dx = xi - v.x[j];
            let dz = zi - v.z[j];
            let r2 = dx * dx + dz * dz;
            if r2 >= k.support2 {
                continue;
            }
            let wv = k.w(r2) * v.vol[j];
            num += (v.p[j] + v.rho[j] * prm.g * (v.z[j] - zi)) * wv;
            den += wv;
        }
    }
    if den > 0.0 {
        num / den
    } else {
        0.0
    }
}

/// SPH interpolation of the fluid pressure at a point (Shepard-normalised);
/// `None` where no fluid particle is within the support.
pub fn interpolate_pressure(v: &View, prm: &Params, x: f64, z: f64) -> Option<f64> {
    let k = &prm.kernel;
    if !v.grid.contains(x, z) {
        return None;
    }
    let mut num = 0.0;
    let mut den = 0.0;
    for (a, b) in v.grid.block_ranges(x, z) {
        for j in a..b {
            if v.kind[j] != Kind::Fluid {
                continue;
            }
            let r2 = (x - v.x[j]).powi(2) + (z - v.z[j]).powi(2);
            if r2 >= k.support2 {
                continue;
            }
            let wv = k.w(r2) * v.vol[j];
            num += v.p[j] * wv;
            den += wv;
        }
    }
    (den > 0.0).then(|| num / den)
}
