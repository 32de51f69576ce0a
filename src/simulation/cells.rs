//! Per-cell reductions over the sorted grid and their unions over the 3 × 3
//! cells around each cell: the largest speed around a particle (the lists'
//! reach, [`Simulation::sort`]) and the boxes of the displacements around it
//! (whether the lists still hold, [`Simulation::lists_cover`]).
//!
//! Cells are numbered column by column, as [`CellGrid::cell_index`] does.
//! Both reductions are maxima, so their order (and the thread count) does
//! not change a bit.
//!
//! [`Simulation::sort`]: super::Simulation
//! [`Simulation::lists_cover`]: super::Simulation

use crate::sph::neighbours::CellGrid;
use rayon::prelude::*;

/// The fewest cells a parallel job of these passes takes: a smaller grid
/// (case D at H/Δx 20 has 480 cells) is one job, spared the hand-over
/// to the other threads, which costs more than its few microseconds.
const MIN_CELLS_PER_JOB: usize = 1024;

/// Whole columns of `nz` cells per job, at least [`MIN_CELLS_PER_JOB`] cells.
fn columns_per_job(nz: usize) -> usize {
    MIN_CELLS_PER_JOB.div_ceil(nz.max(1))
}

/// One value per cell of `grid` into `out`: `add` folded from `empty` over
/// the cell's particles of both classes; whole cell columns per task.
pub(super) fn reduce<T, F>(
    pool: &rayon::ThreadPool,
    grid: &CellGrid,
    out: &mut Vec<T>,
    empty: T,
    add: F,
) where
    T: Copy + Send + Sync,
    F: Fn(T, usize) -> T + Sync,
{
    out.clear();
    out.resize(grid.nx * grid.nz, empty);
    pool.install(|| {
        out.par_chunks_mut(grid.nz)
            .enumerate()
            .with_min_len(columns_per_job(grid.nz))
            .for_each(|(ix, column)| {
                for (iz, v) in column.iter_mut().enumerate() {
                    *v = grid
                        .cell_ranges(ix, iz)
                        .into_iter()
                        .flatten()
                        .fold(empty, &add);
                }
            })
    });
}

/// Replaces each value of a column-major `nx × nz` cell array by the union
/// of the values of the 3 × 3 cells around it (`union` folded from
/// `empty`): along each column into `tmp`, then across the columns; both
/// passes whole columns per task.
pub(super) fn union_3x3<T, F>(
    pool: &rayon::ThreadPool,
    v: &mut [T],
    [nx, nz]: [usize; 2],
    tmp: &mut Vec<T>,
    empty: T,
    union: F,
) where
    T: Copy + Send + Sync,
    F: Fn(T, &T) -> T + Sync,
{
    sized(tmp, nx * nz, empty);
    pool.install(|| {
        along_columns(v, &mut tmp[..], nz, empty, &union);
        across_columns(&tmp[..], v, [nx, nz], empty, &union);
    });
}

/// `out[c]` ← the union of `v` over cell c and its neighbours in its
/// column.
fn along_columns<T, F>(v: &[T], out: &mut [T], nz: usize, empty: T, union: &F)
where
    T: Copy + Send + Sync,
    F: Fn(T, &T) -> T + Sync,
{
    out.par_chunks_mut(nz)
        .zip(v.par_chunks(nz))
        .with_min_len(columns_per_job(nz))
        .for_each(|(out, col)| {
            for (iz, o) in out.iter_mut().enumerate() {
                let span = iz.saturating_sub(1)..(iz + 2).min(nz);
                *o = col[span].iter().fold(empty, union);
            }
        });
}

/// `out[c]` ← the union of `v` over cell c and its neighbours in its row,
/// folded column by column.
fn across_columns<T, F>(v: &[T], out: &mut [T], [nx, nz]: [usize; 2], empty: T, union: &F)
where
    T: Copy + Send + Sync,
    F: Fn(T, &T) -> T + Sync,
{
    out.par_chunks_mut(nz)
        .enumerate()
        .with_min_len(columns_per_job(nz))
        .for_each(|(ix, out)| {
            out.fill(empty);
            for col in v[ix.saturating_sub(1) * nz..(ix + 2).min(nx) * nz].chunks_exact(nz) {
                for (o, c) in out.iter_mut().zip(col) {
                    *o = union(*o, c);
                }
            }
        });
}

/// Makes `v` hold `len` values, not necessarily `fill` (they are to be
/// overwritten).
fn sized<T: Copy>(v: &mut Vec<T>, len: usize, fill: T) {
    if v.len() != len {
        v.clear();
        v.resize(len, fill);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unions equal the maximum over the 3 × 3 cells around, taken
    /// cell by cell, on grids of one job and of several (1 and 2 threads),
    /// down to a single row or column.
    #[test]
    fn the_3x3_union_is_the_maximum_over_the_cells_around() {
        let mut rnd = crate::test_util::lcg(7);
        for (nx, nz) in [(1, 1), (1, 9), (9, 1), (5, 4), (150, 47), (3, 700)] {
            let v: Vec<f64> = (0..nx * nz).map(|_| rnd()).collect();
            let brute: Vec<f64> = (0..nx * nz)
                .map(|c| {
                    let (ix, iz) = ((c / nz) as i64, (c % nz) as i64);
                    let mut m = f64::NEG_INFINITY;
                    for jx in ix - 1..=ix + 1 {
                        for jz in iz - 1..=iz + 1 {
                            if (0..nx as i64).contains(&jx) && (0..nz as i64).contains(&jz) {
                                m = m.max(v[jx as usize * nz + jz as usize]);
                            }
                        }
                    }
                    m
                })
                .collect();
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let (mut u, mut tmp) = (v.clone(), Vec::new());
                let max = |a: f64, b: &f64| a.max(*b);
                union_3x3(&pool, &mut u, [nx, nz], &mut tmp, f64::NEG_INFINITY, max);
                assert_eq!(u, brute, "{nx} x {nz}, {threads} threads");
            }
        }
    }
}
