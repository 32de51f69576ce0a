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
/// is one job, spared the hand-over to the other threads, which costs
/// more than its few microseconds. At 1024 (until 2026-12-24) the list
/// check of case D at H/Δx 40 ran as fast on 2 threads as on 1 (16.7
/// against 17.9 ms over 200 steps, temporary clocks); at 256, 12.1 ms,
/// and 2 threads against 1024, alternated: case D at H/Δx 20, 40, 80
/// 1.05, 1.04, 1.13, the tank 1.02 (1 thread 1.00–1.01).
const MIN_CELLS_PER_JOB: usize = 256;

/// Whole columns of `nz` cells per job, at least [`MIN_CELLS_PER_JOB`] cells.
pub(super) fn columns_per_job(nz: usize) -> usize {
    MIN_CELLS_PER_JOB.div_ceil(nz.max(1))
}

/// The rows `lo..hi` of one cell column that hold values (none when
/// `lo >= hi`); the passes below skip the rest of the column.
pub(super) type Span = [usize; 2];

/// `span` grown by one row at each end, within `0..nz` (an empty span
/// stays empty).
#[inline]
fn dilate([lo, hi]: Span, nz: usize) -> Span {
    if lo >= hi {
        [0, 0]
    } else {
        [lo.saturating_sub(1), (hi + 1).min(nz)]
    }
}

/// The smallest span holding both.
#[inline]
fn hull(a: Span, b: Span) -> Span {
    if a[0] >= a[1] {
        b
    } else if b[0] >= b[1] {
        a
    } else {
        [a[0].min(b[0]), a[1].max(b[1])]
    }
}

/// One value per cell of `grid` into `out`: `add` folded from `empty` over
/// the cell's particles of both classes; whole cell columns per task. Each
/// column's `spans` entry gets the rows from its first cell with particles
/// to its last; only the cells within are written (those beyond hold
/// anything, and their value would be `empty`).
pub(super) fn reduce<T, F>(
    pool: &rayon::ThreadPool,
    grid: &CellGrid,
    out: &mut Vec<T>,
    spans: &mut Vec<Span>,
    empty: T,
    add: F,
) where
    T: Copy + Send + Sync,
    F: Fn(T, usize) -> T + Sync,
{
    sized(out, grid.nx * grid.nz, empty);
    spans.clear();
    spans.resize(grid.nx, [0, 0]);
    pool.install(|| {
        out.par_chunks_mut(grid.nz)
            .zip(spans.par_iter_mut())
            .enumerate()
            .with_min_len(columns_per_job(grid.nz))
            .for_each(|(ix, (column, span))| {
                let wet = |iz: &usize| grid.cell_ranges(ix, *iz).iter().any(|r| !r.is_empty());
                let Some(lo) = (0..grid.nz).find(wet) else {
                    return;
                };
                let hi = (lo..grid.nz).rfind(wet).map_or(lo, |iz| iz + 1);
                *span = [lo, hi];
                for (iz, v) in column.iter_mut().enumerate().take(hi).skip(lo) {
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
///
/// Only the rows of each column's span are read; the values beyond are
/// taken as `empty`, whatever they hold. The spans are then replaced by
/// those of the unions (each grown by a row and a column on every side),
/// and only the rows within them are written: beyond, the unions are
/// `empty`, and the array holds what it held. So a sparse grid (the air
/// above a dam break, the dry flume) costs only its wet cells and their
/// rims.
pub(super) fn union_3x3<T, F>(
    pool: &rayon::ThreadPool,
    v: &mut [T],
    spans: &mut Vec<Span>,
    [nx, nz]: [usize; 2],
    tmp: &mut Vec<T>,
    empty: T,
    union: F,
) where
    T: Copy + Send + Sync,
    F: Fn(T, &T) -> T + Sync,
{
    along_columns(pool, v, tmp, spans, [nx, nz], empty, &union);
    across_columns(pool, tmp, v, spans, [nx, nz], empty, &union);
}

/// The rows each column's union across its neighbours covers: the hull of
/// their spans, each grown by a row.
fn spans_around(spans: &[Span], [nx, nz]: [usize; 2]) -> Vec<Span> {
    (0..nx)
        .map(|ix| {
            (ix.saturating_sub(1)..(ix + 2).min(nx))
                .map(|j| dilate(spans[j], nz))
                .fold([0, 0], hull)
        })
        .collect()
}

/// `out[c]` ← the union of `v` over cell c and its neighbours in its
/// column, over the rows of the column's span (the rows within one of it
/// written; `out` sized to the grid).
fn along_columns<T, F>(
    pool: &rayon::ThreadPool,
    v: &[T],
    out: &mut Vec<T>,
    spans: &[Span],
    [nx, nz]: [usize; 2],
    empty: T,
    union: &F,
) where
    T: Copy + Send + Sync,
    F: Fn(T, &T) -> T + Sync,
{
    sized(out, nx * nz, empty);
    pool.install(|| {
        out.par_chunks_mut(nz)
            .zip(v.par_chunks(nz))
            .zip(spans.par_iter())
            .with_min_len(columns_per_job(nz))
            .for_each(|((out, col), &[lo, hi])| {
                let [a, b] = dilate([lo, hi], nz);
                for (iz, o) in out.iter_mut().enumerate().take(b).skip(a) {
                    let span = iz.saturating_sub(1).max(lo)..(iz + 2).min(hi);
                    *o = col[span].iter().fold(empty, union);
                }
            })
    });
}

/// `out[c]` ← the union of `v` over cell c and its neighbours in its row,
/// folded column by column, where [`along_columns`] wrote `v` (the spans
/// grown by a row); then `spans` ← the rows of each output column.
fn across_columns<T, F>(
    pool: &rayon::ThreadPool,
    v: &[T],
    out: &mut [T],
    spans: &mut Vec<Span>,
    [nx, nz]: [usize; 2],
    empty: T,
    union: &F,
) where
    T: Copy + Send + Sync,
    F: Fn(T, &T) -> T + Sync,
{
    let around = spans_around(spans, [nx, nz]);
    let spans_in = &spans[..];
    pool.install(|| {
        out.par_chunks_mut(nz)
            .enumerate()
            .with_min_len(columns_per_job(nz))
            .for_each(|(ix, out)| {
                let [a, b] = around[ix];
                out[a..b].fill(empty);
                for j in ix.saturating_sub(1)..(ix + 2).min(nx) {
                    let [c, d] = dilate(spans_in[j], nz);
                    let col = &v[j * nz + c..j * nz + d];
                    for (o, x) in out[c..d].iter_mut().zip(col) {
                        *o = union(*o, x);
                    }
                }
            })
    });
    *spans = around;
}

/// Makes `v` hold `len` values, not necessarily `fill` (they are to be
/// overwritten).
fn sized<T: Copy>(v: &mut Vec<T>, len: usize, fill: T) {
    if v.len() != len {
        v.clear();
        v.resize(len, fill);
    }
}

/// For tests: a random span for each of `nx` columns of `nz` rows, a
/// quarter of them empty (a dry column).
#[cfg(test)]
pub(super) fn random_spans(rnd: &mut impl FnMut() -> f64, nx: usize, nz: usize) -> Vec<Span> {
    (0..nx)
        .map(|_| {
            let (a, b) = ((rnd() * nz as f64) as usize, (rnd() * nz as f64) as usize);
            if rnd() < 0.25 {
                [0, 0]
            } else {
                [a.min(b), a.max(b) + 1]
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 3 × 3 maxima of `v` (column-major `nx × nz`), cell by cell.
    fn brute_3x3(v: &[f64], [nx, nz]: [usize; 2]) -> Vec<f64> {
        (0..nx * nz)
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
            .collect()
    }

    /// The unions equal the maximum over the 3 × 3 cells around, taken
    /// cell by cell, on grids of one job and of several (1 and 2 threads),
    /// down to a single row or column; then, on sparse grids (random spans,
    /// some empty, garbage beyond them), twice in a row: inside the new spans the values are the brute-force
    /// ones, and beyond them the brute-force values are empty.
    #[test]
    fn the_3x3_union_is_the_maximum_over_the_cells_around() {
        let mut rnd = crate::test_util::lcg(7);
        let max = |a: f64, b: &f64| a.max(*b);
        let e = f64::NEG_INFINITY;
        for (nx, nz) in [(1, 1), (1, 9), (9, 1), (5, 4), (150, 47), (3, 700)] {
            let v: Vec<f64> = (0..nx * nz).map(|_| rnd()).collect();
            let brute = brute_3x3(&v, [nx, nz]);
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let (mut u, mut tmp) = (v.clone(), Vec::new());
                let mut spans = vec![[0, nz]; nx];
                union_3x3(&pool, &mut u, &mut spans, [nx, nz], &mut tmp, e, max);
                assert_eq!(u, brute, "{nx} x {nz}, {threads} threads");
                assert!(spans.iter().all(|&s| s == [0, nz]));
                // Sparse: each column wet over a random span, or dry.
                let mut spans = random_spans(&mut rnd, nx, nz);
                let truth: Vec<f64> = (0..nx * nz)
                    .map(|c| {
                        let [lo, hi] = spans[c / nz];
                        if (lo..hi).contains(&(c % nz)) {
                            v[c]
                        } else {
                            e
                        }
                    })
                    .collect();
                // Beyond the spans: values the unions must not see.
                let mut u: Vec<f64> = (0..nx * nz)
                    .map(|c| if truth[c] == e { 1e9 } else { v[c] })
                    .collect();
                let mut tmp = vec![2e9; nx * nz];
                let mut want = truth;
                for round in 0..2 {
                    want = brute_3x3(&want, [nx, nz]);
                    union_3x3(&pool, &mut u, &mut spans, [nx, nz], &mut tmp, e, max);
                    for c in 0..nx * nz {
                        let [lo, hi] = spans[c / nz];
                        if (lo..hi).contains(&(c % nz)) {
                            assert_eq!(u[c], want[c], "{nx} x {nz}, round {round}, cell {c}");
                        } else {
                            assert_eq!(want[c], e, "{nx} x {nz}, round {round}, cell {c}");
                        }
                    }
                }
            }
        }
    }
}
