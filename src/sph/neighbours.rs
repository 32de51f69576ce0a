//! Cell-list neighbour search over particles sorted by cell.
//!
//! Cells are square, of side `support + skin`. After [`CellGrid::sort`] the
//! particles of each cell are contiguous and cells are numbered row by row,
//! so the 3 × 3 block around a particle is three contiguous index ranges.
//! The grid is rebuilt once per time step; the skin covers the motion within
//! the step, so all four Runge–Kutta stages reuse it.

/// A uniform cell grid over a box.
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
    /// `start[c]..start[c+1]` are the particles of cell c (after sorting).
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
            start: vec![0; nx * nz + 1],
            counts: vec![0; nx * nz],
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

    /// Whether a point is inside the grid box.
    #[inline]
    pub fn contains(&self, x: f64, z: f64) -> bool {
        x >= self.origin[0]
            && z >= self.origin[1]
            && x <= self.origin[0] + self.nx as f64 * self.cell
            && z <= self.origin[1] + self.nz as f64 * self.cell
    }

    /// Computes the cell-sorted order of the points (a stable counting sort:
    /// within a cell the previous order is kept, so the result is deterministic)
    /// and fills `start`. Returns the permutation in `order`.
    pub fn sort(&mut self, x: &[f64], z: &[f64], order: &mut Vec<usize>) {
        let n = x.len();
        let mut cell_of = std::mem::take(&mut self.cell_of);
        cell_of.clear();
        cell_of.extend((0..n).map(|i| {
            let (ix, iz) = self.cell_coords(x[i], z[i]);
            iz * self.nx + ix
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

    /// The (up to three) contiguous index ranges of the 3 × 3 cell block
    /// around point (x, z), valid after [`CellGrid::sort`] has been applied.
    #[inline(always)]
    pub fn block_ranges(&self, x: f64, z: f64) -> [(usize, usize); 3] {
        let (ix, iz) = self.cell_coords(x, z);
        let x_lo = ix.saturating_sub(1);
        let x_hi = (ix + 1).min(self.nx - 1);
        let mut out = [(0, 0); 3];
        for (k, dz) in [-1i64, 0, 1].iter().enumerate() {
            let row = iz as i64 + dz;
            if row >= 0 && (row as usize) < self.nz {
                let base = row as usize * self.nx;
                out[k] = (self.start[base + x_lo], self.start[base + x_hi + 1]);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_brute_force() {
        // Pseudo-random points (LCG, deterministic).
        let mut s: u64 = 12345;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 2000;
        let x: Vec<f64> = (0..n).map(|_| rnd() * 2.0 - 0.5).collect();
        let z: Vec<f64> = (0..n).map(|_| rnd() * 1.0).collect();
        let radius = 0.07;
        let mut g = CellGrid::new([-0.5, 1.5], [0.0, 1.0], radius);
        let mut order = Vec::new();
        g.sort(&x, &z, &mut order);
        let xs: Vec<f64> = order.iter().map(|&k| x[k]).collect();
        let zs: Vec<f64> = order.iter().map(|&k| z[k]).collect();
        for i in (0..n).step_by(7) {
            let mut found = Vec::new();
            for (a, b) in g.block_ranges(xs[i], zs[i]) {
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

/// Maximum neighbours kept per particle (a uniform lattice has about 36
/// within κΔx + the 0.3 Δx skin; more than this means particles have clustered, which
/// the solver reports as a failure).
pub const MAX_NEIGHBOURS: usize = 96;

/// Per-particle neighbour lists with a fixed stride, built once per step from
/// the cell grid, each with its own radius (at most `support + skin`), and
/// reused by all RK stages.
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    /// `idx[i * MAX_NEIGHBOURS .. + count[i]]` are the neighbours of i (excluding i),
    /// in increasing index order.
    pub idx: Vec<u32>,
    /// Neighbour count of each particle.
    pub count: Vec<u32>,
}

impl NeighbourList {
    /// Rebuilds the lists over a grid already sorted to the order of `x`,
    /// `z`: particle i's list holds every j ≠ i with |x_ij|² < `radius2(i)`
    /// (which must not exceed the squared cell side). Returns the index of a
    /// particle whose list overflowed, if any (its list is truncated).
    pub fn build<F: Fn(usize) -> f64 + Sync>(
        &mut self,
        pool: &rayon::ThreadPool,
        grid: &CellGrid,
        x: &[f64],
        z: &[f64],
        radius2: F,
    ) -> Option<usize> {
        use rayon::prelude::*;
        const CH: usize = 256;
        let n = x.len();
        self.idx.resize(n * MAX_NEIGHBOURS, 0);
        self.count.resize(n, 0);
        let overflow = pool.install(|| {
            self.idx
                .par_chunks_mut(CH * MAX_NEIGHBOURS)
                .zip(self.count.par_chunks_mut(CH))
                .enumerate()
                .map(|(c, (idx, cnt))| {
                    let mut over = None;
                    for (k, count) in cnt.iter_mut().enumerate() {
                        let i = c * CH + k;
                        let r2max = radius2(i);
                        let list = &mut idx[k * MAX_NEIGHBOURS..(k + 1) * MAX_NEIGHBOURS];
                        // Branch-free compaction: every candidate is written,
                        // the write position only advances for a neighbour;
                        // the last slot is scratch, so at most
                        // MAX_NEIGHBOURS − 1 neighbours are kept.
                        let (xi, zi) = (x[i], z[i]);
                        let mut m = 0;
                        for (a, b) in grid.block_ranges(xi, zi) {
                            for j in a..b {
                                let (ddx, ddz) = (xi - x[j], zi - z[j]);
                                let hit = (ddx * ddx + ddz * ddz < r2max) & (j != i);
                                list[m.min(MAX_NEIGHBOURS - 1)] = j as u32;
                                m += hit as usize;
                            }
                        }
                        if m >= MAX_NEIGHBOURS {
                            over = over.or(Some(i));
                            m = MAX_NEIGHBOURS - 1;
                        }
                        *count = m as u32;
                    }
                    over
                })
                .reduce(|| None, |a, b| a.or(b))
        });
        overflow
    }

    /// The neighbours of particle i.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        let s = i * MAX_NEIGHBOURS;
        &self.idx[s..s + self.count[i] as usize]
    }
}
