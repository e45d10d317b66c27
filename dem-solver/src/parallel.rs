//! The threads of a simulation and the fixed partition of its rows.
//!
//! A simulation with more than one thread owns a rayon pool of that many threads. The work is
//! cut into contiguous ranges of whole blocks of rows, and every floating-point sum keeps an
//! order that does not depend on where the cuts fall (see [`crate::pairs`]), so the thread count
//! changes the speed and never the bits.

use std::sync::Arc;

/// Fewest disks per thread that are worth a split: below it the joins of a step cost more than
/// the work they share (a 500-disk layer ran 4 times slower on two threads than on one).
pub const DEFAULT_GRAIN: usize = 2048;

/// The worker threads of a simulation (one: the caller's own, no pool).
#[derive(Debug, Clone)]
pub struct Parallel {
    pool: Option<Arc<rayon::ThreadPool>>,
    grain: usize,
}

impl Default for Parallel {
    fn default() -> Self {
        Self {
            pool: None,
            grain: DEFAULT_GRAIN,
        }
    }
}

impl Parallel {
    /// `threads` workers (at least 1); more than one starts a pool.
    pub fn new(threads: usize) -> Result<Self, String> {
        if threads <= 1 {
            return Ok(Self::default());
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|k| format!("dem-{k}"))
            .build()
            .map_err(|e| format!("cannot start {threads} DEM threads: {e}"))?;
        Ok(Self {
            pool: Some(Arc::new(pool)),
            grain: DEFAULT_GRAIN,
        })
    }

    /// Number of threads.
    pub fn threads(&self) -> usize {
        self.pool.as_ref().map_or(1, |p| p.current_num_threads())
    }

    /// Set the fewest disks per thread worth a split (at least 1).
    pub fn set_grain(&mut self, disks_per_thread: usize) {
        self.grain = disks_per_thread.max(1);
    }

    /// The fewest disks per thread worth a split.
    pub fn grain(&self) -> usize {
        self.grain
    }

    /// Threads to use for `n` disks: all of them, or fewer so each gets at least the grain.
    pub fn threads_for(&self, n: usize) -> usize {
        self.threads().min(n / self.grain).max(1)
    }

    /// Run `f` in the pool (its parallel iterators use the pool's threads), or here.
    pub fn run<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match &self.pool {
            Some(p) => p.install(f),
            None => f(),
        }
    }
}

/// Cut the rows of a CSR list (`start`, one more entry than rows) into at most `parts`
/// contiguous ranges of whole `block`s with about equal work (a row costs as much as a pair,
/// roughly: the disk update beside its pairs). Returns the boundaries, from 0 to the row count.
pub fn split_rows(start: &[u32], block: usize, parts: usize) -> Vec<usize> {
    let n = start.len().saturating_sub(1);
    let work = |i: usize| i + start[i] as usize;
    let total = work(n);
    let mut bounds = vec![0];
    for p in 1..parts {
        let goal = total * p / parts;
        // First block boundary whose work reaches the goal.
        let mut r = *bounds.last().unwrap_or(&0);
        while r < n && work(r) < goal {
            r = (r + block).min(n);
        }
        if r > *bounds.last().unwrap_or(&0) && r < n {
            bounds.push(r);
        }
    }
    bounds.push(n);
    bounds
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_sets_stay_on_fewer_threads() {
        let mut p = Parallel::new(3).unwrap();
        assert_eq!(p.threads(), 3);
        assert_eq!(p.threads_for(100), 1);
        assert_eq!(p.threads_for(2 * DEFAULT_GRAIN), 2);
        assert_eq!(p.threads_for(100 * DEFAULT_GRAIN), 3);
        p.set_grain(10);
        assert_eq!(p.threads_for(25), 2);
        assert_eq!(Parallel::default().threads_for(1 << 20), 1);
    }

    #[test]
    fn split_rows_cuts_at_whole_blocks_and_covers_every_row() {
        // 1000 rows, 3 pairs each except a dense stretch.
        let mut start = vec![0u32];
        for i in 0..1000u32 {
            let add = if (200..300).contains(&i) { 30 } else { 3 };
            start.push(start.last().unwrap() + add);
        }
        for parts in 1..6 {
            let b = split_rows(&start, 64, parts);
            assert_eq!(b[0], 0);
            assert_eq!(*b.last().unwrap(), 1000);
            assert!(b.len() <= parts + 1, "{b:?}");
            assert!(b.windows(2).all(|w| w[0] < w[1]), "{b:?}");
            assert!(b[1..b.len() - 1].iter().all(|&r| r % 64 == 0), "{b:?}");
        }
        // Two parts of about equal work: the dense rows pull the cut towards them.
        let b = split_rows(&start, 64, 2);
        assert_eq!(b, [0, 320, 1000]);
    }
}
