//! `ballplate replay [--out DIR] [--json] [--set KEY=VALUE]...`: every paper figure scene on
//! the twin (`ballplate_lab::replay`), Tables 3 and 4 printed side by side with the paper, a
//! verdict per claim, and the paper's ledger (`ballplate_lab::ledger`: every statement about
//! behaviour with its section, threshold and measurement). `--set`
//! replays the paper on a variant of the shared lab (another rolling resistance, servo, panel
//! or metric band), the same change in every scene. Stopped by Ctrl-C or SIGTERM, it keeps
//! the scenes already written and says which in one line (`interrupt.rs`).

use crate::parallel::Progress;
use crate::{Failure, interrupt, output};
use ballplate_lab::ledger::Entry;
use ballplate_lab::overrides::Override;
use ballplate_lab::paper::{self, PaperRow};
use ballplate_lab::replay::{ReplayOptions, ReplayRun, prepare, replay, run_count};
use ballplate_lab::verdict::Verdict;
use ballplate_lab::{LabError, RunResult};
use std::path::Path;

pub fn run(
    out: &Path,
    json: bool,
    scenes_dir: Option<&Path>,
    jobs: Option<usize>,
    plots: bool,
    overrides: &[Override],
) -> Result<(), Failure> {
    // Bad scenes and controller keys are refused before the output folder is touched.
    let scenes = prepare(scenes_dir, overrides).map_err(Failure::from)?;
    output::ready_dir(out)?;
    let progress = Progress::new(run_count(&scenes), "runs");
    let on_done = |n: usize, total: usize| progress.done(n, total);
    let on_run = |r: &ReplayRun| write_run(r, out, plots);
    let replay = replay(&ReplayOptions {
        scenes: scenes_dir,
        overrides,
        jobs,
        out: Some(out),
        stop: Some(&interrupt::STOP),
        on_run: &on_run,
        progress: &on_done,
    });
    drop(progress);
    let replay = replay.map_err(Failure::from)?;
    let runs: Vec<RunResult> = replay.runs.iter().map(|r| r.result.clone()).collect();
    if json {
        let obj = replay.to_json(Some(out), overrides);
        println!("{}", serde_json::to_string_pretty(&obj).unwrap_or_default());
    } else {
        let band_mm = scenes
            .first()
            .map_or(f64::NAN, |(_, s)| s.metrics.settling_band_mm);
        if !overrides.is_empty() {
            let list: Vec<String> = overrides.iter().map(ToString::to_string).collect();
            println!(
                "The paper's lab with --set {}: not the default twin.\n",
                list.join(", ")
            );
        }
        print_tables(&runs, band_mm);
        print_verdicts(&replay.verdicts);
        print_ledger(&replay.ledger);
        let sc = &replay.scores;
        println!(
            "\nAgainst the paper: Spearman ρ of Table 3's ISE sums {}, settling pattern {} of {} (both axes right), claims {} of {}",
            match sc.spearman {
                Ok(r) => format!("{r:.2}"),
                Err(why) => format!("undefined ({})", why.as_str()),
            },
            sc.pattern_right,
            sc.pattern_of,
            sc.claims_hold,
            replay.verdicts.len()
        );
        let hold = |signal: bool| {
            let of = replay.ledger.iter().filter(|e| !signal || e.signal);
            let n = of.clone().count();
            (of.filter(|e| e.holds).count(), n)
        };
        let ((all, of), (sig, sig_of)) = (hold(false), hold(true));
        println!("The ledger: {all} of {of} claims hold; signal claims {sig} of {sig_of}");
        println!(
            "\nrecordings: {}/figNN_<name>.rrd (open with `rerun FILE`), tables: .csv",
            out.display()
        );
    }
    Ok(())
}

/// Writes one finished figure's recording, table and (asked for) picture.
fn write_run(r: &ReplayRun, out: &Path, plots: bool) -> Result<(), LabError> {
    let rrd = out.join(format!("{}.rrd", r.stem));
    let csv = out.join(format!("{}.csv", r.stem));
    ballplate_record::write_run_files(&r.scene, &r.result, Some(&rrd), Some(&csv))
        .map_err(|e| LabError::other(e.to_string()))?;
    if plots {
        // Drawn from the CSV just written: the picture shows exactly what the table holds.
        ballplate_plot::plot_runs(&[&csv], &out.join(format!("{}.png", r.stem)))
            .map_err(|e| LabError::other(e.to_string()))?;
    }
    Ok(())
}

fn cell(v: Option<f64>, prec: usize) -> String {
    v.map_or("–".into(), |v| format!("{v:.prec$}"))
}

fn print_tables(runs: &[RunResult], band_mm: f64) {
    println!("Table 3 — ISE (squared error in cm, summed per 50 ms sample)");
    println!(
        "{:<8} | {:>9} {:>9} {:>9} | {:>9} {:>9} {:>9} | {:>7}",
        "", "twin x", "twin y", "twin sum", "paper x", "paper y", "paper sum", "ratio"
    );
    for r in runs {
        let m = &r.metrics;
        let p = paper::row(&r.controller);
        let psum = p.map(|p| p.ise[0] + p.ise[1]);
        let sum = m.ise.x + m.ise.y;
        println!(
            "{:<8} | {:>9.1} {:>9.1} {:>9.1} | {:>9} {:>9} {:>9} | {:>7}",
            r.controller.to_uppercase(),
            m.ise.x,
            m.ise.y,
            sum,
            cell(p.map(|p| p.ise[0]), 1),
            cell(p.map(|p| p.ise[1]), 1),
            cell(psum, 1),
            cell(psum.map(|ps| sum / ps), 2),
        );
    }
    println!("\nTable 4 — settling times, s (band ±{band_mm} mm; – = impossible to determine)");
    println!(
        "{:<8} | {:>6} {:>6} {:>6} {:>6} | {:>6} {:>6} {:>6} {:>6}",
        "", "Tx avg", "Tx max", "Ty avg", "Ty max", "Tx avg", "Tx max", "Ty avg", "Ty max"
    );
    println!("{:<8} | {:^27} | {:^27}", "", "twin", "paper");
    for r in runs {
        let m = &r.metrics;
        let p: Option<&PaperRow> = paper::row(&r.controller);
        let ps = p.and_then(|p| p.settling);
        println!(
            "{:<8} | {:>6} {:>6} {:>6} {:>6} | {:>6} {:>6} {:>6} {:>6}",
            r.controller.to_uppercase(),
            cell(m.settling_s.x.map(|s| s.avg), 2),
            cell(m.settling_s.x.map(|s| s.max), 2),
            cell(m.settling_s.y.map(|s| s.avg), 2),
            cell(m.settling_s.y.map(|s| s.max), 2),
            cell(ps.map(|s| s[0]), 2),
            cell(ps.map(|s| s[1]), 2),
            cell(ps.map(|s| s[2]), 2),
            cell(ps.map(|s| s[3]), 2),
        );
    }
    println!(
        "\nAlso measured (settled RMS Δu: the arms' per-period change while the true ball is inside the ±{band_mm} mm band)"
    );
    println!(
        "{:<8} | {:>10} {:>10} | {:>14} {:>6} | {:>8} {:>9} | {:>9} {:>9} | {:>8}",
        "",
        "overshoot x",
        "y %",
        "settled RMS Δu x",
        "y °",
        "stalls",
        "stalled s",
        "dropouts",
        "rejected",
        "end"
    );
    for r in runs {
        let m = &r.metrics;
        println!(
            "{:<8} | {:>11.1} {:>10.1} | {:>16} {:>6} | {:>8} {:>9.1} | {:>9} {:>9} | {:>8}",
            r.controller.to_uppercase(),
            m.overshoot_pct.x,
            m.overshoot_pct.y,
            cell(m.settled_rms_du_deg.x, 2),
            cell(m.settled_rms_du_deg.y, 2),
            m.stalls,
            m.stalled_s,
            m.panel_dropouts,
            m.rejected_samples,
            r.end.as_str()
        );
    }
    if let Some(m) = runs
        .iter()
        .find(|r| r.controller == "mpc3")
        .map(|r| &r.metrics)
    {
        println!(
            "MPC3: settled RMS Δu {} / {} °, overshoot {:.1} / {:.1} % (§5: \"no oscillations and no overshoot\")",
            cell(m.settled_rms_du_deg.x, 2),
            cell(m.settled_rms_du_deg.y, 2),
            m.overshoot_pct.x,
            m.overshoot_pct.y
        );
    }
}

fn print_verdicts(v: &[Verdict]) {
    println!("\nDoes the twin show what the paper describes?");
    for v in v {
        println!(
            "  {} {:<5} {} — {}",
            if v.holds { "yes" } else { "NO " },
            v.controller.to_uppercase(),
            v.claim,
            v.measured
        );
    }
}

fn print_ledger(ledger: &[Entry]) {
    println!(
        "\nThe paper's ledger: every statement about behaviour, checked (* = signal claim, what a plant model must never break)"
    );
    for e in ledger {
        println!(
            "  {} {}{:<22} {:<15} {}",
            if e.holds { "yes" } else { "NO " },
            if e.signal { '*' } else { ' ' },
            e.section,
            e.controller,
            e.claim
        );
        println!("        measured:  {} — {}", e.measured, e.metric);
        println!("        threshold: {}", e.threshold);
    }
}
