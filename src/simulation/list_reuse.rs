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
//! cells around, it lies in the strip of cells two away on one side of
//! i's (the two columns two to the left and right, then the rows two above
//! and below in the three middle columns, [`strips`]), so at the build it
//! was farther from i along that axis than the gap G from i to that strip
//! (one cell side, support + skin, plus i's distance from its own cell's
//! side). The pair stays beyond the support while, along that axis, the
//! displacements of that strip's cells (their boxes) close the gap by no
//! more than G − support − margin. Every particle must also stay within
//! its own room of where it was sorted ([`own_room`], 2.175 Δx): that
//! keeps the particles beyond the 5 × 5 cells, two cell sides away, beyond
//! the support, and a point query reads the 5 × 5 cells around its point.
//! Water that moves together keeps its lists; a wall beside fast water
//! does not. Results stay the same bits for any thread count: the check
//! is exact and order-free (maxima), and the lists are rebuilt from the
//! same inputs.
//!
//! When the check fails only because some lists have no room left,
//! [`Simulation::refresh_lists`] renews those lists alone (a partial
//! rebuild), keeping the sort and every other list: the record is re-based
//! on the positions of that step, each room and gap less what the check has
//! bounded the closing to so far, so the same check holds from there on.
//! Late in case D at H/Δx 80 a step's check fails for some 50–100 of
//! 24 500 lists; the strips two away, the gap a re-sort alone renews, are
//! then what most often forces a full build.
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
//! and after a restore without the build's record (never, since the record,
//! re-based and with the renewed lists after partial rebuilds, is saved
//! with the state). Fluid turned outflow keeps its place among the
//! fluid: the pair pass computes its pairs as before, and the rates pass
//! gives it none. The outflow buffer's particles past its far end, beyond
//! the support of any fluid, are removed only when the lists are rebuilt
//! for another reason ([`Simulation::remove_spent_outflow`]): removed at
//! once, one left nearly every step, and the lists with it.

use super::{affine, cells, chunk_len, state, Simulation, SKIN_MARGIN};
use crate::error::{Error, Result};
use crate::sph::neighbours::CellGrid;
use crate::sph::particles::Kind;
use rayon::prelude::*;

/// The number of steps of its neighbourhood's motion a list is built for
/// (how fast the particles around can close in on it, times the step's
/// bound on dt, times this and [`LIST_SLACK`]).
pub(super) const LIST_STEPS: f64 = 2.0;

/// The factor on the motion term of a list's reach ([`Simulation::sort`]),
/// over the closing speed ([`closing_speed`]) that [`Simulation::lists_cover`]
/// bounds the relative motion by at the present velocities: room for the
/// velocities to change within the steps the list is built for.
///
/// Until 2026-12-24 the motion term was √2 (|u_i| + the largest speed
/// around) instead: what two particles could close in by if they moved
/// apart from each other, not together. Water that moves together (the
/// flume's approach flow, the nappe) keeps its lists with far less reach:
/// case D at H/Δx 80, 200 steps from t = 0, 287 700 lanes per step against
/// 349 700 (−18 %), full and partial builds 30 and 78 against 21 and 151.
/// The factor hardly matters there (1: 286 800 lanes, 22 full and 151
/// partial builds; 2: 287 700, 19 and 123; 3: 292 900, 17 and 116, with
/// partial rebuilds of up to a quarter of the lists), since the closing
/// speeds are small: 2 gives the fewest builds for no more lanes.
pub(super) const LIST_SLACK: f64 = 2.0;

/// A list's reach beyond the support and the acceleration margin, in Δx,
/// besides the motion: where the water is nearly at rest (the tank) the
/// motion alone would leave the lists no room for a second step.
///
/// Chosen by instruction counts (callgrind, case D at H/Δx = 40, 60 steps,
/// lists built in brackets): with LIST_STEPS 1 and no extra reach 3.09 G
/// (60 built); (1.5, 0.05 Δx) 2.96 G (45); (2, 0.03) 2.94 G (43); (2, 0.05)
/// 2.76 G (27); (2, 0.08) 2.90 G (24); (2.5, 0.05) 2.90 G (25). Longer
/// lists cost the pair loop more than the builds they save. (Measured with
/// the skin of then, 0.3 Δx, and the reach of the speeds, [`LIST_SLACK`].)
/// With the closing speed, case D at H/Δx 80, 200 steps from t = 0, lanes
/// per step and full/partial builds: 0.02 Δx 286 300 (41/48), 0.05 287 700
/// (30/78), 0.1 303 100 (21/108), 0.2 357 900 (18/108); 1 thread, one run
/// each: 414, 411, 419, 452 ns per particle-step.
pub(super) const LIST_EXTRA: f64 = 0.05;

/// How far (m, or m² for the squared rooms) the exact check
/// ([`Simulation::lists_cover_exactly`]) must find a particle past its own
/// room, a gap to the cells two away closed at the step's end, or a list
/// short, to count it against the partial rebuild
/// ([`Simulation::refresh_lists`]). That rebuild bounds the end's
/// displacement a + t u by |a| + |t u| for the own room, the strips' box
/// of a + t u by the sum of their boxes of a and of t u, and a list's
/// closing by the sum of the two corners' distances: never tighter, so it
/// fails where one of the first two is found, and renews every list found
/// short, failing where they are more than its share. The amount covers
/// the two tests' different roundings (of order 1e-16 here), so that a
/// rebuild that could pass is never skipped, and the lists stay the same
/// bits.
const UNMENDABLE: f64 = 1e-12;

/// A partial rebuild ([`Simulation::refresh_lists`]) renews at most one
/// list in this many; beyond, all are built.
const REFRESH_SHARE: usize = 16;

/// The fewest lists' radii a parallel job of a partial rebuild
/// ([`Simulation::refresh_lists`]) computes (each reads the 3 × 3 cells
/// around its particle).
const RADII_PER_JOB: usize = 32;

/// The lists partial rebuilds append, in entries per particle, before all
/// are built anew (and the appended ones dropped).
const REFRESH_ENTRIES: usize = 4;

/// How far a particle may move from where it was sorted before the lists
/// are all built anew, given the cells' side: the most that keeps a
/// particle beyond the 5 × 5 cells around another's (at least two sides
/// away at the sort) beyond the support and the margin when both have
/// moved, (2 side − support − margin) / 2; 2.175 Δx with cells of 3.7 Δx.
/// A point query ([`crate::sph::point_sampling`]) visits the 5 × 5 cells
/// around its point, which hold every particle within support + this of
/// it.
fn own_room(side: f64, support: f64, margin: f64) -> f64 {
    side - 0.5 * (support + margin)
}

/// A list's squared radius R_i²: the support, the margin, [`LIST_EXTRA`],
/// and [`LIST_SLACK`] times `dt` of motion at the `closing` speed (of the
/// particles in the 3 × 3 cells around toward i, [`closing_speed`]), at
/// most `full` (support + skin). [`Simulation::sort`] gives every list
/// this reach, and [`Simulation::refresh_lists`] every list it renews.
#[inline(always)]
pub(super) fn list_radius2([support, full]: [f64; 2], dx: f64, dt: f64, closing: f64) -> f64 {
    let motion = LIST_SLACK * dt * closing;
    let r = (support + SKIN_MARGIN * dx + LIST_EXTRA * dx + motion).min(full);
    r * r
}

/// A box of 2-vectors (velocities, displacements), as the largest −x, x,
/// −z, z.
pub(super) type VectorBox = [f64; 4];

/// The box of no vectors, the start of a union.
pub(super) const EMPTY_BOX: VectorBox = [f64::NEG_INFINITY; 4];

/// `b` grown to hold the vector `v`.
#[inline(always)]
pub(super) fn grown(b: VectorBox, v: [f64; 2]) -> VectorBox {
    [
        b[0].max(-v[0]),
        b[1].max(v[0]),
        b[2].max(-v[1]),
        b[3].max(v[1]),
    ]
}

/// The union of two boxes (of any number of sides, [`VectorBox`] and
/// [`Boxes`] alike).
#[inline(always)]
pub(super) fn union<const N: usize>(a: [f64; N], b: &[f64; N]) -> [f64; N] {
    std::array::from_fn(|k| a[k].max(b[k]))
}

/// The fastest that particles with velocities in `around` can close in
/// on one with velocity `v`, as [`Simulation::lists_cover`] bounds it: the
/// distance from `v` to the box's farthest corner. At most √2 (|v| + the
/// largest speed in the box); zero where all move alike.
#[inline(always)]
pub(super) fn closing_speed(v: [f64; 2], around: &VectorBox) -> f64 {
    farthest2(v, around).sqrt()
}

/// How far the strips of the cells two away ([`strips`], `b` their box of
/// displacements, the largest −x, x, −z, z) can have closed each side's gap
/// (−x, +x, −z, +z: [`BuiltLists::ring`]) to a particle displaced by `p`.
#[inline(always)]
fn closing(p: [f64; 2], b: &[f64]) -> [f64; 4] {
    [b[1] - p[0], p[0] + b[0], b[3] - p[1], p[1] + b[2]]
}

/// `r2` (a squared room, −1 for none) less `by`, squared again.
#[inline(always)]
fn shrunk(r2: f64, by: f64) -> f64 {
    let r = if r2 < 0.0 { -1.0 } else { r2.sqrt() - by };
    if r >= 0.0 {
        r * r
    } else {
        -1.0
    }
}

/// Whether a particle of this kind at the build has no list (an outflow
/// particle): its record's rooms and gaps are infinite, and no check
/// reads them.
#[inline(always)]
fn listless(kind: Kind) -> bool {
    kind == Kind::Outflow
}

/// What the current lists were built from.
#[derive(Clone, Debug, Default)]
pub(super) struct BuiltLists {
    /// Whether the lists may be kept (built for stepping, nothing added,
    /// removed or turned fluid since).
    pub reusable: bool,
    /// Positions at the build (where the particles were sorted).
    pub x: Vec<f64>,
    /// Positions at the build (where the particles were sorted).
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
    /// support and the margin; infinite for an outflow particle (no list,
    /// which its build `kind` tells), and on a side whose strip holds no
    /// particle once a partial rebuild has re-based it.
    pub ring: Vec<[f64; 4]>,
    /// How far each particle may still move from `xr`, `zr`, squared (−1
    /// where it may not): within [`own_room`] of where it was sorted.
    pub own2: Vec<f64>,
    /// The positions the displacements are measured from: those of the
    /// build, or of the last partial rebuild
    /// ([`Simulation::refresh_lists`]), which re-bases `room2`, `ring` and
    /// `own2` on them.
    pub xr: Vec<f64>,
    /// See `xr`.
    pub zr: Vec<f64>,
    /// The least of `room2` over the particles, of each side's `ring`, and
    /// of `own2`: [`Simulation::lists_cover`]'s quick test compares the
    /// largest motion with them.
    pub least: [f64; 6],
    /// Partial rebuilds since the build.
    pub refreshes: u64,
}

/// The largest displacement since the build, and the largest velocity,
/// per axis, over every particle: |a_x|, |a_z|, |u_x|, |u_z| (infinite for
/// a value that is not a number).
pub(super) type Motion = [f64; 4];

/// One particle's part of the record [`BuiltLists::derive`] fills: its
/// build cell, the room its list leaves and the gaps to the cells two away
/// (see the fields of [`BuiltLists`]), from its position, squared radius
/// and kind at the build.
#[inline(always)]
fn derived_of(
    grid: &CellGrid,
    [x, z]: [f64; 2],
    r2: f64,
    kind: Kind,
    [support, margin]: [f64; 2],
) -> (u32, f64, [f64; 4]) {
    let (ix, iz) = grid.cell_coords(x, z);
    let cell = grid.cell_index(ix, iz) as u32;
    if listless(kind) {
        return (cell, f64::INFINITY, [f64::INFINITY; 4]);
    }
    let side = grid.cell;
    let room = r2.sqrt() - support - margin;
    let room2 = if room >= 0.0 { room * room } else { -1.0 };
    // Where i lies in its cell (clamped into it: a point clamped into the
    // grid has no cells beyond it on that side, and on the other its gap
    // is only larger).
    let ox = (x - (grid.origin[0] + ix as f64 * side)).clamp(0.0, side);
    let oz = (z - (grid.origin[1] + iz as f64 * side)).clamp(0.0, side);
    let gap = |o: f64| side + o - support - margin;
    (
        cell,
        room2,
        [gap(ox), gap(side - ox), gap(oz), gap(side - oz)],
    )
}

/// The minima of `least`'s first five values, as a reduction's step.
#[inline(always)]
fn least5(a: [f64; 5], b: [f64; 5]) -> [f64; 5] {
    std::array::from_fn(|k| a[k].min(b[k]))
}

impl BuiltLists {
    /// A new record of the lists [`Simulation::sort`] is about to build
    /// from the particles at `x`, `z` of kinds `kind`, particle i's list
    /// with the squared radius `radius2(i)`: the build's positions, radii
    /// and kinds, and what the check derives from them (each particle's
    /// cell, room and gaps, [`BuiltLists::least`]; `own2`, `xr` and `zr`
    /// started afresh), in one parallel pass.
    pub(super) fn record<F: Fn(usize) -> f64 + Sync>(
        &mut self,
        pool: &rayon::ThreadPool,
        grid: &CellGrid,
        [x, z]: [&[f64]; 2],
        kind: &[Kind],
        radius2: F,
        [support, margin, own]: [f64; 3],
    ) {
        let n = x.len();
        for v in [
            &mut self.x,
            &mut self.z,
            &mut self.r2,
            &mut self.room2,
            &mut self.xr,
            &mut self.zr,
        ] {
            v.resize(n, 0.0);
        }
        self.own2.clear();
        self.own2.resize(n, own * own);
        self.kind.clear();
        self.kind.extend_from_slice(kind);
        self.cell.resize(n, 0);
        self.ring.resize(n, [0.0; 4]);
        self.refreshes = 0;
        let least = pool.install(|| {
            (
                self.x.par_iter_mut(),
                self.z.par_iter_mut(),
                self.xr.par_iter_mut(),
                self.zr.par_iter_mut(),
                self.r2.par_iter_mut(),
                self.cell.par_iter_mut(),
                self.room2.par_iter_mut(),
                self.ring.par_iter_mut(),
            )
                .into_par_iter()
                .enumerate()
                .with_min_len(1024)
                .map(|(i, (bx, bz, xr, zr, r2, c, room2, ring))| {
                    (*bx, *bz, *xr, *zr, *r2) = (x[i], z[i], x[i], z[i], radius2(i));
                    (*c, *room2, *ring) =
                        derived_of(grid, [x[i], z[i]], *r2, kind[i], [support, margin]);
                    [*room2, ring[0], ring[1], ring[2], ring[3]]
                })
                .reduce(|| [f64::INFINITY; 5], least5)
        });
        self.least = std::array::from_fn(|k| if k < 5 { least[k] } else { own * own });
    }

    /// Fills `cell`, `room2`, `ring`, `own2` and `least` from the record,
    /// and starts `xr`, `zr` at the build's positions with no partial
    /// rebuild yet: [`BuiltLists::record`] of the record's own positions,
    /// radii and kinds, so a run restored from its state holds the bits of
    /// the run that built the lists.
    fn derive(&mut self, pool: &rayon::ThreadPool, grid: &CellGrid, consts: [f64; 3]) {
        let take = std::mem::take::<Vec<f64>>;
        let (x, z, r2) = (take(&mut self.x), take(&mut self.z), take(&mut self.r2));
        let kind = std::mem::take(&mut self.kind);
        self.record(pool, grid, [&x, &z], &kind, |i| r2[i], consts);
    }

    /// [`BuiltLists::least`] from the record as it is.
    fn find_least(&mut self, pool: &rayon::ThreadPool) {
        let (room2, ring, own2) = (&self.room2, &self.ring, &self.own2);
        self.least = pool.install(|| {
            (0..room2.len())
                .into_par_iter()
                .with_min_len(1024)
                .map(|i| {
                    let r = &ring[i];
                    [room2[i], r[0], r[1], r[2], r[3], own2[i]]
                })
                .reduce(
                    || [f64::INFINITY; 6],
                    |a, b| std::array::from_fn(|k| a[k].min(b[k])),
                )
        });
    }
}

/// What [`Simulation::write_refreshed`] writes into a saved state.
pub(super) struct Refreshed {
    refreshes: u64,
    xr: Vec<f64>,
    zr: Vec<f64>,
    room2: Vec<f64>,
    own2: Vec<f64>,
    ring: Vec<[f64; 4]>,
    entries: Vec<u32>,
    lists: Vec<[usize; 4]>,
}

impl Refreshed {
    /// Reads it for `n` particles.
    pub(super) fn read(r: &mut state::Reader, n: usize) -> Result<Refreshed> {
        let refreshes = r.u64()?;
        let (xr, zr, room2, own2) = (r.f64s()?, r.f64s()?, r.f64s()?, r.f64s()?);
        let flat = r.f64s()?;
        if [xr.len(), zr.len(), room2.len(), own2.len(), flat.len() / 4] != [n; 5]
            || flat.len() % 4 != 0
        {
            return Err(Error::State(
                "re-based list record of another length".into(),
            ));
        }
        let ring = flat
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect();
        let bytes = r.bytes()?;
        if bytes.len() % 4 != 0 {
            return Err(Error::State("renewed lists of a broken length".into()));
        }
        let entries = bytes
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        let count = r.u64()? as usize;
        if count > n {
            return Err(Error::State("more renewed lists than particles".into()));
        }
        let mut lists = Vec::with_capacity(count);
        for _ in 0..count {
            let mut l = [0usize; 4];
            for v in &mut l {
                *v = usize::try_from(r.u64()?)
                    .map_err(|_| Error::State("a renewed list out of range".into()))?;
            }
            lists.push(l);
        }
        Ok(Refreshed {
            refreshes,
            xr,
            zr,
            room2,
            own2,
            ring,
            entries,
            lists,
        })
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

/// Per cell (column-major `nx × nz`, the rows of each column's span), the
/// boxes of `v` over each side's strip of the cells two away: component k
/// over the strip on the side k mod 4 names, 0 the cells two to the right
/// (+x: column +2, rows −2 to 2), 1 to the left, 2 above (+z: row +2,
/// columns −1 to 1), 3 below. These strips make up the 5 × 5 cells around
/// less the 3 × 3; a particle in one lies beyond the 3 × 3 along that
/// axis, and component k of a box ([`Boxes`]: the largest −x, x, −z, z)
/// is its motion toward the cell from that side. Cells beyond the spans
/// count as empty.
fn strips<const N: usize>(
    pool: &rayon::ThreadPool,
    v: &[[f64; N]],
    spans: &[cells::Span],
    [nx, nz]: [usize; 2],
    out: &mut Vec<[f64; N]>,
    empty: [f64; N],
) {
    if out.len() != nx * nz {
        out.clear();
        out.resize(nx * nz, empty);
    }
    let at = |jx: usize, jz: usize| {
        let [lo, hi] = spans[jx];
        (lo..hi).contains(&jz).then(|| &v[jx * nz + jz])
    };
    pool.install(|| {
        out.par_chunks_mut(nz)
            .enumerate()
            .with_min_len(cells::columns_per_job(nz))
            .for_each(|(ix, col)| {
                let [lo, hi] = spans[ix];
                for (iz, o) in col.iter_mut().enumerate().take(hi).skip(lo) {
                    let mut m = empty;
                    let rows = iz.saturating_sub(2)..(iz + 3).min(nz);
                    let cols = ix.saturating_sub(1)..(ix + 2).min(nx);
                    let mut take = |side: usize, b: Option<&[f64; N]>| {
                        if let Some(b) = b {
                            for k in (side..N).step_by(4) {
                                m[k] = m[k].max(b[k]);
                            }
                        }
                    };
                    for jz in rows {
                        if ix + 2 < nx {
                            take(0, at(ix + 2, jz));
                        }
                        if ix >= 2 {
                            take(1, at(ix - 2, jz));
                        }
                    }
                    for jx in cols {
                        if iz + 2 < nz {
                            take(2, at(jx, iz + 2));
                        }
                        if iz >= 2 {
                            take(3, at(jx, iz - 2));
                        }
                    }
                    *o = m;
                }
            })
    });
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
        let most = |a: Motion, b: Motion| union(a, &b);
        let n = p.len();
        affine::run(
            &self.pool,
            affine::ranges(n, chunk_len(n)),
            |r| r.len(),
            |r| {
                r.map(|i| [p.x[i] - b.xr[i], p.z[i] - b.zr[i], p.u[i], p.w[i]].map(magnitude))
                    .fold([0.0; 4], most)
            },
        )
        .into_iter()
        .fold([0.0; 4], most)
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
        let [ax, az, ux, uz] = motion;
        let slack = 1.0 + 1e-9;
        let (dx, dz) = ((ax + t * ux) * slack, (az + t * uz) * slack);
        let d2 = dx * dx + dz * dz;
        let [room2, gx0, gx1, gz0, gz1, own2] = self.built.least;
        4.0 * d2 <= room2 && 2.0 * dx <= gx0.min(gx1) && 2.0 * dz <= gz0.min(gz1) && d2 <= own2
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
            let a = [p.x[i] - b.xr[i], p.z[i] - b.zr[i]];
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
        let dims = [g.nx, g.nz];
        let pool = &self.pool;
        // Each side's strip of the cells two away, from the cells' own
        // boxes; then those over the 3 × 3 cells around. Only the cells
        // within the spans are written, and only those of the build's
        // particles are read below.
        let mut ring = std::mem::take(&mut self.reuse_ring);
        strips(pool, &boxes, &spans, dims, &mut ring, empty);
        cells::union_3x3(pool, &mut boxes, &mut spans, dims, &mut tmp, empty, union);
        self.reuse_tmp = tmp;
        let (boxes_ref, ring_ref) = (&boxes, &ring);
        // Whether i's list covers the step: 0 it does; 1 it does not, but a
        // partial rebuild may mend it; 2 the lists must all be built. And
        // whether the list is short (a pair within it may close in).
        let covered = |i: usize| -> (u8, bool) {
            let [a, e] = disp(i);
            // Every particle stays within its own room of where it was
            // sorted (see [`own_room`]).
            let (own_now, own_end) = (a[0] * a[0] + a[1] * a[1], e[0] * e[0] + e[1] * e[1]);
            let closer = |bx: &Boxes| farthest2(a, &bx[..4]).max(farthest2(e, &bx[4..]));
            let c = b.cell[i] as usize;
            // The farthest any particle of the 3 × 3 cells around can
            // have come closer (the pairs the list may hold).
            let closest = closer(&boxes_ref[c]);
            let listed = closest <= b.room2[i];
            // A particle of the 5 × 5 cells beyond them lies in the
            // strip of cells two away on one side ([`strips`]), and
            // the gap on that side alone keeps it beyond the support:
            // how far any of them can have closed it along that axis.
            let (r, bx) = (&b.ring[i], &ring_ref[c]);
            let (now, end) = (closing(a, &bx[..4]), closing(e, &bx[4..]));
            let open = listless(b.kind[i]);
            let short = closest > b.room2[i] + UNMENDABLE;
            if !open && (0..4).any(|k| end[k] > r[k] + UNMENDABLE)
                || own_end > b.own2[i] + UNMENDABLE
            {
                // The partial rebuild's test bounds the step's end no
                // tighter (see [`UNMENDABLE`]): it would fail.
                return (2, short);
            }
            let beyond = open || (0..4).all(|k| now[k].max(end[k]) <= r[k]);
            let ok = own_now.max(own_end) <= b.own2[i] && listed && beyond;
            (u8::from(!ok), short)
        };
        // The partial rebuild renews every short list (its test is no
        // tighter), and fails when they are more than its share.
        let most = self.grid.fluid_count() / REFRESH_SHARE;
        // A chunk that finds a list the partial rebuild cannot mend, or
        // the short lists past its share, stops the chunks not yet begun;
        // one that finds a list short scans on, for such a list.
        use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering::Relaxed};
        let (hopeless, shorts) = (AtomicBool::new(false), AtomicUsize::new(0));
        let worst = affine::run(
            &self.pool,
            affine::ranges(n, chunk_len(n)),
            |r| r.len(),
            |r| {
                if hopeless.load(Relaxed) {
                    return 2;
                }
                let (mut worst, mut count) = (0, 0);
                for i in r {
                    let (status, short) = covered(i);
                    worst = worst.max(status);
                    count += usize::from(short);
                    if worst == 2 {
                        break;
                    }
                }
                if worst == 2 || shorts.fetch_add(count, Relaxed) + count > most {
                    hopeless.store(true, Relaxed);
                    worst = 2;
                }
                worst
            },
        )
        .into_iter()
        .max()
        .unwrap_or(0);
        self.reuse_ring = ring;
        self.reuse_boxes = boxes;
        self.mendable = worst < 2;
        worst == 0
    }

    /// Renews only the lists that no longer cover a step of at most `t`,
    /// after [`Self::lists_cover`] found that some do not (its boxes are
    /// read here): a partial rebuild. Returns whether the lists now cover
    /// the step; if not (a particle left its skin, a pair from cells two
    /// apart may close in, too many lists fail, or the appended lists
    /// grow too long), the caller sorts and builds them all.
    ///
    /// Every particle's record is first re-based on the positions of now:
    /// its room and gaps lose what the displacements since the build can
    /// have closed (the bounds of the check, from the displacements now),
    /// and its own room what it has moved. The check of the coming step
    /// against the re-based record (displacements t u from now) then names
    /// the lists to renew: each is built anew from the 3 × 3 cells around
    /// the cell its particle was sorted into, with the reach a build would
    /// give it (`reach`, the time the lists are built for), and appended
    /// ([`NeighbourList::rebuild_some`]). The particles keep their order
    /// and cells, and a pair beyond those 3 × 3 cells stays covered by the
    /// gaps, as before.
    ///
    /// [`NeighbourList::rebuild_some`]: crate::sph::neighbours::NeighbourList::rebuild_some
    pub(super) fn refresh_lists(&mut self, t: f64, reach: f64) -> bool {
        if !(self.mendable && self.lists_kept(t) && reach.is_finite()) {
            return false;
        }
        let mut boxes = std::mem::take(&mut self.refresh_boxes);
        let renewed = self.renew_lists(t, reach, &mut boxes);
        self.refresh_boxes = boxes;
        renewed
    }

    /// [`Self::refresh_lists`] with its scratch.
    fn renew_lists(&mut self, t: f64, reach: f64, scratch: &mut [Vec<[f64; 4]>; 3]) -> bool {
        let n = self.p.len();
        let g = &self.grid;
        let pool = &self.pool;
        let p = &self.p;
        // Per build cell, the box of the displacements t u of the coming
        // step, over the 3 × 3 cells around and each side's strip.
        let empty = EMPTY_BOX;
        let [tu3, tu5, tmp] = scratch;
        let mut spans = Vec::new();
        cells::reduce(pool, g, tu3, &mut spans, empty, |m, j| {
            grown(m, [t * p.u[j], t * p.w[j]])
        });
        let dims = [g.nx, g.nz];
        strips(pool, tu3, &spans, dims, tu5, empty);
        cells::union_3x3(pool, tu3, &mut spans, dims, tmp, empty, union);
        // Re-base, and check the coming step from here: 0 holds, 1 the
        // list must be renewed, 2 the lists must all be built.
        let (boxes, ring5) = (&self.reuse_boxes, &self.reuse_ring);
        let b = &mut self.built;
        let (cell, kind) = (&b.cell, &b.kind);
        let status: Vec<u8> = pool.install(|| {
            (
                b.xr.par_iter_mut(),
                b.zr.par_iter_mut(),
                b.room2.par_iter_mut(),
                b.ring.par_iter_mut(),
                b.own2.par_iter_mut(),
            )
                .into_par_iter()
                .enumerate()
                .map(|(i, (xr, zr, room2, ring, own2))| {
                    let a = [p.x[i] - *xr, p.z[i] - *zr];
                    (*xr, *zr) = (p.x[i], p.z[i]);
                    let c = cell[i] as usize;
                    *room2 = shrunk(*room2, farthest2(a, &boxes[c][..4]).sqrt());
                    *own2 = shrunk(*own2, (a[0] * a[0] + a[1] * a[1]).sqrt());
                    // A side whose strip holds no particle closes by −∞:
                    // its gap becomes infinite, the others' stay checked.
                    let open = listless(kind[i]);
                    if !open {
                        let closed = closing(a, &ring5[c][..4]);
                        (0..4).for_each(|k| ring[k] -= closed[k]);
                    }
                    let e = [t * p.u[i], t * p.w[i]];
                    let own = e[0] * e[0] + e[1] * e[1] <= *own2;
                    let coming = closing(e, &tu5[c]);
                    let beyond = open || (0..4).all(|k| coming[k] <= ring[k]);
                    if !(own && beyond) {
                        2
                    } else if farthest2(e, &tu3[c]) <= *room2 {
                        0
                    } else {
                        1
                    }
                })
                .collect()
        });
        if status.contains(&2) {
            return false;
        }
        // A plain scan: jobs of a few thousand particles, so that the small
        // cases run it as one.
        let ids: Vec<usize> = pool.install(|| {
            (0..n)
                .into_par_iter()
                .with_min_len(4096)
                .filter(|&i| status[i] == 1)
                .collect()
        });
        let fluid = self.grid.fluid_count();
        if ids.len() > fluid / REFRESH_SHARE {
            return false;
        }
        // The reach a build would give each (the closing speed of the
        // particles in the 3 × 3 cells around its own).
        let support = self.prm.kernel.support();
        let margin = SKIN_MARGIN * self.dx;
        let full = support + self.skin;
        let dx = self.dx;
        let radius2: Vec<f64> = pool.install(|| {
            ids.par_iter()
                .with_min_len(RADII_PER_JOB)
                .map(|&i| {
                    let c = cell[i] as usize;
                    let (ix, iz) = (c / g.nz, c % g.nz);
                    let mut around = EMPTY_BOX;
                    for jx in ix.saturating_sub(1)..(ix + 2).min(g.nx) {
                        for jz in iz.saturating_sub(1)..(iz + 2).min(g.nz) {
                            for r in g.cell_ranges(jx, jz) {
                                around = r.fold(around, |m, j| grown(m, [p.u[j], p.w[j]]));
                            }
                        }
                    }
                    let v = [p.u[i], p.w[i]];
                    list_radius2([support, full], dx, reach, closing_speed(v, &around))
                })
                .collect()
        });
        let over = self
            .nbrs
            .rebuild_some(g, [&p.x, &p.z], [&b.x, &b.z], &b.kind, &ids, &radius2);
        if over.is_some() || self.nbrs.appended() > REFRESH_ENTRIES * fluid {
            return false;
        }
        for (&i, &r2) in ids.iter().zip(&radius2) {
            b.room2[i] = shrunk(r2, support + margin);
            let e = [t * p.u[i], t * p.w[i]];
            if farthest2(e, &tu3[cell[i] as usize]) > b.room2[i] {
                return false;
            }
        }
        b.refreshes += 1;
        b.find_least(pool);
        true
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

    /// Writes what partial rebuilds changed since the build (the record
    /// re-based, the lists appended), for [`Refreshed::read`].
    pub(super) fn write_refreshed(&self, w: &mut state::Writer) {
        let b = &self.built;
        w.u64(b.refreshes);
        for v in [&b.xr, &b.zr, &b.room2, &b.own2] {
            w.f64s(v);
        }
        w.f64s(b.ring.as_flattened());
        let (entries, lists) = self.nbrs.appended_lists();
        w.bytes(
            &entries
                .iter()
                .flat_map(|e| e.to_le_bytes())
                .collect::<Vec<u8>>(),
        );
        w.u64(lists.len() as u64);
        for l in lists {
            l.iter().for_each(|&v| w.u64(v as u64));
        }
    }

    /// Puts back what [`Self::write_refreshed`] wrote, after
    /// [`Self::rebuild_lists`] rebuilt the lists of the build.
    pub(super) fn restore_refreshed(&mut self, f: Refreshed) -> Result<()> {
        self.nbrs
            .restore_appended(&f.entries, &f.lists)
            .map_err(|e| Error::State(format!("saved lists: {e}")))?;
        let b = &mut self.built;
        (b.refreshes, b.xr, b.zr, b.room2, b.own2, b.ring) =
            (f.refreshes, f.xr, f.zr, f.room2, f.own2, f.ring);
        b.find_least(&self.pool);
        Ok(())
    }

    /// The support, the margin and the own room ([`own_room`]) that
    /// [`BuiltLists::record`] and [`BuiltLists::derive`] take.
    pub(super) fn record_consts(&self) -> [f64; 3] {
        let (support, margin) = (self.prm.kernel.support(), SKIN_MARGIN * self.dx);
        [support, margin, own_room(self.grid.cell, support, margin)]
    }

    /// [`BuiltLists::derive`] for the current record.
    pub(super) fn derive_built(&mut self) {
        let consts = self.record_consts();
        self.built.derive(&self.pool, &self.grid, consts);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each side's strip ([`strips`]) is the maximum of its components over
    /// that strip's cells, found by brute force over the cells within the
    /// spans: on grids of one job and several, 1 and 2 threads, with random
    /// spans (a quarter of the columns dry) and garbage beyond them, which
    /// it must not read.
    #[test]
    fn each_side_s_strip_is_the_maximum_over_its_cells() {
        let mut rnd = crate::test_util::lcg(23);
        for (nx, nz) in [(1, 1), (5, 4), (9, 30), (40, 7)] {
            let spans = cells::random_spans(&mut rnd, nx, nz);
            let inside = |jx: usize, jz: usize| (spans[jx][0]..spans[jx][1]).contains(&jz);
            let v: Vec<[f64; 8]> = (0..nx * nz)
                .map(|c| {
                    if inside(c / nz, c % nz) {
                        std::array::from_fn(|_| rnd())
                    } else {
                        [1e9; 8]
                    }
                })
                .collect();
            let empty = [f64::NEG_INFINITY; 8];
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let mut out = vec![[2e9; 8]; nx * nz];
                strips(&pool, &v, &spans, [nx, nz], &mut out, empty);
                for ix in 0..nx {
                    for iz in spans[ix][0]..spans[ix][1] {
                        let mut want = empty;
                        for jx in 0..nx {
                            for jz in (0..nz).filter(|&jz| inside(jx, jz)) {
                                let (dx, dz) = (jx as i64 - ix as i64, jz as i64 - iz as i64);
                                let side = match (dx, dz) {
                                    (2, -2..=2) => 0,
                                    (-2, -2..=2) => 1,
                                    (-1..=1, 2) => 2,
                                    (-1..=1, -2) => 3,
                                    _ => continue,
                                };
                                for k in (side..8).step_by(4) {
                                    want[k] = want[k].max(v[jx * nz + jz][k]);
                                }
                            }
                        }
                        assert_eq!(out[ix * nz + iz], want, "{nx} x {nz}, cell ({ix}, {iz})");
                    }
                }
            }
        }
    }
}
