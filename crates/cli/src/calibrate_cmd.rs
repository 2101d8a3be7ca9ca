//! `ballplate calibrate <calib.toml> [--out DIR] [--jobs N] [--seed N] [--at PLANT] [--fresh]
//! [--no-prune] [--json]`: fits one plant to a rig's observations (or, with `--at`, reports at given values)
//! and writes `DIR/plant.toml` (a scene fragment for `--plant`), `DIR/report.md` and
//! `DIR/report.json`. Every value computed goes to the journal `DIR/calibration.journal.jsonl`
//! as it comes; Ctrl-C or SIGTERM stops the calibration once the runs in flight end (a kill
//! stops it at once), no report is written, and the same command goes on from the journal to
//! the report an uninterrupted calibration writes, byte for byte (`--fresh` starts over). The
//! journal is removed once the report is written.

use crate::output::ready_dir;
use crate::{Failure, interrupt};
use ballplate_calibrate::{self as calibrate, Calibration, Progress, report::Report};
use ballplate_lab::overrides::Override;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

/// What `calibrate` was asked for besides the file.
pub struct Options<'a> {
    pub out: &'a Path,
    pub jobs: Option<usize>,
    pub seed: u64,
    pub at: Option<&'a Path>,
    pub json: bool,
    pub suggest: bool,
    pub fresh: bool,
    pub prune: bool,
}

pub fn run(path: &Path, options: Options<'_>, base: &[Override]) -> Result<(), Failure> {
    let Options {
        out,
        jobs,
        seed,
        at,
        json,
        suggest,
        fresh,
        prune,
    } = options;
    let mut cal = Calibration::load(path, base).map_err(|e| Failure::input(e.0))?;
    cal.prune = prune;
    if suggest && cal.candidates.is_empty() {
        return Err(Failure::input(format!(
            "{}: --suggest ranks the file's [[candidate]] experiments, and it lists none",
            path.display()
        )));
    }
    // Refuse an unusable output folder (unwritable, full) before any physics runs.
    ready_dir(out)?;

    let at_values = match at {
        Some(plant) => Some(calibrate::values_in_plant_file(&cal, plant).map_err(Failure::input)?),
        None => None,
    };
    let journal_path = out.join(calibrate::journal::FILE_NAME);
    let journal = calibrate::Journal::open_in(
        out,
        &cal,
        seed,
        at_values.as_deref(),
        ballplate_lab::sweep::journal::this_build(),
        fresh,
    )
    .map_err(Failure::input)?;
    if journal.resumed > 0 {
        eprintln!(
            "calibrate: going on from {} ({} values kept{})",
            journal_path.display(),
            journal.resumed,
            if journal.dropped > 0 {
                format!(", {} cut short and dropped", journal.dropped)
            } else {
                String::new()
            }
        );
    }

    if at.is_none() && cal.search_twin.is_some() && !cal.trajectories.is_empty() {
        eprintln!(
            "calibrate: warning: {}: [optimiser.search_twin] is not validated for fits to \
             [[trajectory]] logs: it can move the fit outside what the scenes' own twin finds \
             (bench/README.md, \"A cheaper twin for the search\")",
            path.display()
        );
    }
    let planned = match at {
        Some(_) => calibrate::assessment_evaluations(&cal),
        None => calibrate::planned_evaluations(&cal),
    };
    let bar = ProgressBar::new(planned as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {pos}/{len} evaluations, {msg} [{elapsed_precise}, eta {eta}]",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let started = Instant::now();
    // Without a terminal the bar is hidden: a line every generation (or 5 % of the
    // assessment) instead, for logs.
    let quiet_bar = !std::io::stderr().is_terminal();
    let step = (planned / 20).max(1);
    let last_line = std::sync::atomic::AtomicUsize::new(0);
    // A time to finish from the rate of each phase: the search's evaluations (on a cheaper
    // twin, `search_cost_share` of an assessment's) until the assessment has its own rate.
    let search_planned = match at {
        Some(_) => 0,
        None => calibrate::search_evaluations(&cal),
    };
    let share = calibrate::search_cost_share(&cal);
    let assessment_began: std::sync::Mutex<Option<(usize, f64)>> = std::sync::Mutex::new(None);
    let progress = |p: Progress| {
        let phase = if p.generation > 0 {
            format!("generation {}", p.generation)
        } else {
            "profile".to_string()
        };
        bar.set_position(p.evaluations as u64);
        bar.set_message(format!(
            "{phase}, {} decided early ({} runs skipped), best objective {:.4}",
            p.pruned, p.skipped_runs, p.best
        ));
        let last = last_line.load(std::sync::atomic::Ordering::Relaxed);
        if quiet_bar && (p.generation > 0 || p.evaluations >= last + step) {
            last_line.store(p.evaluations, std::sync::atomic::Ordering::Relaxed);
            let s = started.elapsed().as_secs_f64();
            let left = p.planned.saturating_sub(p.evaluations) as f64;
            let eta = if p.generation > 0 {
                // The rate of the evaluations run here, not of those read back from the journal.
                let rate = s / p.evaluations.saturating_sub(p.resumed).max(1) as f64;
                let search_left = search_planned.saturating_sub(p.evaluations) as f64;
                rate * (search_left + (left - search_left) / share)
            } else {
                let mut began = assessment_began.lock().unwrap_or_else(|e| e.into_inner());
                let (e0, s0) = *began.get_or_insert((p.evaluations, s));
                let done = p.evaluations.saturating_sub(e0);
                if done == 0 {
                    s / p.evaluations.saturating_sub(p.resumed).max(1) as f64 / share * left
                } else {
                    (s - s0) / done as f64 * left
                }
            };
            eprintln!(
                "calibrate: {phase}, {}/{} evaluations ({} decided early, {} runs skipped), \
                 best objective {:.4}, {s:.0} s, eta {eta:.0} s",
                p.evaluations, p.planned, p.pruned, p.skipped_runs, p.best,
            );
        }
    };
    let fit = match at_values {
        Some(values) => calibrate::assess_until(
            &cal,
            values,
            jobs,
            &progress,
            Some(&interrupt::STOP),
            &journal,
        ),
        None => calibrate::calibrate_until(
            &cal,
            seed,
            jobs,
            &progress,
            Some(&interrupt::STOP),
            &journal,
        ),
    }
    .map_err(|e| {
        bar.finish_and_clear();
        if interrupt::requested() {
            interrupt::failure(format!(
                "{}: stopped, no report written; {} keeps what was computed: the same command goes on from there",
                path.display(),
                journal_path.display()
            ))
        } else {
            Failure::other(format!("{}: {e}", path.display()))
        }
    })?;
    bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();
    let mut report = Report::new(&cal, &fit).map_err(Failure::other)?;
    if suggest {
        report.suggestions = calibrate::suggest::suggest(&cal, &fit.values, &fit.intervals)
            .map_err(|e| Failure::other(format!("{}: {e}", path.display())))?;
    }
    // The ranking and the predictions do not stop half way: a stop asked for while they ran
    // still writes nothing.
    if interrupt::requested() {
        return Err(interrupt::failure(format!(
            "{}: stopped, no report written; {} keeps what was computed: the same command goes on from there",
            path.display(),
            journal_path.display()
        )));
    }

    report.write(out).map_err(Failure::from)?;
    journal.remove().map_err(Failure::other)?;
    let mut obj = report.to_json().map_err(Failure::from)?;
    if json {
        obj["wall_s"] = json!(wall_s);
        obj["out"] = json!(out.display().to_string());
        println!("{}", serde_json::to_string_pretty(&obj).unwrap_or_default());
    } else {
        println!(
            "{}: objective {:.4} after {} evaluations ({} decided early, {} runs skipped) in {:.0} s",
            path.display(),
            report.objective,
            report.evaluations,
            report.pruned,
            report.skipped_runs,
            wall_s
        );
        for p in &report.parameters {
            println!(
                "  {:<36} {:>10.5}  in [{}, {}]  90 % interval [{:.5}, {:.5}]: {}",
                p.key,
                p.value,
                p.min,
                p.max,
                p.interval.lo,
                p.interval.hi,
                if p.sensitivity.pinned {
                    "pinned by the data"
                } else {
                    "not decided by the data"
                }
            );
        }
        if let Some(rho) = report.spearman_ise {
            println!("  Spearman ρ of the ISE sums: {rho:.2}");
        }
        if report.settle_flags.of > 0 {
            println!(
                "  settling flags right: {} of {}",
                report.settle_flags.right, report.settle_flags.of
            );
        }
        if report.settle_flags_held_out.of > 0 {
            println!(
                "  held-out settling flags predicted right: {} of {}",
                report.settle_flags_held_out.right, report.settle_flags_held_out.of
            );
        }
        if !report.claims.is_empty() {
            println!(
                "  the paper's claims that hold: {} of {}",
                report.claims.iter().filter(|c| c.holds).count(),
                report.claims.len()
            );
        }
        for (n, c) in report.suggestions.iter().enumerate() {
            println!(
                "  next experiment #{}: {} would leave {}'s interval {:.0} % of its bounds wide (now {:.0} %)",
                n + 1,
                c.scene,
                c.parameter,
                100.0 * c.width_after,
                100.0 * c.width_now
            );
        }
        println!(
            "wrote {0}/plant.toml (use with --plant), {0}/report.md, {0}/report.json",
            out.display()
        );
    }
    Ok(())
}
