//! Keeping a step's cell sort and neighbour lists for the steps after it,
//! as long as they provably still hold every pair within the support.
//!
//! [`Simulation::sort`] builds each particle's list out to a radius R_i
//! sized for [`LIST_STEPS`] steps of its neighbourhood's motion, and keeps
//! what it built from: the positions, the radii and the kinds. Before a
//! step, [`Simulation::lists_cover`] checks them against where the particles
//! are now. Two particles i and j (j within the 3 × 3 cells around i's, in
//! the build's grid) that were not listed were at least R_i apart when the
//! lists were built; they can since have come closer by no more than
//! |a_i − a_j|, a being the displacement since the build, and by the end of
//! the coming step (at the present velocities, T being the bound on its dt)
//! by no more than |e_i − e_j|, e = a + T u; in between the distance moves
//! linearly, up to the accelerations the margin covers. So the lists still
//! hold every pair within the support through the step if, for every
//! particle i with a list,
//!
//! max_j max(|a_i − a_j|, |e_i − e_j|) + margin ≤ R_i − support,
//!
//! bounded by the farthest corner, from a_i and e_i, of the boxes of the a
//! and e of the 3 × 3 cells around i's build cell (both classes). A
//! particle j beyond those cells is in no list of i's. Within the 5 × 5
//! cells around, it lies in the cells two away on at least one side of
//! i's, so at the build it was farther from i along that axis than the gap
//! G from i to those cells (one cell side, support + skin, plus i's
//! distance from its own cell's side). The pair stays beyond the support
//! while, along each axis, the displacements of the 5 × 5 cells (their
//! boxes) close no gap by more than G − support − margin. Every particle
//! must also stay within the skin of where it was sorted, since the point
//! sampler reads the build's cells; this also covers the particles beyond
//! the 5 × 5 cells, two cell sides away. Water that moves together keeps
//! its lists; a wall beside fast water does not. Results stay the same
//! bits for any thread count: the check is exact and order-free (maxima),
//! and the lists are rebuilt from the same inputs.
//!
//! Without the 5 × 5 bound (before 2026-12-18) the check let two particles
//! from cells two apart close in by twice the skin's room, more than one
//! cell side leaves: `lists_are_dropped_when_particles_from_two_cells_away_close_in`
//! builds such a pair. In the whole run of case D at H/Δx = 40 the bound
//! drops the lists in 7 of 4 500 checks that the 3 × 3 bound alone passed.
//! A stricter, Euclidean form of it (the farthest corner of the 5 × 5
//! boxes within one cell side less the support and margin) dropped them
//! in 1 293 of 4 779; a brute-force search at each of those steps found no
//! pair within the support missing from the lists, so the hole was not hit
//! there.
//!
//! The lists are rebuilt anyway when particles were added or removed, when
//! inflow-buffer particles became fluid (the fluid come first in the sort),
//! and after a restore without the build's record (never, since the record
//! is saved with the state). Fluid turned outflow keeps its place among the
//! fluid: the pair pass computes its pairs as before, and the rates pass
//! gives it none. The outflow buffer's particles past its far end, beyond
//! the support of any fluid, are removed only when the lists are rebuilt
//! for another reason ([`Simulation::remove_spent_outflow`]): removed at
//! once, one left nearly every step, and the lists with it.

use super::{cells, Simulation, SKIN_MARGIN};
use crate::error::{Error, Result};
use crate::sph::neighbours::CellGrid;
use crate::sph::particles::Kind;
use rayon::prelude::*;

/// The number of steps of its neighbourhood's motion a list is built for
/// (the speeds of the particle and of the fastest around it, times the
/// step's bound on dt, times this).
pub(super) const LIST_STEPS: f64 = 2.0;

/// The factor on the motion term of a list's reach ([`Simulation::sort`]):
/// √2. [`Simulation::lists_cover`] bounds how far two particles have come
/// closer by the farthest corner of the box of the displacements around,
/// which is up to √2 times the largest displacement when the water moves
/// in several directions (beside a wall under the nappe's impact). Built
/// for the motion alone, such lists failed the check one step after they
/// were built: late in case D at H/Δx 80, those of about 50 fluid
/// particles and 46 walls of 24 500 particles, at every step.
pub(super) const LIST_CORNER: f64 = std::f64::consts::SQRT_2;

/// A list's reach beyond the support and the acceleration margin, in Δx,
/// besides the motion: where the water is nearly at rest (the tank) the
/// motion alone would leave the lists no room for a second step.
///
/// Chosen by instruction counts (callgrind, case D at H/Δx = 40, 60 steps,
/// lists built in brackets): with LIST_STEPS 1 and no extra reach 3.09 G
/// (60 built); (1.5, 0.05 Δx) 2.96 G (45); (2, 0.03) 2.94 G (43); (2, 0.05)
/// 2.76 G (27); (2, 0.08) 2.90 G (24); (2.5, 0.05) 2.90 G (25). Longer
/// lists cost the pair loop more than the builds they save. (Measured with
/// the skin of then, 0.3 Δx, and no [`LIST_CORNER`].)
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
    /// Derived from the above by [`BuiltLists::derive`]: each particle's
    /// build cell, and the room its list leaves, (R_i − support − margin)²
    /// (−1 where there is none, or no list).
    pub cell: Vec<u32>,
    /// See `cell`.
    pub room2: Vec<f64>,
    /// The room of the pairs beyond the 3 × 3 cells around the build cell,
    /// one per side (−x, +x, −z, +z): the gap at the build between i and
    /// the cells two away on that side (at least one cell side), less the
    /// support and the margin; infinite for an outflow particle (no list).
    pub ring: Vec<[f64; 4]>,
    /// The least of `room2` over the particles, and of each side's `ring`:
    /// [`Simulation::lists_cover`]'s quick test compares the largest
    /// motion with them.
    pub least: [f64; 5],
}

/// The largest displacement since the build, and the largest velocity,
/// per axis, over every particle: |a_x|, |a_z|, |u_x|, |u_z| (infinite for
/// a value that is not a number).
pub(super) type Motion = [f64; 4];

impl BuiltLists {
    /// Fills `cell`, `room2`, `ring` and `least` from the record (the same
    /// bits in the run that built the lists and in one restored from its
    /// state).
    fn derive(&mut self, pool: &rayon::ThreadPool, grid: &CellGrid, support: f64, margin: f64) {
        let n = self.x.len();
        self.cell.resize(n, 0);
        self.room2.resize(n, 0.0);
        self.ring.resize(n, [0.0; 4]);
        let (x, z, r2, kind) = (&self.x, &self.z, &self.r2, &self.kind);
        let side = grid.cell;
        self.least = pool.install(|| {
            (
                self.cell.par_iter_mut(),
                self.room2.par_iter_mut(),
                self.ring.par_iter_mut(),
            )
                .into_par_iter()
                .enumerate()
                .map(|(i, (c, room2, ring))| {
                    let (ix, iz) = grid.cell_coords(x[i], z[i]);
                    *c = grid.cell_index(ix, iz) as u32;
                    if kind[i] == Kind::Outflow {
                        // No list.
                        (*room2, *ring) = (f64::INFINITY, [f64::INFINITY; 4]);
                        return [f64::INFINITY; 5];
                    }
                    let room = r2[i].sqrt() - support - margin;
                    *room2 = if room >= 0.0 { room * room } else { -1.0 };
                    // Where i lies in its cell (clamped into it: a point
                    // clamped into the grid has no cells beyond it on that
                    // side, and on the other its gap is only larger).
                    let ox = (x[i] - (grid.origin[0] + ix as f64 * side)).clamp(0.0, side);
                    let oz = (z[i] - (grid.origin[1] + iz as f64 * side)).clamp(0.0, side);
                    let gap = |o: f64| side + o - support - margin;
                    *ring = [gap(ox), gap(side - ox), gap(oz), gap(side - oz)];
                    [*room2, ring[0], ring[1], ring[2], ring[3]]
                })
                .reduce(
                    || [f64::INFINITY; 5],
                    |a, b| std::array::from_fn(|k| a[k].min(b[k])),
                )
        });
    }
}

/// A cell's boxes of the displacements now and at the step's end, as the
/// largest of (−x, x, −z, z) for each.
type Boxes = [f64; 8];

/// The squared distance from `p` to the farthest corner of the box
/// `[-b[0], b[1]] × [-b[2], b[3]]`.
#[inline(always)]
fn farthest2(p: [f64; 2], b: &[f64]) -> f64 {
    let dx = (p[0] + b[0]).max(b[1] - p[0]);
    let dz = (p[1] + b[2]).max(b[3] - p[1]);
    dx * dx + dz * dz
}

impl Simulation {
    /// The largest motion since the build ([`Motion`]; zeros unless the
    /// lists may be kept), in one parallel pass.
    pub(super) fn motion_since_build(&self) -> Motion {
        let (p, b) = (&self.p, &self.built);
        if !(b.reusable && b.x.len() == p.len()) {
            return [0.0; 4];
        }
        let magnitude = |v: f64| if v.is_nan() { f64::INFINITY } else { v.abs() };
        self.pool.install(|| {
            (0..p.len())
                .into_par_iter()
                .with_min_len(1024)
                .map(|i| [p.x[i] - b.x[i], p.z[i] - b.z[i], p.u[i], p.w[i]].map(magnitude))
                .reduce(|| [0.0; 4], |a, b| std::array::from_fn(|k| a[k].max(b[k])))
        })
    }

    /// Whether the current lists hold every pair within the support through
    /// a step of at most `t` (see the module's text), given the fluid's
    /// largest speed `umax`.
    ///
    /// First a quick test, sufficient for the exact one: with D_x, D_z the
    /// largest |a| and |e| along each axis over all particles (|e_x| ≤
    /// |a_x| + t |u_x|), no pair has closed in by more than 2 D_x along x
    /// (2 D_z along z), nor by more than 2 |D| in all, and no particle has
    /// moved by more than |D|. If that leaves every list its room, and
    /// every gap to the cells two away, with a factor 1 + 1e-9 over the
    /// rounding, the lists hold. Water at rest (the tank) passes it and is
    /// spared the cell boxes; moving water takes the exact test, as before,
    /// and where the fluid's speed alone rules the quick test out (D ≥ t
    /// umax), the motion is not even gathered.
    /// Whenever the quick test passes, the exact one does too
    /// (`the_quick_list_check_keeps_lists_only_where_the_exact_one_does`),
    /// so the bits do not change.
    pub(super) fn lists_cover(&mut self, t: f64, umax: f64) -> bool {
        let hopeful = self.lists_kept(t) && 4.0 * (t * umax).powi(2) <= self.built.least[0];
        hopeful && self.lists_cover_quickly(t, self.motion_since_build())
            || self.lists_cover_exactly(t)
    }

    /// Whether the lists may be kept at all: built for stepping, with
    /// nothing added, removed or turned fluid since.
    fn lists_kept(&self, t: f64) -> bool {
        let b = &self.built;
        !self.stale && b.reusable && b.x.len() == self.p.len() && t.is_finite()
    }

    /// The quick test of [`Self::lists_cover`].
    pub(super) fn lists_cover_quickly(&self, t: f64, motion: Motion) -> bool {
        if !self.lists_kept(t) {
            return false;
        }
        let own_room = self.skin - SKIN_MARGIN * self.dx;
        let [ax, az, ux, uz] = motion;
        let slack = 1.0 + 1e-9;
        let (dx, dz) = ((ax + t * ux) * slack, (az + t * uz) * slack);
        let d2 = dx * dx + dz * dz;
        let [room2, gx0, gx1, gz0, gz1] = self.built.least;
        4.0 * d2 <= room2
            && 2.0 * dx <= gx0.min(gx1)
            && 2.0 * dz <= gz0.min(gz1)
            && d2 <= own_room * own_room
    }

    /// The exact test of [`Self::lists_cover`], particle by particle.
    pub(super) fn lists_cover_exactly(&mut self, t: f64) -> bool {
        if !self.lists_kept(t) {
            return false;
        }
        let n = self.p.len();
        let b = &self.built;
        let p = &self.p;
        // Each particle's displacement since the build, now (a) and at the
        // step's end at its present velocity (e).
        let disp = |i: usize| {
            let a = [p.x[i] - b.x[i], p.z[i] - b.z[i]];
            [a, [a[0] + t * p.u[i], a[1] + t * p.w[i]]]
        };
        // Per build cell (both classes) the boxes of a and e; then over the
        // 3 × 3 cells around.
        let g = &self.grid;
        let mut boxes = std::mem::take(&mut self.reuse_boxes);
        let empty: Boxes = [f64::NEG_INFINITY; 8];
        let mut spans = Vec::new();
        cells::reduce(&self.pool, g, &mut boxes, &mut spans, empty, |m, j| {
            let [a, e] = disp(j);
            let q = [-a[0], a[0], -a[1], a[1], -e[0], e[0], -e[1], e[1]];
            std::array::from_fn(|k| m[k].max(q[k]))
        });
        let mut tmp = std::mem::take(&mut self.reuse_tmp);
        let union = |a: Boxes, b: &Boxes| std::array::from_fn(|k| a[k].max(b[k]));
        let dims = [g.nx, g.nz];
        // Only the cells within the spans are written, and only those of
        // the build's particles are read below.
        let pool = &self.pool;
        cells::union_3x3(pool, &mut boxes, &mut spans, dims, &mut tmp, empty, union);
        // The same over the 5 × 5 cells around (the 3 × 3 unions' 3 × 3).
        let mut ring = std::mem::take(&mut self.reuse_ring);
        cells::union_3x3_into(
            pool, &boxes, &mut ring, &mut spans, dims, &mut tmp, empty, union,
        );
        self.reuse_tmp = tmp;
        let margin = SKIN_MARGIN * self.dx;
        let own_room = self.skin - margin;
        let own2 = own_room * own_room;
        let (boxes_ref, ring_ref) = (&boxes, &ring);
        let ok = self.pool.install(|| {
            (0..n).into_par_iter().all(|i| {
                let [a, e] = disp(i);
                // Every particle stays within the skin of where it was sorted
                // (the point sampler reads the build's cells).
                let own = (a[0] * a[0] + a[1] * a[1]).max(e[0] * e[0] + e[1] * e[1]);
                let closer = |bx: &Boxes| farthest2(a, &bx[..4]).max(farthest2(e, &bx[4..]));
                let c = b.cell[i] as usize;
                // The farthest any particle of the 3 × 3 cells around can
                // have come closer (the pairs the list may hold).
                let listed = closer(&boxes_ref[c]) <= b.room2[i];
                // A particle of the 5 × 5 cells beyond them lies in the
                // cells two away on at least one side, and the gap on that
                // side alone keeps it beyond the support: how far any of
                // them can have closed it along that axis.
                let (r, bx) = (&b.ring[i], &ring_ref[c]);
                let beyond = r[0] == f64::INFINITY
                    || (bx[1] - a[0]).max(bx[5] - e[0]) <= r[0]
                        && (a[0] + bx[0]).max(e[0] + bx[4]) <= r[1]
                        && (bx[3] - a[1]).max(bx[7] - e[1]) <= r[2]
                        && (a[1] + bx[2]).max(e[1] + bx[6]) <= r[3];
                own <= own2 && listed && beyond
            })
        });
        self.reuse_ring = ring;
        self.reuse_boxes = boxes;
        ok
    }

    /// Rebuilds the lists a saved state's [`BuiltLists`] record describes
    /// (the positions, kinds and radii of the build), bit for bit the lists
    /// the saving run holds. The particles must still be in the order that
    /// build sorted them into.
    pub(super) fn rebuild_lists(&mut self, built: BuiltLists) -> Result<()> {
        let mut order = std::mem::take(&mut self.order);
        let grid = &mut self.grid;
        self.pool
            .install(|| grid.sort(&built.x, &built.z, &built.kind, &mut order));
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
        self.derive_built();
        Ok(())
    }

    /// [`BuiltLists::derive`] for the current record.
    pub(super) fn derive_built(&mut self) {
        let (support, margin) = (self.prm.kernel.support(), SKIN_MARGIN * self.dx);
        self.built.derive(&self.pool, &self.grid, support, margin);
    }
}
