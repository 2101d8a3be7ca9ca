//! Runs independent jobs on a rayon pool, results in item order, with indicatif's bar and ETA
//! on a terminal and a line every 5 % when stderr is not one (logs, batch jobs). `replay` and
//! `sweep` start no further item once a stop is asked for (Ctrl-C, `interrupt.rs`).

use crate::Failure;
use crate::interrupt;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// `f` applied to every item on `jobs` threads (default: one per core); results in item order.
// For commands that run to the end whatever the signals (none at the moment).
#[allow(dead_code)]
pub fn map<T: Sync, R: Send>(
    items: &[T],
    jobs: Option<usize>,
    what: &str,
    f: impl Fn(&T) -> R + Sync,
) -> Result<Vec<R>, Failure> {
    // Not stoppable: every item has its result.
    Ok(run(items, jobs, what, false, f)?
        .into_iter()
        .flatten()
        .collect())
}

/// As [`map`], but once a stop is asked for no further item starts: `None` for those.
pub fn map_until_stop<T: Sync, R: Send>(
    items: &[T],
    jobs: Option<usize>,
    what: &str,
    f: impl Fn(&T) -> R + Sync,
) -> Result<Vec<Option<R>>, Failure> {
    run(items, jobs, what, true, f)
}

fn run<T: Sync, R: Send>(
    items: &[T],
    jobs: Option<usize>,
    what: &str,
    stoppable: bool,
    f: impl Fn(&T) -> R + Sync,
) -> Result<Vec<Option<R>>, Failure> {
    let stopped = || stoppable && interrupt::requested();
    let jobs = jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, items.len().max(1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| Failure::other(format!("cannot start the worker threads: {e}")))?;
    let total = items.len();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{bar:30}} {{pos}}/{{len}} {what} [{{elapsed_precise}}, eta {{eta}}]"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let lines = !std::io::stderr().is_terminal();
    let step = (total / 20).max(1);
    let done = AtomicUsize::new(0);
    let started = Instant::now();
    let results = pool.install(|| {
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
                if stopped() {
                    // Cut short or not, what ends after a stop is not progress.
                    return Some(r);
                }
                bar.inc(1);
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                if lines && (n.is_multiple_of(step) || n == total) {
                    let s = started.elapsed().as_secs_f64();
                    let eta = s / n as f64 * (total - n) as f64;
                    eprintln!("{what}: {n}/{total} done, {s:.0} s, eta {eta:.0} s");
                }
                Some(r)
            })
            .collect()
    });
    bar.finish_and_clear();
    Ok(results)
}
