//! `ballplate calibrate <calib.toml> [--out DIR] [--jobs N] [--seed N] [--at PLANT] [--json]`:
//! fits one plant to a rig's observations (or, with `--at`, reports at given values) and writes `DIR/plant.toml` (a scene fragment for `--plant`),
//! `DIR/report.md` and `DIR/report.json`. Ctrl-C or SIGTERM stops the search once the
//! evaluations in flight end, and nothing is written (`interrupt.rs`).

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
}

pub fn run(path: &Path, options: Options<'_>, base: &[Override]) -> Result<(), Failure> {
    let Options {
        out,
        jobs,
        seed,
        at,
        json,
        suggest,
    } = options;
    let cal = Calibration::load(path, base).map_err(|e| Failure::input(e.0))?;
    if suggest && cal.candidates.is_empty() {
        return Err(Failure::input(format!(
            "{}: --suggest ranks the file's [[candidate]] experiments, and it lists none",
            path.display()
        )));
    }
    // Refuse an unusable output folder (unwritable, full) before any physics runs.
    ready_dir(out)?;

    let planned = match at {
        Some(_) => calibrate::assessment_evaluations(&cal),
        None => calibrate::planned_evaluations(&cal),
    };
    let bar = ProgressBar::new(planned as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {pos}/{len} evaluations, best objective {msg} [{elapsed_precise}, eta {eta}]",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let started = Instant::now();
    // Without a terminal the bar is hidden: a line every 5 % instead, for logs.
    let quiet_bar = !std::io::stderr().is_terminal();
    let step = (planned / 20).max(1);
    let progress = |p: Progress| {
        bar.set_position(p.evaluations as u64);
        bar.set_message(format!("{:.4}", p.best));
        if quiet_bar && p.evaluations.is_multiple_of(step) {
            eprintln!(
                "calibrate: {}/{} evaluations, best objective {:.4}, {:.0} s",
                p.evaluations,
                p.planned,
                p.best,
                started.elapsed().as_secs_f64()
            );
        }
    };
    let fit = match at {
        Some(plant) => {
            let overrides = ballplate_lab::overrides::load_plant_file(plant)
                .map_err(|e| Failure::input(e.0))?;
            let values = calibrate::values_in(&cal, &overrides)
                .map_err(|e| Failure::input(format!("{}: {e}", plant.display())))?;
            calibrate::assess_until(&cal, values, jobs, &progress, Some(&interrupt::STOP))
        }
        None => calibrate::calibrate_until(&cal, seed, jobs, &progress, Some(&interrupt::STOP)),
    }
    .map_err(|e| {
        if interrupt::requested() {
            interrupt::failure(format!("{}: nothing written", path.display()))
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
            "{}: nothing written",
            path.display()
        )));
    }

    report.write(out).map_err(Failure::from)?;
    let mut obj = report.to_json().map_err(Failure::from)?;
    if json {
        obj["wall_s"] = json!(wall_s);
        obj["out"] = json!(out.display().to_string());
        println!("{}", serde_json::to_string_pretty(&obj).unwrap_or_default());
    } else {
        println!(
            "{}: objective {:.4} after {} evaluations in {:.0} s",
            path.display(),
            report.objective,
            report.evaluations,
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
