//! Progress of the library's parallel jobs (`ballplate_lab::parallel`): indicatif's bar and
//! ETA on a terminal, a line every 5 % when stderr is not one (logs, batch jobs).

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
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
