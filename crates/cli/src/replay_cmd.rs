//! `ballplate replay [--out DIR] [--json] [--set KEY=VALUE]...`: every paper figure scene on
//! the twin, Tables 3 and 4 side by side with the paper, and a verdict per figure. `--set`
//! replays the paper on a variant of the shared lab (another rolling resistance, servo, panel
//! or metric band), the same change in every scene. Stopped by Ctrl-C or SIGTERM, it keeps
//! the scenes already written and says which in one line (`interrupt.rs`).

use crate::paper::{self, PaperRow};
use crate::run_cmd::{run_json, write_outputs};
use crate::{Failure, interrupt, output, parallel};
use ballplate_lab::metrics::Metrics;
use ballplate_lab::overrides::{Override, load_scene, parse_scene};
use ballplate_lab::verdict::{Verdict, verdicts};
use ballplate_lab::{Backend, End, RunOptions, RunResult, Scene};
use serde_json::json;
use std::path::{Path, PathBuf};

pub fn run(
    out: &Path,
    json: bool,
    scenes_dir: Option<&Path>,
    jobs: Option<usize>,
    plots: bool,
    overrides: &[Override],
) -> Result<(), Failure> {
    if let Some(o) = overrides
        .iter()
        .find(|o| o.key == "controller" || o.key.starts_with("controller."))
    {
        return Err(Failure::input(format!(
            "--set {o}: replay runs each figure with its own controller; change controllers with `ballplate run`"
        )));
    }
    let scenes = load_scenes(scenes_dir, overrides)?;
    output::ready_dir(out)?;
    let results = parallel::map_until_stop(&scenes, jobs, "scenes", |(stem, scene)| {
        run_one(stem, scene, out, plots)
    })?;
    let mut runs = Vec::new();
    let (mut kept, mut cut, mut not_started) = (Vec::new(), Vec::new(), Vec::new());
    for ((stem, _), r) in scenes.iter().zip(results) {
        match r {
            None => not_started.push(stem.as_str()),
            Some(r) => match r? {
                Some(r) => {
                    kept.push(stem.as_str());
                    runs.push(r);
                }
                None => cut.push(stem.as_str()),
            },
        }
    }
    if !cut.is_empty() || !not_started.is_empty() {
        let mut m = format!(
            "kept {} of {} scenes in {}",
            kept.len(),
            scenes.len(),
            out.display()
        );
        if !kept.is_empty() {
            m.push_str(&format!(" ({})", kept.join(", ")));
        }
        if !cut.is_empty() {
            m.push_str(&format!("; cut short, not written: {}", cut.join(", ")));
        }
        if !not_started.is_empty() {
            m.push_str(&format!("; not started: {}", not_started.join(", ")));
        }
        return Err(interrupt::failure(m));
    }

    let named: Vec<(String, Metrics)> = runs
        .iter()
        .map(|r| (r.controller.clone(), r.metrics.clone()))
        .collect();
    let verdicts = verdicts(&named);
    let sc = scores(&runs, &verdicts);
    if json {
        let obj = json!({
            "out": out.display().to_string(),
            "runs": runs.iter().map(run_json).collect::<Vec<_>>(),
            "paper": paper::TABLES.iter().map(|p| json!({
                "controller": p.controller,
                "ise": {"x": p.ise[0], "y": p.ise[1]},
                "settling_s": p.settling.map(|s| json!({"x": {"avg": s[0], "max": s[1]}, "y": {"avg": s[2], "max": s[3]}})),
            })).collect::<Vec<_>>(),
            "verdicts": verdicts,
            "scores": {
                "spearman_ise": sc.spearman,
                "settling_pattern": {"right": sc.pattern_right, "of": sc.pattern_of},
                "claims": {"hold": sc.claims_hold, "of": verdicts.len()},
            },
            "overrides": overrides.iter().map(ToString::to_string).collect::<Vec<_>>(),
        });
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
        print_verdicts(&verdicts);
        println!(
            "\nAgainst the paper: Spearman ρ of Table 3's ISE sums {}, settling pattern {} of {} (both axes right), claims {} of {}",
            sc.spearman.map_or("–".into(), |r| format!("{r:.2}")),
            sc.pattern_right,
            sc.pattern_of,
            sc.claims_hold,
            verdicts.len()
        );
        println!(
            "\nrecordings: {}/figNN_<name>.rrd (open with `rerun FILE`), tables: .csv",
            out.display()
        );
    }
    Ok(())
}

/// How the replay compares with the paper as a whole.
struct Scores {
    /// Spearman's ρ between the paper's and the twin's ISE sums (Table 3).
    spearman: Option<f64>,
    /// Controllers whose settles / never-settles matches Table 4 on both axes.
    pattern_right: usize,
    pattern_of: usize,
    claims_hold: usize,
}

fn scores(runs: &[RunResult], verdicts: &[Verdict]) -> Scores {
    let mut paper_sum = Vec::new();
    let mut twin_sum = Vec::new();
    let (mut right, mut of) = (0, 0);
    for r in runs {
        if let Some(p) = paper::row(&r.controller) {
            let m = &r.metrics;
            paper_sum.push(p.ise[0] + p.ise[1]);
            twin_sum.push(m.ise.x + m.ise.y);
            let settles = p.settling.is_some();
            of += 1;
            right += usize::from(
                m.settling_s.x.is_some() == settles && m.settling_s.y.is_some() == settles,
            );
        }
    }
    Scores {
        spearman: ballplate_lab::calibrate::report::spearman(&paper_sum, &twin_sum),
        pattern_right: right,
        pattern_of: of,
        claims_hold: verdicts.iter().filter(|v| v.holds).count(),
    }
}

/// Runs one scene and writes its files; `None` when a stop cut the run short (nothing written:
/// a cut run's files would look like a whole run's).
fn run_one(
    stem: &str,
    scene: &Scene,
    out: &Path,
    plots: bool,
) -> Result<Option<RunResult>, Failure> {
    let options = RunOptions {
        stop: Some(&interrupt::STOP),
        ..RunOptions::default()
    };
    let r = ballplate_lab::run_with(scene, None, Backend::Sil, options)
        .map_err(|e| Failure::input(format!("{stem}: {e}")))?;
    if r.end == End::Interrupted {
        return Ok(None);
    }
    // A finished run is written whole, even if a stop comes meanwhile: it takes milliseconds.
    let rrd = out.join(format!("{stem}.rrd"));
    let csv = out.join(format!("{stem}.csv"));
    write_outputs(scene, &r, Some(&rrd), Some(&csv))?;
    if plots {
        // Drawn from the CSV just written: the picture shows exactly what the table holds.
        ballplate_plot::plot_runs(&[&csv], &out.join(format!("{stem}.png")))
            .map_err(|e| Failure::other(e.to_string()))?;
    }
    Ok(Some(r))
}

/// The paper scenes, from `dir` or the built-in copies, in figure order.
fn load_scenes(
    dir: Option<&Path>,
    overrides: &[Override],
) -> Result<Vec<(String, Scene)>, Failure> {
    paper::SCENES
        .iter()
        .map(|(stem, text)| {
            let scene = match dir {
                Some(d) => load_scene(&d.join(format!("{stem}.toml")), overrides),
                None => parse_scene(
                    text,
                    &PathBuf::from(format!("scenes/paper/{stem}.toml")),
                    overrides,
                ),
            }
            .map_err(|e| Failure::input(e.0))?;
            Ok((stem.to_string(), scene))
        })
        .collect()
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
    println!("\nAlso measured");
    println!(
        "{:<8} | {:>10} {:>10} | {:>8} {:>9} | {:>9} {:>9} | {:>8}",
        "", "overshoot x", "y %", "stalls", "stalled s", "dropouts", "rejected", "end"
    );
    for r in runs {
        let m = &r.metrics;
        println!(
            "{:<8} | {:>11.1} {:>10.1} | {:>8} {:>9.1} | {:>9} {:>9} | {:>8}",
            r.controller.to_uppercase(),
            m.overshoot_pct.x,
            m.overshoot_pct.y,
            m.stalls,
            m.stalled_s,
            m.panel_dropouts,
            m.rejected_samples,
            r.end.as_str()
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
