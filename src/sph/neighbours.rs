//! Cell-list neighbour search over particles sorted by class and cell.
//!
//! Cells are square, of side `support + skin`. After [`CellGrid::sort`] the
//! fluid particles come first, then every other particle (walls, buffers);
//! within each class the particles of each cell are contiguous and cells
//! are numbered column by column (z fastest: the flumes are long and
//! shallow, so there are many short columns), so the 3 × 3 block of one
//! class around a point is three contiguous index ranges. The grid and
//! lists are rebuilt when they no longer cover a step (checked before each
//! step, `simulation/list_reuse.rs`); the skin covers the motion within the
//! step, so all four Runge–Kutta stages reuse them.
//!
//! Each pair of fluid particles is listed once, by its first particle
//! ([`SYMMETRIC`]): fluid particle i scans the fluid cells ahead of it only
//! (the rest of its own cell column's block, and the column to the right), which halves
//! the fluid candidates, and the non-fluid cells around it. Walls and
//! inflow-buffer particles scan the fluid cells only (they read nothing
//! else); outflow-buffer particles have no list.

use crate::sph::particles::Kind;
use multiversion::multiversion;
use rayon::prelude::*;

/// The class of a particle in the sort: 0 for fluid, 1 for the rest.
#[inline(always)]
fn class(k: Kind) -> usize {
    (k != Kind::Fluid) as usize
}

/// A uniform cell grid over a box, over two classes of particles.
#[derive(Clone, Debug)]
pub struct CellGrid {
    /// Lower-left corner of the grid (m).
    pub origin: [f64; 2],
    /// Cell side (m).
    pub cell: f64,
    /// Cells in x.
    pub nx: usize,
    /// Cells in z.
    pub nz: usize,
    /// `start[c]..start[c+1]` are the particles of cell c (after sorting):
    /// the fluid's cells c < nx·nz first, then the others' cells nx·nz + c,
    /// with c = [`CellGrid::cell_index`].
    pub start: Vec<usize>,
    counts: Vec<usize>,
    cell_of: Vec<usize>,
}

impl CellGrid {
    /// A grid covering `[x0, x1] × [z0, z1]` with cells of side `cell`.
    pub fn new(x: [f64; 2], z: [f64; 2], cell: f64) -> CellGrid {
        let nx = (((x[1] - x[0]) / cell).ceil() as usize).max(1);
        let nz = (((z[1] - z[0]) / cell).ceil() as usize).max(1);
        CellGrid {
            origin: [x[0], z[0]],
            cell,
            nx,
            nz,
            start: vec![0; 2 * nx * nz + 1],
            counts: vec![0; 2 * nx * nz],
            cell_of: Vec::new(),
        }
    }

    /// Cell coordinates of a point (clamped into the grid).
    #[inline(always)]
    pub fn cell_coords(&self, x: f64, z: f64) -> (usize, usize) {
        // Truncation equals floor for the non-negative values kept; negative
        // ones and NaN clamp to cell 0 (`as usize` saturates).
        let fx = (x - self.origin[0]) / self.cell;
        let fz = (z - self.origin[1]) / self.cell;
        let ix = if fx > 0.0 {
            (fx as usize).min(self.nx - 1)
        } else {
            0
        };
        let iz = if fz > 0.0 {
            (fz as usize).min(self.nz - 1)
        } else {
            0
        };
        (ix, iz)
    }

    /// The number of cell (ix, iz) within a class: column by column.
    #[inline(always)]
    pub fn cell_index(&self, ix: usize, iz: usize) -> usize {
        ix * self.nz + iz
    }

    /// Whether a point is inside the grid box.
    #[inline]
    pub fn contains(&self, x: f64, z: f64) -> bool {
        x >= self.origin[0]
            && z >= self.origin[1]
            && x <= self.origin[0] + self.nx as f64 * self.cell
            && z <= self.origin[1] + self.nz as f64 * self.cell
    }

    /// Computes the class-and-cell-sorted order of the points (a stable
    /// counting sort: within a cell the previous order is kept, so the
    /// result is deterministic) and fills `start`. Returns the permutation
    /// in `order`.
    pub fn sort(&mut self, x: &[f64], z: &[f64], kind: &[Kind], order: &mut Vec<usize>) {
        let n = x.len();
        let cells = self.nx * self.nz;
        let mut cell_of = std::mem::take(&mut self.cell_of);
        cell_of.clear();
        cell_of.par_extend((0..n).into_par_iter().with_min_len(2048).map(|i| {
            let (ix, iz) = self.cell_coords(x[i], z[i]);
            class(kind[i]) * cells + self.cell_index(ix, iz)
        }));
        self.cell_of = cell_of;
        self.counts.iter_mut().for_each(|c| *c = 0);
        for &c in &self.cell_of {
            self.counts[c] += 1;
        }
        let mut acc = 0;
        for (c, cnt) in self.counts.iter().enumerate() {
            self.start[c] = acc;
            acc += cnt;
        }
        self.start[self.counts.len()] = acc;
        order.clear();
        order.resize(n, 0);
        let mut fill = self.start[..self.counts.len()].to_vec();
        for (i, &c) in self.cell_of.iter().enumerate() {
            order[fill[c]] = i;
            fill[c] += 1;
        }
    }

    /// The number of fluid particles (they are `0..fluid_count()`), valid
    /// after [`CellGrid::sort`].
    pub fn fluid_count(&self) -> usize {
        self.start[self.nx * self.nz]
    }

    /// The pair pass's spans, one per cell column k: `[a, b, c]` with the
    /// column's fluid `a..b` and the next column's `b..c` (empty after the
    /// last column), where the column's symmetric partners lie; valid after
    /// [`CellGrid::sort`].
    pub fn column_spans(&self) -> impl Iterator<Item = [usize; 3]> + '_ {
        let col = |k: usize| self.start[k.min(self.nx) * self.nz];
        (0..self.nx).map(move |k| [col(k), col(k + 1), col(k + 2).max(col(k + 1))])
    }

    /// The particles of cell (ix, iz) of both classes, as two index ranges.
    pub fn cell_ranges(&self, ix: usize, iz: usize) -> [std::ops::Range<usize>; 2] {
        let c = self.cell_index(ix, iz);
        let o = c + self.nx * self.nz;
        [
            self.start[c]..self.start[c + 1],
            self.start[o]..self.start[o + 1],
        ]
    }

    /// The (up to `N`) contiguous index ranges of one class's `N` × `N`
    /// cell block around point (x, z) (0: fluid; 1: the rest), column by
    /// column (`N` odd).
    #[inline(always)]
    fn class_ranges<const N: usize>(&self, class: usize, x: f64, z: f64) -> [(usize, usize); N] {
        let (ix, iz) = self.cell_coords(x, z);
        let reach = N / 2;
        let z_lo = iz.saturating_sub(reach);
        let z_hi = (iz + reach).min(self.nz - 1);
        let first = class * self.nx * self.nz;
        let mut out = [(0, 0); N];
        for (k, o) in out.iter_mut().enumerate() {
            let col = (ix + k).wrapping_sub(reach);
            if col < self.nx {
                let base = first + col * self.nz;
                *o = (self.start[base + z_lo], self.start[base + z_hi + 1]);
            }
        }
        out
    }

    /// The index ranges of the fluid particles in the 5 × 5 cells around
    /// point (x, z), valid after [`CellGrid::sort`].
    #[inline(always)]
    pub fn wide_block_ranges(&self, x: f64, z: f64) -> [(usize, usize); 5] {
        self.class_ranges(0, x, z)
    }

    /// The index ranges of the fluid particles in the 3 × 3 cells around
    /// point (x, z), valid after [`CellGrid::sort`].
    #[inline(always)]
    pub fn block_ranges(&self, x: f64, z: f64) -> [(usize, usize); 3] {
        self.class_ranges(0, x, z)
    }

    /// The index ranges of the non-fluid particles in the 3 × 3 cells
    /// around point (x, z).
    #[inline(always)]
    pub fn other_ranges(&self, x: f64, z: f64) -> [(usize, usize); 3] {
        self.class_ranges(1, x, z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::lcg;

    /// The lists hold every pair within each particle's radius once: a
    /// pair of fluid particles in the list of the first (flagged
    /// [`SYMMETRIC`], counted in `shared`, ahead of the rest), a fluid
    /// particle's other neighbours plainly, a wall's fluid neighbours; in
    /// index order within each part, padded with the particle itself.
    #[test]
    fn lists_hold_each_pair_once() {
        let mut rnd = lcg(987654321);
        let n = 3000;
        let (x0, z0): (Vec<f64>, Vec<f64>) = (0..n).map(|_| (rnd() * 2.0, rnd() * 0.5)).unzip();
        let kind0: Vec<Kind> = (0..n)
            .map(|k| match k % 5 {
                0 => Kind::Wall,
                1 => Kind::Outflow,
                _ => Kind::Fluid,
            })
            .collect();
        let cell = 0.05;
        let mut g = CellGrid::new([0.0, 2.0], [0.0, 0.5], cell);
        let mut order = Vec::new();
        g.sort(&x0, &z0, &kind0, &mut order);
        let x: Vec<f64> = order.iter().map(|&k| x0[k]).collect();
        let z: Vec<f64> = order.iter().map(|&k| z0[k]).collect();
        let kind: Vec<Kind> = order.iter().map(|&k| kind0[k]).collect();
        // Radii up to the cell side, varying by particle.
        let r2 = |i: usize| (cell * (0.7 + 0.3 * ((i * 7919) % 101) as f64 / 100.0)).powi(2);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let mut nb = NeighbourList::default();
        assert!(nb.build(&pool, &g, &x, &z, &kind, r2).is_none());
        let d2 = |i: usize, j: usize| (x[i] - x[j]).powi(2) + (z[i] - z[j]).powi(2);
        for i in 0..n {
            let (list, pads) = nb.padded(i);
            let (count, shared) = nb.sizes(i);
            assert!(list[count..].iter().all(|&e| e as usize == i) && pads == list.len() - count);
            let want: Vec<u32> = match kind[i] {
                Kind::Outflow => vec![],
                Kind::Fluid => {
                    let ahead = (i + 1..n)
                        .filter(|&j| kind[j] == Kind::Fluid && d2(i, j) < r2(i))
                        .map(|j| j as u32 | SYMMETRIC);
                    let others = (0..n)
                        .filter(|&j| j != i && kind[j] != Kind::Fluid && d2(i, j) < r2(i))
                        .map(|j| j as u32);
                    ahead.chain(others).collect()
                }
                _ => (0..n)
                    .filter(|&j| kind[j] == Kind::Fluid && d2(i, j) < r2(i))
                    .map(|j| j as u32)
                    .collect(),
            };
            assert_eq!(&list[..count], &want[..], "particle {i}");
            let flagged = want.iter().filter(|&&e| e & SYMMETRIC != 0).count();
            assert_eq!(shared, flagged, "particle {i}");
        }
    }

    /// A cluster of more particles than a list holds: the build reports
    /// the first particle whose list overflowed, and every list keeps its
    /// first `MAX_NEIGHBOURS − 1` entries, in order, padded as usual.
    #[test]
    fn overflowing_lists_are_reported_and_truncated_in_order() {
        let mut rnd = lcg(4242);
        // 150 fluid particles and 50 walls within a square of side 0.01,
        // then a fluid particle far away.
        let n = 201;
        let mut x: Vec<f64> = (0..n - 1).map(|_| 0.5 + 0.01 * rnd()).collect();
        let mut z: Vec<f64> = (0..n - 1).map(|_| 0.5 + 0.01 * rnd()).collect();
        x.push(0.05);
        z.push(0.05);
        let kind: Vec<Kind> = (0..n)
            .map(|k| {
                if k % 4 == 3 && k < n - 1 {
                    Kind::Wall
                } else {
                    Kind::Fluid
                }
            })
            .collect();
        let cell = 0.05;
        let mut g = CellGrid::new([0.0, 1.0], [0.0, 1.0], cell);
        let mut order = Vec::new();
        g.sort(&x, &z, &kind, &mut order);
        let [x, z]: [Vec<f64>; 2] = [&x, &z].map(|v| order.iter().map(|&k| v[k]).collect());
        let kind: Vec<Kind> = order.iter().map(|&k| kind[k]).collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let mut nb = NeighbourList::default();
        let over = nb.build(&pool, &g, &x, &z, &kind, |_| cell * cell);
        let lone = (0..n).find(|&i| x[i] < 0.1).unwrap();
        let first_clustered = (0..n).find(|&i| i != lone).unwrap();
        assert_eq!(over, Some(first_clustered));
        for i in 0..n {
            let (list, _) = nb.padded(i);
            let (count, shared) = nb.sizes(i);
            let fluid = (0..n).filter(|&j| j > i && j != lone && kind[j] == Kind::Fluid);
            let rest = (0..n).filter(|&j| j != i && kind[j] != Kind::Fluid);
            let want: Vec<u32> = match kind[i] {
                _ if i == lone => vec![],
                Kind::Fluid => fluid
                    .map(|j| j as u32 | SYMMETRIC)
                    .chain(rest.map(|j| j as u32))
                    .take(MAX_NEIGHBOURS - 1)
                    .collect(),
                _ => (0..n)
                    .filter(|&j| j != lone && kind[j] == Kind::Fluid)
                    .map(|j| j as u32)
                    .take(MAX_NEIGHBOURS - 1)
                    .collect(),
            };
            assert_eq!(&list[..count], &want[..], "particle {i}");
            assert!(list[count..].iter().all(|&e| e as usize == i));
            assert_eq!(list.len() % LIST_PAD, 0);
            let flagged = want.iter().filter(|&&e| e & SYMMETRIC != 0).count();
            assert_eq!(shared, flagged.min(MAX_NEIGHBOURS - 1), "particle {i}");
        }
    }

    #[test]
    fn matches_brute_force() {
        // Pseudo-random points (LCG, deterministic), one in three not fluid.
        let mut rnd = lcg(12345);
        let n = 2000;
        let x: Vec<f64> = (0..n).map(|_| rnd() * 2.0 - 0.5).collect();
        let z: Vec<f64> = (0..n).map(|_| rnd() * 1.0).collect();
        let kind: Vec<Kind> = (0..n)
            .map(|k| if k % 3 == 0 { Kind::Wall } else { Kind::Fluid })
            .collect();
        let radius = 0.07;
        let mut g = CellGrid::new([-0.5, 1.5], [0.0, 1.0], radius);
        let mut order = Vec::new();
        g.sort(&x, &z, &kind, &mut order);
        let xs: Vec<f64> = order.iter().map(|&k| x[k]).collect();
        let zs: Vec<f64> = order.iter().map(|&k| z[k]).collect();
        let ks: Vec<Kind> = order.iter().map(|&k| kind[k]).collect();
        let nf = g.fluid_count();
        assert!(ks[..nf].iter().all(|&k| k == Kind::Fluid));
        assert!(ks[nf..].iter().all(|&k| k != Kind::Fluid));
        for i in (0..n).step_by(7) {
            let mut found = Vec::new();
            for (a, b) in g
                .block_ranges(xs[i], zs[i])
                .into_iter()
                .chain(g.other_ranges(xs[i], zs[i]))
            {
                for j in a..b {
                    let d2 = (xs[i] - xs[j]).powi(2) + (zs[i] - zs[j]).powi(2);
                    if d2 < radius * radius {
                        found.push(order[j]);
                    }
                }
            }
            found.sort();
            let mut brute: Vec<usize> = (0..n)
                .filter(|&j| (xs[i] - x[j]).powi(2) + (zs[i] - z[j]).powi(2) < radius * radius)
                .collect();
            brute.sort();
            assert_eq!(found, brute, "particle {i}");
        }
    }
}

/// Maximum neighbours kept per particle (a uniform lattice has about 43
/// within κΔx + the 0.7 Δx skin; more than this means particles have clustered, which
/// the solver reports as a failure). A multiple of [`LIST_PAD`].
pub const MAX_NEIGHBOURS: usize = 96;

/// Lists are padded with the particle's own index to a multiple of this
/// (the pair loop's lanes), so the loop reads whole chunks.
pub const LIST_PAD: usize = 8;
const _: () = assert!(MAX_NEIGHBOURS % LIST_PAD == 0);

/// The flag of a list entry whose pair is computed once for both particles:
/// a fluid neighbour j of a fluid particle i with j > i (the entry is
/// `j | SYMMETRIC`). A fluid particle's list holds such entries and every
/// non-fluid neighbour (plain indices); its fluid neighbours j < i are not
/// in it (i is in theirs). A wall's or inflow-buffer particle's list holds
/// its fluid neighbours as plain indices; an outflow particle's is empty.
pub const SYMMETRIC: u32 = 1 << 31;

/// The particle index of a list entry (its [`SYMMETRIC`] flag removed).
#[inline(always)]
pub fn entry_index(e: u32) -> usize {
    (e & !SYMMETRIC) as usize
}

/// Per-particle neighbour lists, built from the cell grid, each with its own
/// radius (at most `support + skin`), and reused by all RK stages and by the
/// steps after while they cover them.
///
/// The particles are built in chunks of [`BUILD_CHUNK`]; each chunk owns a
/// region of `BUILD_CHUNK · MAX_NEIGHBOURS` entries and packs its lists one
/// after the other from the region's start, so the pair loop streams them
/// (measured: with a fixed stride of `MAX_NEIGHBOURS` per particle, a sixth
/// of the pair loop's time went to waiting for the list's cache lines).
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    /// `idx[start[i] .. start[i] + count[i]]` are the list entries of i
    /// (never i itself), flagged as [`SYMMETRIC`] says, followed by copies
    /// of i up to a multiple of [`LIST_PAD`].
    pub idx: Vec<u32>,
    /// Where each particle's list starts in `idx`.
    pub start: Vec<usize>,
    /// Neighbour count of each particle.
    pub count: Vec<u32>,
    /// How many of each list's entries, at its start, are [`SYMMETRIC`].
    pub shared: Vec<u32>,
}

/// One build chunk's part of a [`NeighbourList`]: its region of `idx` and
/// its particles' starts, counts and shared counts.
struct ChunkLists<'a> {
    idx: &'a mut [u32],
    start: &'a mut [usize],
    count: &'a mut [u32],
    shared: &'a mut [u32],
}

/// The lists of the particles `first..first + lists.count.len()` (see
/// [`NeighbourList::build`]), packed one after the other into the chunk's
/// region. Returns the first particle whose list overflowed, if any.
/// Compiled per CPU feature level, like the pair loop: the candidate tests
/// are the same IEEE operations on every level (no fused multiply-add), so
/// every level lists the same entries.
#[multiversion(targets(
    "x86_64+avx512f+avx512dq+avx512vl+avx512bw+avx2+avx",
    "x86_64+avx2+avx",
    "x86_64+avx"
))]
fn build_chunk(
    grid: &CellGrid,
    [x, z]: [&[f64]; 2],
    kind: &[Kind],
    radius2: &(dyn Fn(usize) -> f64 + Sync),
    first: usize,
    lists: ChunkLists,
) -> Option<usize> {
    let ChunkLists {
        idx,
        start,
        count,
        shared,
    } = lists;
    let base = first / BUILD_CHUNK * BUILD_CHUNK * MAX_NEIGHBOURS;
    let mut over = None;
    let mut list = [0u32; LIST_BUF];
    let mut at = 0;
    for (k, ((count, start), sh)) in count
        .iter_mut()
        .zip(start.iter_mut())
        .zip(shared.iter_mut())
        .enumerate()
    {
        let i = first + k;
        let (xi, zi) = (x[i], z[i]);
        let (m, ms) = list_of(
            grid,
            [x, z],
            kind[i],
            i,
            [[xi, zi]; 2],
            radius2(i),
            &mut list,
        );
        *sh = ms.min(MAX_NEIGHBOURS - 1) as u32;
        if m >= MAX_NEIGHBOURS {
            over = over.or(Some(i));
        }
        let m = m.min(MAX_NEIGHBOURS - 1);
        *count = m as u32;
        *start = base + at;
        let padded = m.div_ceil(LIST_PAD) * LIST_PAD;
        list[m..padded].iter_mut().for_each(|e| *e = i as u32);
        idx[at..at + padded].copy_from_slice(&list[..padded]);
        at += padded;
    }
    over
}

/// Particle i's list into `list`: the candidates of the 3 × 3 cells around
/// `cell_at` (the point whose cell i was sorted into) within `r2max` of
/// `at`, by `kind` (i's kind at the sort). Returns the entries found (more
/// than `MAX_NEIGHBOURS − 1` on an overflow) and how many of them, at the
/// start, are [`SYMMETRIC`].
#[inline(always)]
fn list_of(
    grid: &CellGrid,
    [x, z]: [&[f64]; 2],
    kind: Kind,
    i: usize,
    [cell_at, at]: [[f64; 2]; 2],
    r2max: f64,
    list: &mut [u32; LIST_BUF],
) -> (usize, usize) {
    let scan = |list: &mut [u32; LIST_BUF], m, ranges, flag| {
        scan_ranges(list, m, ranges, flag, [x, z], at, r2max)
    };
    let [cx, cz] = cell_at;
    match kind {
        Kind::Fluid => {
            // The fluid ahead of i: the rest of its column's block, the
            // column to the right; then the others.
            let [_, mut same, above] = grid.block_ranges(cx, cz);
            same.0 = i + 1;
            let m = scan(list, 0, [same, above, (0, 0)], SYMMETRIC);
            (scan(list, m, grid.other_ranges(cx, cz), 0), m)
        }
        Kind::Outflow => (0, 0),
        _ => (scan(list, 0, grid.block_ranges(cx, cz), 0), 0),
    }
}

/// The candidates [`scan_ranges`] tests at a time.
const SCAN_LANES: usize = 8;

/// The length of [`build_chunk`]'s list buffer: [`MAX_NEIGHBOURS`] and
/// room for [`scan_ranges`] to write a whole chunk of candidates from the
/// last slot on.
const LIST_BUF: usize = MAX_NEIGHBOURS + SCAN_LANES;

/// For each mask of [`SCAN_LANES`] bits, the positions of its set bits in
/// increasing order (then zeros): the lanes [`scan_ranges`] keeps.
const LEFT_PACK: [[u8; SCAN_LANES]; 1 << SCAN_LANES] = {
    let mut t = [[0u8; SCAN_LANES]; 1 << SCAN_LANES];
    let mut mask = 0;
    while mask < 1 << SCAN_LANES {
        let (mut l, mut k) = (0, 0);
        while l < SCAN_LANES {
            if mask & (1 << l) != 0 {
                t[mask][k] = l as u8;
                k += 1;
            }
            l += 1;
        }
        mask += 1;
    }
    t
};

/// Appends to `list` from position `m` the candidates j of `ranges` with
/// |x_i − x_j|² < `r2max` (as `j | flag`), in index order; returns the new
/// position. At most `MAX_NEIGHBOURS − 1` are kept (the last slot is
/// scratch); the position counts on, so the caller sees an overflow.
///
/// Eight candidates at a time, with no branch on their tests: the tests
/// make a bit mask, and [`LEFT_PACK`] gives the lanes to keep, which are
/// written as a whole chunk (the slots beyond the kept ones are written
/// over later). A range's last, partial chunk is tested against copies
/// of its last candidate, masked off.
#[inline(always)]
fn scan_ranges(
    list: &mut [u32; LIST_BUF],
    mut m: usize,
    ranges: [(usize, usize); 3],
    flag: u32,
    [x, z]: [&[f64]; 2],
    [xi, zi]: [f64; 2],
    r2max: f64,
) -> usize {
    const W: usize = SCAN_LANES;
    let near = |xj: f64, zj: f64| {
        let (ddx, ddz) = (xi - xj, zi - zj);
        ddx * ddx + ddz * ddz < r2max
    };
    let keep = |list: &mut [u32; LIST_BUF], m: &mut usize, mask: u32, j0: usize| {
        let lanes = &LEFT_PACK[mask as usize];
        let at = (*m).min(MAX_NEIGHBOURS - 1);
        let dst = &mut list[at..at + W];
        for l in 0..W {
            dst[l] = (j0 as u32 + lanes[l] as u32) | flag;
        }
        *m += mask.count_ones() as usize;
    };
    for (a, b) in ranges {
        // The range's positions as slices: no bounds check per candidate.
        let (xs, zs) = (&x[a..b], &z[a..b]);
        let (xc, zc) = (xs.chunks_exact(W), zs.chunks_exact(W));
        let (xt, zt) = (xc.remainder(), zc.remainder());
        let mut j0 = a;
        for (xk, zk) in xc.zip(zc) {
            let mut mask = 0u32;
            for l in 0..W {
                mask |= (near(xk[l], zk[l]) as u32) << l;
            }
            keep(list, &mut m, mask, j0);
            j0 += W;
        }
        if let (Some(&xl), Some(&zl)) = (xt.last(), zt.last()) {
            let n = xt.len();
            let mut mask = 0u32;
            for l in 0..W {
                let (xj, zj) = if l < n { (xt[l], zt[l]) } else { (xl, zl) };
                mask |= ((near(xj, zj) & (l < n)) as u32) << l;
            }
            keep(list, &mut m, mask, j0);
        }
    }
    m
}

/// Particles per chunk of the list build (a region of `idx` each).
pub const BUILD_CHUNK: usize = 256;

impl NeighbourList {
    /// Rebuilds the lists over a grid already sorted to the order of `x`,
    /// `z` and `kind`, as [`SYMMETRIC`] says which: particle i's list holds
    /// the j with |x_ij|² < `radius2(i)` (which must not exceed the squared
    /// cell side). Since the grid is sorted column by column, a fluid
    /// particle's symmetric partners are in its own cell column or the next
    /// one to the right. Returns
    /// the index of a particle whose list overflowed, if any (its list is
    /// truncated).
    pub fn build<F: Fn(usize) -> f64 + Sync>(
        &mut self,
        pool: &rayon::ThreadPool,
        grid: &CellGrid,
        x: &[f64],
        z: &[f64],
        kind: &[Kind],
        radius2: F,
    ) -> Option<usize> {
        use rayon::prelude::*;
        const CH: usize = BUILD_CHUNK;
        let n = x.len();
        // (This also drops the lists `rebuild_some` appended.)
        self.idx.resize(n.div_ceil(CH) * CH * MAX_NEIGHBOURS, 0);
        self.start.resize(n, 0);
        self.count.resize(n, 0);
        self.shared.resize(n, 0);
        let radius2 = &radius2;
        let overflow = pool.install(|| {
            self.idx
                .par_chunks_mut(CH * MAX_NEIGHBOURS)
                .zip(self.start.par_chunks_mut(CH))
                .zip(self.count.par_chunks_mut(CH))
                .zip(self.shared.par_chunks_mut(CH))
                .enumerate()
                .map(|(c, (((idx, start), cnt), shared))| {
                    let lists = ChunkLists {
                        idx,
                        start,
                        count: cnt,
                        shared,
                    };
                    build_chunk(grid, [x, z], kind, radius2, c * CH, lists)
                })
                .reduce(|| None, |a, b| a.or(b))
        });
        overflow
    }

    /// Builds new lists for the particles `ids` (in increasing order) and
    /// appends them after the others in `idx`: particle i's list from the
    /// 3 × 3 cells around the cell it was sorted into (at `sorted`), of the
    /// kind it had there (`kind`), holding the j with |x_ij|² < `radius2[k]`
    /// at the positions `now`. The lists of every other particle stay as
    /// they are. Returns the first particle whose list overflowed, if any
    /// (its list is truncated).
    pub fn rebuild_some(
        &mut self,
        grid: &CellGrid,
        now: [&[f64]; 2],
        sorted: [&[f64]; 2],
        kind: &[Kind],
        ids: &[usize],
        radius2: &[f64],
    ) -> Option<usize> {
        let mut list = [0u32; LIST_BUF];
        let mut over = None;
        for (&i, &r2) in ids.iter().zip(radius2) {
            let points = [[sorted[0][i], sorted[1][i]], [now[0][i], now[1][i]]];
            let (m, ms) = list_of(grid, now, kind[i], i, points, r2, &mut list);
            if m >= MAX_NEIGHBOURS {
                over = over.or(Some(i));
            }
            let m = m.min(MAX_NEIGHBOURS - 1);
            let padded = m.div_ceil(LIST_PAD) * LIST_PAD;
            list[m..padded].iter_mut().for_each(|e| *e = i as u32);
            self.start[i] = self.idx.len();
            self.count[i] = m as u32;
            self.shared[i] = ms.min(MAX_NEIGHBOURS - 1) as u32;
            self.idx.extend_from_slice(&list[..padded]);
        }
        over
    }

    /// Where the lists [`NeighbourList::rebuild_some`] appends begin in
    /// `idx`: after the regions of the last [`NeighbourList::build`].
    fn built_len(&self) -> usize {
        self.start.len().div_ceil(BUILD_CHUNK) * BUILD_CHUNK * MAX_NEIGHBOURS
    }

    /// The entries beyond the lists of the last [`NeighbourList::build`]:
    /// those [`NeighbourList::rebuild_some`] appended since.
    pub fn appended(&self) -> usize {
        self.idx.len() - self.built_len()
    }

    /// The appended entries, and for each particle whose list lies among
    /// them, `[i, its start among them, count, shared]` (for a saved
    /// state: [`NeighbourList::restore_appended`] puts them back).
    pub fn appended_lists(&self) -> (&[u32], Vec<[usize; 4]>) {
        let base = self.built_len();
        let lists = (0..self.start.len())
            .filter(|&i| self.start[i] >= base)
            .map(|i| {
                let (c, sh) = self.sizes(i);
                [i, self.start[i] - base, c, sh]
            })
            .collect();
        (&self.idx[base..], lists)
    }

    /// Puts back what [`NeighbourList::appended_lists`] gave, after a
    /// [`NeighbourList::build`] of the same particles. Fails (and changes
    /// nothing) if an entry or a list lies out of bounds.
    pub fn restore_appended(
        &mut self,
        entries: &[u32],
        lists: &[[usize; 4]],
    ) -> Result<(), String> {
        let n = self.start.len();
        if entries.iter().any(|&e| entry_index(e) >= n) {
            return Err("a neighbour entry beyond the particles".into());
        }
        for &[i, at, c, sh] in lists {
            let padded = c.div_ceil(LIST_PAD) * LIST_PAD;
            if i >= n || c >= MAX_NEIGHBOURS || sh > c || at + padded > entries.len() {
                return Err(format!("a renewed list out of bounds (particle {i})"));
            }
        }
        let base = self.built_len();
        self.idx.truncate(base);
        self.idx.extend_from_slice(entries);
        for &[i, at, c, sh] in lists {
            self.start[i] = base + at;
            self.count[i] = c as u32;
            self.shared[i] = sh as u32;
        }
        Ok(())
    }

    /// The list entries of particle i (see [`SYMMETRIC`]).
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        let s = self.start[i];
        &self.idx[s..s + self.count[i] as usize]
    }

    /// The number of entries of particle i's list, and how many of them,
    /// at its start, are [`SYMMETRIC`].
    #[inline(always)]
    pub fn sizes(&self, i: usize) -> (usize, usize) {
        (self.count[i] as usize, self.shared[i] as usize)
    }

    /// The list entries of particle i padded with i to a multiple of
    /// [`LIST_PAD`], and the number of padding entries.
    #[inline(always)]
    pub fn padded(&self, i: usize) -> (&[u32], usize) {
        let s = self.start[i];
        let m = self.count[i] as usize;
        let padded = m.div_ceil(LIST_PAD) * LIST_PAD;
        (&self.idx[s..s + padded], padded - m)
    }
}
