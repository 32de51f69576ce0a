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

/// One value per cell of `grid` into `out`: `add` folded from `empty` over
/// the cell's particles of both classes; one task per cell column.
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
/// `empty`): along each column into `tmp`, then across the columns.
pub(super) fn union_3x3<T, F>(
    v: &mut [T],
    nx: usize,
    nz: usize,
    tmp: &mut Vec<T>,
    empty: T,
    union: F,
) where
    T: Copy,
    F: Fn(T, &T) -> T,
{
    tmp.clear();
    tmp.extend((0..nx * nz).map(|c| {
        let (ix, iz) = (c / nz, c % nz);
        v[ix * nz + iz.saturating_sub(1)..ix * nz + (iz + 2).min(nz)]
            .iter()
            .fold(empty, &union)
    }));
    for (c, out) in v.iter_mut().enumerate() {
        let (ix, iz) = (c / nz, c % nz);
        *out = (ix.saturating_sub(1)..(ix + 2).min(nx))
            .map(|k| &tmp[k * nz + iz])
            .fold(empty, &union);
    }
}
