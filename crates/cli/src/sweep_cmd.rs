//! `ballplate sweep <sweep.toml> [--out DIR] [--jobs N] [--shard I/N] [--json]`: a grid of
//! scene variants and seeds, one summary row per run. Runs go to a journal as they finish
//! (`sweep_journal.rs`), so rerunning an interrupted sweep does only what is left; the table
//! and its manifest (`sweep_manifest.rs`) are written at the end, atomically. Ctrl-C or
//! SIGTERM cuts the runs in flight short, keeps the journal and writes no table. A run that
//! ends early (the ball leaves, the state diverges or turns non-finite) or cannot run at all is
//! a row with its `end` and empty metrics; the sweep goes on.

use crate::run_cmd::run_json;
use crate::sweep_journal::{self, Entry, Journal};
use crate::sweep_manifest::{self, sweep_hash};
use crate::{Failure, interrupt, output, parallel};
use ballplate_lab::overrides::Override;
use ballplate_lab::sweep::{SweepPoint, load};
use ballplate_lab::{Backend, End, RunOptions, RunResult};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::Path;

/// The metric columns, after `index`, the grid keys, `seed` and `end`.
const METRICS: [&str; 11] = [
    "ise_x",
    "ise_y",
    "settling_x_avg_s",
    "settling_y_avg_s",
    "overshoot_x_pct",
    "overshoot_y_pct",
    "steady_error_x_mm",
    "steady_error_y_mm",
    "stalls",
    "stalled_s",
    "panel_dropouts",
];
/// Parses `I/N` with 0 ≤ I < N.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (i, n) = s.split_once('/').ok_or("expected I/N, e.g. 0/4")?;
    let (i, n): (usize, usize) = (
        i.trim()
            .parse()
            .map_err(|_| format!("shard index {i:?} is not a number"))?,
        n.trim()
            .parse()
            .map_err(|_| format!("shard count {n:?} is not a number"))?,
    );
    if n == 0 || i >= n {
        return Err(format!("shard {i}/{n}: need 0 ≤ I < N"));
    }
    Ok((i, n))
}

pub fn run(
    path: &Path,
    out: &Path,
    jobs: Option<usize>,
    shard: (usize, usize),
    json: bool,
    plant: &[Override],
) -> Result<(), Failure> {
    // The whole grid, whichever shard runs: its hash names the sweep in journal and manifest.
    let all = load(path, (0, 1), plant).map_err(|e| Failure::input(e.0))?;
    let header = header(&all);
    let hash = sweep_hash(&all, &header)?;
    let points: Vec<&SweepPoint> = all
        .iter()
        .filter(|p| p.index % shard.1 == shard.0)
        .collect();
    output::ready_dir(out)?;
    let stem = sweep_manifest::stem(shard);
    let wanted: BTreeSet<usize> = points.iter().map(|p| p.index).collect();
    let journal_path = out.join(format!("{stem}.journal.jsonl"));
    let (journal, mut done) =
        Journal::open(&journal_path, &hash, &sweep_journal::build_id(), &wanted)?;
    if !done.is_empty() {
        eprintln!(
            "sweep: resuming: {} of {} runs already done",
            done.len(),
            points.len()
        );
    }
    let pending: Vec<&SweepPoint> = points
        .iter()
        .copied()
        .filter(|p| !done.contains_key(&p.index))
        .collect();
    let options = RunOptions {
        stop: Some(&interrupt::STOP),
        ..RunOptions::default()
    };
    let finished = parallel::map_until_stop(&pending, jobs, "runs", |p: &&SweepPoint| {
        let r = ballplate_lab::run_with(&p.scene, Some(p.seed), Backend::Sil, options);
        // A run cut short by a stop is no result: not journaled, run again on resume.
        if matches!(&r, Ok(r) if r.end == End::Interrupted) {
            return Ok(None);
        }
        let entry = entry(p, r);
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
        return Err(interrupt::failure(format!(
            "kept {} of {} runs{kept} ({cut} cut short, {not_started} not started); rerun the same command to finish",
            done.len(),
            points.len()
        )));
    }

    let mut csv = header;
    csv.push('\n');
    let mut early = 0;
    for e in done.values() {
        csv.push_str(&e.csv);
        csv.push('\n');
        early += usize::from(e.end != End::Completed.as_str());
    }
    let file = sweep_manifest::write_table(out, &hash, shard, all.len(), done.len(), &csv)?;
    journal.remove()?;
    if json {
        let runs: Vec<&str> = done.values().map(|e| e.json.as_str()).collect();
        println!("{}", pretty_array(&runs));
    } else {
        print!("{csv}");
        println!("{} runs written to {}", done.len(), file.display());
    }
    if early > 0 {
        eprintln!(
            "sweep: {early} of {} runs did not complete (see the end column)",
            done.len()
        );
    }
    Ok(())
}

/// `index`, the grid keys, `seed`, `end` and the metrics.
fn header(all: &[SweepPoint]) -> String {
    let mut h = String::from("index");
    for (k, _) in all.first().map_or(&[][..], |p| &p.values[..]) {
        let _ = write!(h, ",{k}");
    }
    h.push_str(",seed,end");
    for m in METRICS {
        let _ = write!(h, ",{m}");
    }
    h
}

/// A finished point as its table row and JSON. A run that did not complete keeps its `end`
/// and leaves the metrics empty: numbers of a run cut short would not compare with the rest.
fn entry(p: &SweepPoint, r: Result<RunResult, String>) -> Entry {
    let mut csv = p.index.to_string();
    for (_, v) in &p.values {
        let _ = write!(csv, ",{}", v.replace(',', ";"));
    }
    let _ = write!(csv, ",{}", p.seed);
    let mut json = match &r {
        Ok(r) => run_json(r),
        Err(e) => serde_json::json!({"seed": p.seed, "end": "error", "error": e}),
    };
    json["index"] = p.index.into();
    json["values"] = p
        .values
        .iter()
        .map(|(k, val)| (k.clone(), serde_json::Value::String(val.clone())))
        .collect::<serde_json::Map<_, _>>()
        .into();
    let json = serde_json::to_string_pretty(&json).unwrap_or_default();
    let end = r.as_ref().map_or("error", |r| r.end.as_str()).to_string();
    match r {
        Ok(r) if r.end == End::Completed => {
            let m = &r.metrics;
            let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
            let _ = write!(
                csv,
                ",completed,{},{},{},{},{},{},{},{},{},{},{}",
                m.ise.x,
                m.ise.y,
                opt(m.settling_s.x.map(|s| s.avg)),
                opt(m.settling_s.y.map(|s| s.avg)),
                m.overshoot_pct.x,
                m.overshoot_pct.y,
                m.steady_error_mm.x,
                m.steady_error_mm.y,
                m.stalls,
                m.stalled_s,
                m.panel_dropouts
            );
        }
        Ok(r) => {
            let _ = write!(csv, ",{}{}", r.end.as_str(), ",".repeat(METRICS.len()));
        }
        Err(e) => {
            eprintln!("sweep: point {}: {e}", p.index);
            let _ = write!(csv, ",error{}", ",".repeat(METRICS.len()));
        }
    }
    Entry {
        index: p.index,
        end,
        csv,
        json,
    }
}

/// A JSON array of already pretty-printed elements, laid out as `serde_json::to_string_pretty`
/// lays out the array (the elements are kept as text so a resumed sweep prints the very bytes
/// an uninterrupted one does).
fn pretty_array(items: &[&str]) -> String {
    if items.is_empty() {
        return "[]".into();
    }
    let body: Vec<String> = items
        .iter()
        .map(|s| {
            s.lines()
                .map(|l| format!("  {l}"))
                .collect::<Vec<_>>()
                .join("\n")
        })
        .collect();
    format!("[\n{}\n]", body.join(",\n"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn pretty_array_is_serde_jsons_layout() {
        let items = [
            json!({"a": 1.5, "b": {"c": [1, 2], "d": null}}),
            json!({"e": "x\ny", "f": []}),
        ];
        let texts: Vec<String> = items
            .iter()
            .map(|v| serde_json::to_string_pretty(v).unwrap())
            .collect();
        let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
        assert_eq!(
            pretty_array(&refs),
            serde_json::to_string_pretty(&items).unwrap()
        );
        assert_eq!(pretty_array(&[]), "[]");
    }
}
