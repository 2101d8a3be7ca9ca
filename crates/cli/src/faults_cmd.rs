//! `ballplate faults [DIR] [--out DIR] [--jobs N]`: runs every scene of a folder of fault
//! scenes (default `scenes/faults`) and prints one Markdown table of how each controller came
//! through: peak error, recovery time, ball kept, and when the tick flagged a dead axis or a
//! lost ball. With `--out`, each run's recording and CSV and the table (`faults.md`) go there.

use crate::Failure;
use crate::output::{ready_dir, write_atomically};
use crate::parallel;
use crate::run_cmd::write_outputs;
use ballplate_lab::faults::{FaultOutcome, fault_outcome, fault_span};
use ballplate_lab::overrides::{Override, load_scene};
use ballplate_lab::{End, RunResult, Scene};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One scene's result.
struct Row {
    file: String,
    controller: String,
    fault: String,
    result: RunResult,
    outcome: FaultOutcome,
}

pub fn run(
    dir: &Path,
    out: Option<&Path>,
    jobs: Option<usize>,
    overrides: &[Override],
) -> Result<(), Failure> {
    let files = scene_files(dir)?;
    let scenes: Vec<(PathBuf, Scene)> = files
        .into_iter()
        .map(|p| {
            let s = load_scene(&p, overrides).map_err(|e| Failure::input(e.0))?;
            Ok((p, s))
        })
        .collect::<Result<_, Failure>>()?;
    // Scenes without faults (baselines) are measured from the earliest fault of the set.
    let earliest = scenes
        .iter()
        .flat_map(|(_, s)| s.faults.iter().map(|f| f.t_s))
        .fold(f64::INFINITY, f64::min);
    if let Some(out) = out {
        ready_dir(out)?;
    }
    let results = parallel::map(&scenes, jobs, "fault runs", |(path, scene)| {
        ballplate_lab::run(scene, None).map_err(|e| format!("{}: {e}", path.display()))
    })?;
    let mut rows = Vec::new();
    for ((path, scene), result) in scenes.iter().zip(results) {
        let result = result.map_err(Failure::input)?;
        let faults = scene.resolved_faults().map_err(Failure::input)?;
        let baseline = earliest.min(scene.duration_s);
        let (start, end) = fault_span(&faults).unwrap_or((baseline, baseline));
        let outcome = fault_outcome(&result.trace, start, end, result.end == End::Completed);
        let fault = if scene.faults.is_empty() {
            "none".to_string()
        } else {
            scene
                .faults
                .iter()
                .map(|f| f.kind.clone())
                .collect::<Vec<_>>()
                .join(" + ")
        };
        if let Some(out) = out {
            let stem = path
                .file_stem()
                .map_or_else(|| scene.name.clone(), |s| s.to_string_lossy().into_owned());
            let rrd = out.join(format!("{stem}.rrd"));
            let csv = out.join(format!("{stem}.csv"));
            write_outputs(scene, &result, Some(&rrd), Some(&csv))?;
        }
        rows.push(Row {
            file: path
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            controller: result.controller.clone(),
            fault,
            result,
            outcome,
        });
    }
    // Each fault's controllers side by side.
    rows.sort_by(|a, b| (&a.fault, &a.controller).cmp(&(&b.fault, &b.controller)));
    let table = markdown(&rows);
    if let Some(out) = out {
        write_atomically(&out.join("faults.md"), table.as_bytes())?;
    }
    print!("{table}");
    Ok(())
}

/// The `.toml` files of `dir`, sorted by name.
fn scene_files(dir: &Path) -> Result<Vec<PathBuf>, Failure> {
    let entries = std::fs::read_dir(dir).map_err(|e| {
        Failure::input(format!(
            "{}: cannot read the scene folder: {e}",
            dir.display()
        ))
    })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(Failure::input(format!(
            "{}: no scene files (*.toml) in the folder",
            dir.display()
        )));
    }
    Ok(files)
}

fn seconds(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |s| format!("{s:.2}"))
}

/// The table, one row per scene.
fn markdown(rows: &[Row]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| fault | controller | peak error, mm | back within, mm | recovery, s | ball | dead axis flagged after, s | ball-lost flag after, s | scene |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let o = &r.outcome;
        let ball = match r.result.end {
            End::Completed => "kept".to_string(),
            End::Interrupted => "interrupted".to_string(),
            End::Plant(e) => format!("lost ({}, {:.2} s)", e.as_str(), r.result.duration_s),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {:.1} | {} | {} | {} | {} | `{}` |",
            r.fault,
            r.controller,
            o.peak_error_mm,
            o.band_mm,
            seconds(o.recovery_s),
            ball,
            seconds(o.dead_axis_flagged_s),
            seconds(o.ball_lost_flagged_s),
            r.file
        );
    }
    s
}
