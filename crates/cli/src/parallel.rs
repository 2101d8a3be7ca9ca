//! Progress of the library's parallel jobs (`ballplate_lab::parallel`): indicatif's bar and
//! ETA on a terminal, a line every 5 % when stderr is not one (logs, batch jobs).

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::Instant;

/// Shows the progress of `total` items called `what`.
pub struct Progress {
    bar: ProgressBar,
    lines: bool,
    step: usize,
    what: String,
    started: Instant,
}

impl Progress {
    pub fn new(total: usize, what: &str) -> Self {
        let bar = ProgressBar::new(total as u64);
        bar.set_style(
            ProgressStyle::with_template(&format!(
                "{{bar:30}} {{pos}}/{{len}} {what} [{{elapsed_precise}}, eta {{eta}}]"
            ))
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Self {
            bar,
            lines: !std::io::stderr().is_terminal(),
            step: (total / 20).max(1),
            what: what.to_string(),
            started: Instant::now(),
        }
    }

    /// One more item done: `n` of `total`.
    pub fn done(&self, n: usize, total: usize) {
        self.bar.inc(1);
        if self.lines && (n.is_multiple_of(self.step) || n == total) {
            let s = self.started.elapsed().as_secs_f64();
            let eta = s / n as f64 * (total - n) as f64;
            eprintln!("{}: {n}/{total} done, {s:.0} s, eta {eta:.0} s", self.what);
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

/// A progress shown from the first item done on (only then is the total known), and cleared
/// by [`LazyProgress::finish`] before the command prints its result.
pub struct LazyProgress {
    what: &'static str,
    bar: Mutex<Option<Progress>>,
}

impl LazyProgress {
    pub fn new(what: &'static str) -> Self {
        Self {
            what,
            bar: Mutex::new(None),
        }
    }

    /// One more item done: `n` of `total`.
    pub fn done(&self, n: usize, total: usize) {
        if let Ok(mut p) = self.bar.lock() {
            p.get_or_insert_with(|| Progress::new(total, self.what))
                .done(n, total);
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        drop(self.bar.lock().map(|mut p| p.take()));
    }
}
