//! Keeping a step's cell sort and neighbour lists for the steps after it,
//! as long as they provably still hold every pair within the support.
//!
//! [`Simulation::sort`] builds each particle's list out to a radius R_i
//! sized for [`LIST_STEPS`] steps of its neighbourhood's motion, and keeps
//! what it built from: the positions, the radii and the kinds. Before a
//! step, [`Simulation::lists_cover`] checks them against where the particles
//! are now: two particles i and j (within the 3 × 3 cells around i's, in the
//! build's grid) that were not listed were at least R_i apart when the lists
//! were built, and each has since moved by at most d (its displacement from
//! then) and will move within the coming step by at most T·|u| plus its
//! share of the acceleration margin, T being the bound on the step's dt. So
//! the lists still hold every pair within the support through the step if,
//! for every particle i with a list,
//!
//! d_i + T|u_i| + max_j (d_j + T|u_j|) + margin ≤ R_i − support,
//!
//! the maximum over the particles of the 3 × 3 cells around i's build cell,
//! both classes. The same reasoning (with d = 0) sizes a fresh list for one
//! step; here it is checked with the displacements as they are. Results
//! stay the same bits for any thread count: the check is exact and
//! order-free (maxima), and the lists are rebuilt from the same inputs.
//!
//! The lists are rebuilt anyway when particles were added or removed, when
//! inflow-buffer particles became fluid (the fluid come first in the sort),
//! and after a restore without the build's record (never, since the record
//! is saved with the state). Fluid turned outflow keeps its place among the
//! fluid: the pair pass computes its pairs as before, and the rates pass
//! gives it none.

use super::{Simulation, SKIN_MARGIN};
use crate::error::{Error, Result};
use crate::sph::particles::Kind;
use rayon::prelude::*;

/// The number of steps of its neighbourhood's motion a list is built for
/// (the speeds of the particle and of the fastest around it, times the
/// step's bound on dt, times this).
pub(super) const LIST_STEPS: f64 = 2.0;

/// A list's reach beyond the support and the acceleration margin, in Δx,
/// besides the motion: where the water is nearly at rest (the tank) the
/// motion alone would leave the lists no room for a second step.
///
/// Chosen by instruction counts (callgrind, case D at H/Δx = 40, 60 steps,
/// lists built in brackets): with LIST_STEPS 1 and no extra reach 3.09 G
/// (60 built); (1.5, 0.05 Δx) 2.96 G (45); (2, 0.03) 2.94 G (43); (2, 0.05)
/// 2.76 G (27); (2, 0.08) 2.90 G (24); (2.5, 0.05) 2.90 G (25). Longer
/// lists cost the pair loop more than the builds they save.
pub(super) const LIST_EXTRA: f64 = 0.05;

/// What the current lists were built from.
#[derive(Clone, Debug, Default)]
pub(super) struct BuiltLists {
    /// Whether the lists may be kept (built for stepping, nothing added,
    /// removed or turned fluid since).
    pub reusable: bool,
    /// Positions at the build.
    pub x: Vec<f64>,
    /// Positions at the build.
    pub z: Vec<f64>,
    /// Each list's squared radius R_i².
    pub r2: Vec<f64>,
    /// Kinds at the build.
    pub kind: Vec<Kind>,
}

/// Replaces each value of a column-major `nx × nz` cell array by the
/// largest over the 3 × 3 cells around it.
fn max_3x3(v: &mut [f64], nx: usize, nz: usize, cols: &mut Vec<f64>) {
    cols.clear();
    cols.extend((0..nx * nz).map(|c| {
        let (ix, iz) = (c / nz, c % nz);
        (iz.saturating_sub(1)..(iz + 2).min(nz))
            .map(|k| v[ix * nz + k])
            .fold(f64::NEG_INFINITY, f64::max)
    }));
    for (c, out) in v.iter_mut().enumerate() {
        let (ix, iz) = (c / nz, c % nz);
        *out = (ix.saturating_sub(1)..(ix + 2).min(nx))
            .map(|k| cols[k * nz + iz])
            .fold(f64::NEG_INFINITY, f64::max);
    }
}

/// The distance from `p` to the farthest corner of the box with corners
/// `[-lo_x, hi_x] × [-lo_z, hi_z]` (the box's lower ends stored negated).
#[inline(always)]
fn farthest(p: [f64; 2], b: [f64; 4]) -> f64 {
    let dx = (p[0] + b[0]).max(b[1] - p[0]);
    let dz = (p[1] + b[2]).max(b[3] - p[1]);
    (dx * dx + dz * dz).sqrt()
}

impl Simulation {
    /// Whether the current lists hold every pair within the support through
    /// a step of at most `t` (see the module's text).
    pub(super) fn lists_cover(&mut self, t: f64) -> bool {
        let n = self.p.len();
        let b = &self.built;
        if self.stale || !b.reusable || b.x.len() != n || !t.is_finite() {
            return false;
        }
        let p = &self.p;
        // Each particle's displacement since the build, now (a) and at the
        // step's end at its present velocity (e).
        let disp = |i: usize| {
            let a = [p.x[i] - b.x[i], p.z[i] - b.z[i]];
            [a, [a[0] + t * p.u[i], a[1] + t * p.w[i]]]
        };
        // Per build cell (both classes) the boxes of a and e, as the
        // largest of −x, x, −z, z; then over the 3 × 3 cells around.
        let g = &self.grid;
        let cells = g.nx * g.nz;
        let mut boxes = std::mem::take(&mut self.reuse_boxes);
        boxes.clear();
        boxes.resize(8 * cells, f64::NEG_INFINITY);
        for ix in 0..g.nx {
            for iz in 0..g.nz {
                let c = g.cell_index(ix, iz);
                for j in g.cell_ranges(ix, iz).into_iter().flatten() {
                    for (k, v) in disp(j).into_iter().enumerate() {
                        let q = [-v[0], v[0], -v[1], v[1]];
                        for (m, q) in q.into_iter().enumerate() {
                            let slot = &mut boxes[(4 * k + m) * cells + c];
                            *slot = slot.max(q);
                        }
                    }
                }
            }
        }
        for field in boxes.chunks_mut(cells) {
            max_3x3(field, g.nx, g.nz, &mut self.scratch_cells);
        }
        let support = self.prm.kernel.support();
        let margin = SKIN_MARGIN * self.dx;
        let skin = self.skin;
        let boxes_ref = &boxes;
        let ok = self.pool.install(|| {
            (0..n).into_par_iter().all(|i| {
                let [a, e] = disp(i);
                // Every particle stays within the skin of where it was sorted
                // (the point sampler reads the build's cells).
                let own = (a[0] * a[0] + a[1] * a[1]).max(e[0] * e[0] + e[1] * e[1]);
                if own.sqrt() + margin > skin {
                    return false;
                }
                if b.kind[i] == Kind::Outflow {
                    return true; // no list
                }
                let (ix, iz) = g.cell_coords(b.x[i], b.z[i]);
                let c = g.cell_index(ix, iz);
                let bx = |k: usize| std::array::from_fn(|m| boxes_ref[(4 * k + m) * cells + c]);
                // The farthest any particle around can have come closer.
                let closer = farthest(a, bx(0)).max(farthest(e, bx(1)));
                support + closer + margin <= b.r2[i].sqrt()
            })
        });
        self.reuse_boxes = boxes;
        ok
    }

    /// Rebuilds the lists a saved state's [`BuiltLists`] record describes
    /// (the positions, kinds and radii of the build), bit for bit the lists
    /// the saving run holds. The particles must still be in the order that
    /// build sorted them into.
    pub(super) fn rebuild_lists(&mut self, built: BuiltLists) -> Result<()> {
        let mut order = std::mem::take(&mut self.order);
        self.grid.sort(&built.x, &built.z, &built.kind, &mut order);
        let sorted = order.iter().enumerate().all(|(k, &o)| k == o);
        self.order = order;
        if !sorted {
            return Err(Error::State(
                "the saved lists do not match the particles' order".into(),
            ));
        }
        let r2 = &built.r2;
        let over = self.nbrs.build(
            &self.pool,
            &self.grid,
            &built.x,
            &built.z,
            &built.kind,
            |i| r2[i],
        );
        if over.is_some() {
            return Err(Error::State("the saved lists overflow".into()));
        }
        self.built = built;
        Ok(())
    }
}
