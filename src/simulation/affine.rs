//! The passes' execution policy: the items of a pass (chunks of particles,
//! or the pair pass's cell columns) spread over the pool's threads so that
//! each thread keeps the same part of the particles from pass to pass.
//!
//! A step runs a dozen short parallel passes over the same arrays. Under
//! rayon's work stealing, which thread takes which chunk changes at every
//! pass, so much of what a pass reads was last written in the other core's
//! cache. Here the items are split into one contiguous segment per job, in
//! the items' order (the particles' cell order: left to right), with equal
//! shares of the items' weights. Job k takes its segment's items from the
//! front; a job that has run out takes the others' from the back, so the
//! load still balances, and the boundary between two jobs moves only as far
//! as their speeds differ. The caller's thread runs job 0 itself and the
//! others are spawned, so on a steady pool each thread keeps its job, and a
//! late thread delays no one: its items are taken by the others. On one
//! thread the items run in order on the caller's thread, with no
//! scheduling at all.
//!
//! Measured against rayon's parallel iterators (`docs/BENCHMARKS.md`, the
//! table of changes): a few per cent on 1 and 2 threads, not the better
//! 2-thread scaling hoped for at small sizes.
//!
//! Which thread runs an item never changes a result: every item writes
//! places of its own, and the results come back in the items' order.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// One job's segment of items `[lo, hi)`, as `lo << 32 | hi`, so that the
/// owner's claim at the front and a thief's at the back are one exchange
/// (a pass has far fewer than 2³² items).
struct Segment(AtomicU64);

impl Segment {
    fn new(lo: usize, hi: usize) -> Segment {
        Segment(AtomicU64::new(((lo as u64) << 32) | hi as u64))
    }

    /// Claims the first item (`front`) or the last one of the segment.
    fn claim(&self, front: bool) -> Option<usize> {
        let mut cur = self.0.load(Ordering::Acquire);
        loop {
            let (lo, hi) = (cur >> 32, cur & 0xffff_ffff);
            if lo >= hi {
                return None;
            }
            let (next, item) = if front {
                (((lo + 1) << 32) | hi, lo)
            } else {
                ((lo << 32) | (hi - 1), hi - 1)
            };
            match self
                .0
                .compare_exchange_weak(cur, next, Ordering::AcqRel, Ordering::Acquire)
            {
                Ok(_) => return Some(item as usize),
                Err(seen) => cur = seen,
            }
        }
    }
}

/// The segment bounds: `jobs + 1` item indices splitting the items into
/// contiguous runs of about equal total weight (a run may be empty: its
/// job then only takes the others' items).
fn bounds(weights: &[usize], jobs: usize) -> Vec<usize> {
    let n = weights.len();
    let total: usize = weights.iter().sum::<usize>().max(1);
    let mut out = Vec::with_capacity(jobs + 1);
    out.push(0);
    let (mut acc, mut i) = (0usize, 0usize);
    for k in 1..jobs {
        // The first index whose prefix weight reaches k/jobs of the total.
        let want = total * k / jobs;
        while i < n && acc + weights[i] <= want {
            acc += weights[i];
            i += 1;
        }
        out.push(i);
    }
    out.push(n);
    out
}

/// The index ranges `[0, len)`, `[len, 2 len)`, … covering `0..n`.
pub(super) fn ranges(n: usize, len: usize) -> Vec<std::ops::Range<usize>> {
    let len = len.max(1);
    (0..n.div_ceil(len))
        .map(|c| c * len..((c + 1) * len).min(n))
        .collect()
}

/// Two arrays cut into chunks of `len` side by side, each pair with its
/// chunk's number: the items of a pass over both.
pub(super) fn chunk_pairs<'a, A, B>(
    a: &'a mut [A],
    b: &'a mut [B],
    len: usize,
) -> Vec<(usize, (&'a mut [A], &'a mut [B]))> {
    a.chunks_mut(len)
        .zip(b.chunks_mut(len))
        .enumerate()
        .collect()
}

/// Runs `work` on every item on `pool`'s threads, returning the results
/// in the items' order. `weight` estimates an item's cost (the segments
/// get equal shares).
pub(super) fn run<T, R, W, F>(pool: &rayon::ThreadPool, items: Vec<T>, weight: W, work: F) -> Vec<R>
where
    T: Send,
    R: Send,
    W: Fn(&T) -> usize,
    F: Fn(T) -> R + Sync,
{
    let jobs = pool.current_num_threads().min(items.len()).max(1);
    if jobs == 1 {
        return items.into_iter().map(work).collect();
    }
    let weights: Vec<usize> = items.iter().map(weight).collect();
    let work = &work;
    pool.install(|| run_here(items, &bounds(&weights, jobs), work))
}

/// [`run`] on the pool of the calling thread, with the segments' bounds.
fn run_here<T, R, F>(items: Vec<T>, b: &[usize], work: &F) -> Vec<R>
where
    T: Send,
    R: Send,
    F: Fn(T) -> R + Sync,
{
    let jobs = b.len() - 1;
    let segments: Vec<Segment> = (0..jobs).map(|k| Segment::new(b[k], b[k + 1])).collect();
    let n = items.len();
    let slots: Vec<Mutex<Option<T>>> = items.into_iter().map(|t| Mutex::new(Some(t))).collect();
    let results: Vec<Mutex<Option<R>>> = (0..n).map(|_| Mutex::new(None)).collect();
    let job = |me: usize| {
        let take = |i: usize| {
            let item = slots[i].lock().ok().and_then(|mut s| s.take());
            if let Some(item) = item {
                let r = work(item);
                if let Ok(mut slot) = results[i].lock() {
                    *slot = Some(r);
                }
            }
        };
        while let Some(i) = segments[me].claim(true) {
            take(i);
        }
        // Then the other segments in turn, from the back.
        for d in 1..jobs {
            let other = &segments[(me + d) % jobs];
            while let Some(i) = other.claim(false) {
                take(i);
            }
        }
    };
    rayon::scope(|s| {
        for k in 1..jobs {
            let job = &job;
            s.spawn(move |_| job(k));
        }
        job(0);
    });
    results
        .into_iter()
        .map(|m| {
            m.into_inner()
                .ok()
                .flatten()
                .expect("every item was run once")
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_split_the_weight_evenly_and_cover_every_item() {
        assert_eq!(bounds(&[1; 10], 2), vec![0, 5, 10]);
        assert_eq!(bounds(&[1; 10], 3), vec![0, 3, 6, 10]);
        assert_eq!(bounds(&[9, 1, 1, 1, 1, 1, 1, 1, 1, 1], 2), vec![0, 1, 10]);
        assert_eq!(bounds(&[0, 0, 0], 2), vec![0, 3, 3]);
        assert_eq!(bounds(&[], 2), vec![0, 0, 0]);
    }

    #[test]
    fn every_item_runs_once_and_results_keep_their_order() {
        for threads in [1, 2, 3, 5] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            for n in [0, 1, 2, 7, 100, 1000] {
                let items: Vec<usize> = (0..n).collect();
                let out = run(&pool, items, |&i| 1 + i % 7, |i| i * i);
                assert_eq!(
                    out,
                    (0..n).map(|i| i * i).collect::<Vec<_>>(),
                    "{threads} {n}"
                );
            }
        }
    }

    #[test]
    fn segments_hand_out_each_item_once_from_both_ends() {
        let s = Segment::new(3, 7);
        assert_eq!(s.claim(true), Some(3));
        assert_eq!(s.claim(false), Some(6));
        assert_eq!(s.claim(false), Some(5));
        assert_eq!(s.claim(true), Some(4));
        assert_eq!(s.claim(true), None);
        assert_eq!(s.claim(false), None);
    }
}
