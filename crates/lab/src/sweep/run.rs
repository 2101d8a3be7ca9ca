//! Running a sweep: its points on a pool, each finished run appended to the journal, the
//! table and manifest written atomically once every point of the shard is there. A stop cuts
//! the runs in flight short, keeps the journal and writes no table; rerunning the same sweep
//! into the same folder runs only what is left.

use super::journal::{Entry, Journal};
use super::manifest::{self, sweep_hash};
use super::table::{entry, header, table};
use super::{SweepPoint, load};
use crate::backend::Backend;
use crate::error::LabError;
use crate::overrides::Override;
use crate::run_result::{End, RunResult};
use crate::runner::{RunOptions, run_with};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// How a sweep runs.
pub struct SweepOptions<'a> {
    /// Parallel runs (default: one per core).
    pub jobs: Option<usize>,
    /// Run only the points whose index is `shard.0` modulo `shard.1`.
    pub shard: (usize, usize),
    /// A plant file's keys and `--set` overrides, applied to every point.
    pub overrides: &'a [Override],
    /// Raised from outside to stop (Ctrl-C); read by every run once a period.
    pub stop: Option<&'static AtomicBool>,
    /// The build writing the journal ([`super::journal::build_id`]).
    pub build: String,
    /// Called after each finished run with (done, total).
    pub progress: &'a (dyn Fn(usize, usize) + Sync),
    /// Called with a line worth telling the user (a resume, dropped journal lines).
    pub notice: &'a (dyn Fn(&str) + Sync),
    /// Runs one point; [`run_preset`] runs the scene's preset. A user's controller goes here.
    pub run_point: &'a PointRunner,
}

/// Runs one point of a sweep, stopping at the flag: the scene's preset ([`run_preset`]) or a
/// user's controller.
pub type PointRunner =
    dyn Fn(&SweepPoint, Option<&'static AtomicBool>) -> Result<RunResult, String> + Sync;

/// Runs a point's scene with its preset controller, software in the loop.
pub fn run_preset(p: &SweepPoint, stop: Option<&'static AtomicBool>) -> Result<RunResult, String> {
    let options = RunOptions {
        stop,
        ..RunOptions::default()
    };
    run_with(&p.scene, Some(p.seed), Backend::Sil, options)
}

/// What a finished sweep wrote.
#[derive(Clone, Debug)]
pub struct SweepOutcome {
    /// The table written (`OUT/sweep.csv`, or the shard's), its manifest beside it.
    pub file: PathBuf,
    /// The table's text.
    pub table: String,
    /// Every run of the shard, in index order: its row and JSON.
    pub entries: Vec<Entry>,
    /// Runs that did not complete (see their `end`).
    pub early: usize,
}

/// Runs the sweep file at `path` into `out`. Errors: bad input (the sweep file, a point's
/// scene, the output folder, another sweep's journal), or [`LabError::interrupted`] when a
/// stop cut it short (the journal keeps what finished).
pub fn run_sweep(path: &Path, out: &Path, o: &SweepOptions<'_>) -> Result<SweepOutcome, LabError> {
    // The whole grid, whichever shard runs: its hash names the sweep in journal and manifest.
    let all = load(path, (0, 1), o.overrides).map_err(|e| LabError::input(e.0))?;
    let header = header(&all);
    let hash = sweep_hash(&all, &header)?;
    let points: Vec<&SweepPoint> = all
        .iter()
        .filter(|p| p.index % o.shard.1 == o.shard.0)
        .collect();
    crate::files::ready_dir(out)?;
    let stem = manifest::stem(o.shard);
    let wanted: BTreeSet<usize> = points.iter().map(|p| p.index).collect();
    let journal_path = out.join(format!("{stem}.journal.jsonl"));
    let (journal, mut done) = Journal::resume(&journal_path, &hash, &o.build, &wanted, o.notice)?;
    let pending: Vec<&SweepPoint> = points
        .iter()
        .copied()
        .filter(|p| !done.contains_key(&p.index))
        .collect();
    let finished = crate::parallel::map_until_stop(&pending, o.jobs, o.stop, o.progress, |p| {
        let r = (o.run_point)(p, o.stop);
        // A run cut short by a stop is no result: not journaled, run again on resume.
        if matches!(&r, Ok(r) if r.end == End::Interrupted) {
            return Ok(None);
        }
        if let Err(e) = &r {
            (o.notice)(&format!("point {}: {e}", p.index));
        }
        let entry = entry(p, &r);
        journal.append(&entry).map(|()| Some(entry))
    })?;
    let (mut cut, mut not_started) = (0, 0);
    for e in finished {
        match e {
            None => not_started += 1,
            Some(e) => match e? {
                Some(e) => {
                    done.insert(e.index, e);
                }
                None => cut += 1,
            },
        }
    }
    if cut + not_started > 0 {
        // The journal keeps every finished run; no table is written until all are there.
        let kept = if done.is_empty() {
            String::new()
        } else {
            format!(" in {}", journal_path.display())
        };
        return Err(LabError::interrupted(format!(
            "kept {} of {} runs{kept} ({cut} cut short, {not_started} not started); rerun the same command to finish",
            done.len(),
            points.len()
        )));
    }
    finish(out, &hash, o.shard, all.len(), done, journal, &header)
}

fn finish(
    out: &Path,
    hash: &str,
    shard: (usize, usize),
    all: usize,
    done: BTreeMap<usize, Entry>,
    journal: Journal,
    header: &str,
) -> Result<SweepOutcome, LabError> {
    let csv = table(header, done.values());
    let early = done
        .values()
        .filter(|e| e.end != End::Completed.as_str())
        .count();
    let file = manifest::write_table(out, hash, shard, all, done.len(), &csv)?;
    journal.remove()?;
    Ok(SweepOutcome {
        file,
        table: csv,
        entries: done.into_values().collect(),
        early,
    })
}
