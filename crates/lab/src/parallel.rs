//! Independent jobs on a rayon pool, results in item order. Once a stop is asked for no
//! further item starts (`None` for those); the caller hears of every finished item, to show
//! progress its own way (a bar on a terminal, a log line, a Python callback).

use crate::error::LabError;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// `f` applied to every item on `jobs` threads (default: one per core), results in item order;
/// `done(n, total)` after each finished item. Items not started because `stop` was raised are
/// `None`.
pub fn map_until_stop<T: Sync, R: Send>(
    items: &[T],
    jobs: Option<usize>,
    stop: Option<&AtomicBool>,
    done: &(dyn Fn(usize, usize) + Sync),
    f: impl Fn(&T) -> R + Sync,
) -> Result<Vec<Option<R>>, LabError> {
    let stopped = || stop.is_some_and(|s| s.load(Ordering::SeqCst));
    let jobs = jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, items.len().max(1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| LabError::other(format!("cannot start the worker threads: {e}")))?;
    let total = items.len();
    let finished = AtomicUsize::new(0);
    Ok(pool.install(|| {
        items
            .par_iter()
            // One item per task: runs differ in length (a ball that leaves ends early), and
            // idle threads steal single runs rather than halves of the list.
            .with_max_len(1)
            .map(|item| {
                if stopped() {
                    return None;
                }
                let r = f(item);
                if !stopped() {
                    // Cut short or not, what ends after a stop is not progress.
                    done(finished.fetch_add(1, Ordering::Relaxed) + 1, total);
                }
                Some(r)
            })
            .collect()
    }))
}
