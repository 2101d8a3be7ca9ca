//! The fault table: every fault scene of a folder run once, one row per scene — peak error,
//! recovery time, ball kept, when the tick flagged a dead axis or a lost ball — as a Markdown
//! table, the controllers of each fault side by side.

use crate::error::LabError;
use crate::fault_outcome::{FaultOutcome, fault_outcome, fault_span};
use crate::overrides::{Override, load_scene};
use crate::run_result::{End, RunResult};
use crate::scene::Scene;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One scene's result.
#[derive(Clone, Debug)]
pub struct FaultRow {
    /// The scene file's name.
    pub file: String,
    /// The scene as it ran.
    pub scene: Scene,
    /// The controller's name.
    pub controller: String,
    /// The faults' kinds joined with ` + ` (`none` for a baseline).
    pub fault: String,
    /// The run.
    pub result: RunResult,
    /// How the run came through.
    pub outcome: FaultOutcome,
}

/// Runs every `.toml` scene of `dir` (with `overrides`) on `jobs` threads and returns the rows
/// sorted by fault, then controller. Scenes without faults (baselines) are measured from the
/// earliest fault of the set.
pub fn fault_rows(
    dir: &Path,
    overrides: &[Override],
    jobs: Option<usize>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<FaultRow>, LabError> {
    let files = scene_files(dir)?;
    let scenes: Vec<(PathBuf, Scene)> = files
        .into_iter()
        .map(|p| {
            let s = load_scene(&p, overrides)?;
            Ok((p, s))
        })
        .collect::<Result<_, LabError>>()?;
    let earliest = scenes
        .iter()
        .flat_map(|(_, s)| s.faults.iter().map(|f| f.t_s))
        .fold(f64::INFINITY, f64::min);
    let results =
        crate::parallel::map_until_stop(&scenes, jobs, None, progress, |(path, scene)| {
            crate::runner::run(scene, None).map_err(|e| format!("{}: {e}", path.display()))
        })?;
    let mut rows = Vec::new();
    for ((path, scene), result) in scenes.iter().zip(results) {
        let result = result
            .ok_or_else(|| LabError::other("a fault run did not start"))?
            .map_err(LabError::input)?;
        let faults = scene.resolved_faults().map_err(LabError::input)?;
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
        rows.push(FaultRow {
            file: path
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            scene: scene.clone(),
            controller: result.controller.clone(),
            fault,
            result,
            outcome,
        });
    }
    // Each fault's controllers side by side.
    rows.sort_by(|a, b| (&a.fault, &a.controller).cmp(&(&b.fault, &b.controller)));
    Ok(rows)
}

/// The `.toml` files of `dir`, sorted by name.
fn scene_files(dir: &Path) -> Result<Vec<PathBuf>, LabError> {
    let entries = std::fs::read_dir(dir).map_err(|e| {
        LabError::input(format!(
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
        return Err(LabError::input(format!(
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
pub fn markdown(rows: &[FaultRow]) -> String {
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
