//! `ballplate sweep <sweep.toml> [--out DIR] [--jobs N] [--shard I/N] [--json]` and
//! `ballplate sweep-merge DIR... [--out DIR]`: arguments, progress and printing around
//! `ballplate_lab::sweep` (journal, resume, table, manifest, merge).

use crate::parallel::LazyProgress;
use crate::{Failure, interrupt};
use ballplate_lab::overrides::Override;
use ballplate_lab::sweep::journal::this_build;
use ballplate_lab::sweep::table::pretty_array;
use ballplate_lab::sweep::{SweepOptions, run_preset, run_sweep};
use std::path::{Path, PathBuf};

pub fn run(
    path: &Path,
    out: &Path,
    jobs: Option<usize>,
    shard: (usize, usize),
    json: bool,
    plant: &[Override],
) -> Result<(), Failure> {
    // The bar is made once the number of pending runs is known (at the first finished run).
    let progress = LazyProgress::new("runs");
    let on_done = |n: usize, total: usize| progress.done(n, total);
    let notice = |line: &str| eprintln!("sweep: {line}");
    let options = SweepOptions {
        jobs,
        shard,
        overrides: plant,
        stop: Some(&interrupt::STOP),
        build: this_build(),
        progress: &on_done,
        notice: &notice,
        run_point: &run_preset,
    };
    let outcome = run_sweep(path, out, &options);
    progress.finish();
    let outcome = outcome.map_err(Failure::from)?;
    if json {
        let runs: Vec<&str> = outcome.entries.iter().map(|e| e.json.as_str()).collect();
        println!("{}", pretty_array(&runs));
    } else {
        print!("{}", outcome.table);
        println!(
            "{} runs written to {}",
            outcome.entries.len(),
            outcome.file.display()
        );
    }
    if outcome.early > 0 {
        eprintln!(
            "sweep: {} of {} runs did not complete (see the end column)",
            outcome.early,
            outcome.entries.len()
        );
    }
    Ok(())
}

pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<(), Failure> {
    let m = ballplate_lab::sweep::merge(dirs, out).map_err(Failure::from)?;
    println!(
        "{} shards, {} runs merged into {}",
        m.shards,
        m.points,
        m.file.display()
    );
    Ok(())
}
