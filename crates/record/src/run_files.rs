//! A finished run's files: the `.rrd` recording and the CSV table, as `ballplate run` writes
//! them, for every shell (the command line, a user's own controller, the Python package).

use crate::geometry::{Geometry, RunMeta};
use crate::live::{Live, Watched};
use crate::{RecordError, stream_rrd, write_csv, write_rrd_with_steps};
use ballplate_lab::{RunResult, Scene};
use std::path::Path;

impl RunMeta {
    /// What the recording says about the run of `scene` that gave `result`: its names, seed,
    /// the scene as it ran (every default spelled out) and the plant's geometry.
    pub fn of_run(scene: &Scene, result: &RunResult) -> Result<RunMeta, String> {
        let p = &scene.plant;
        Ok(RunMeta {
            scene_name: result.scene.clone(),
            controller: result.controller.clone(),
            seed: result.seed,
            scene_toml: scene.to_toml().map_err(|e| e.0)?,
            geometry: Geometry {
                plate_size_m: [p.plate.width_m, p.plate.height_m],
                plate_thickness_m: p.plate.thickness_m,
                ball_radius_m: p.ball.radius_m(),
                arm_length_m: p.linkage.arm_m,
                rod_attach_m: [p.linkage.rod_x_m, p.linkage.rod_y_m],
                ..Geometry::default()
            },
        })
    }
}

/// Writes the run's recording to `rrd` and its table to `csv`, each when given (each through
/// `<path>.partial`, renamed when complete).
pub fn write_run_files(
    scene: &Scene,
    result: &RunResult,
    rrd: Option<&Path>,
    csv: Option<&Path>,
) -> Result<(), RecordError> {
    if let Some(p) = rrd {
        let meta = RunMeta::of_run(scene, result).map_err(|e| RecordError::write_rrd(p, e))?;
        write_rrd_with_steps(p, &meta, &result.trace, &result.steps)?;
    }
    if let Some(p) = csv {
        write_csv(p, &result.trace)?;
    }
    Ok(())
}

/// [`write_run_files`] while the run's recording goes to the viewer of `live` as well (the
/// recording file, when given, holds the same data as without `live`). The viewer is reached
/// first, then the table is written; what comes back keeps a `--serve` server serving until it
/// is dropped.
pub fn write_run_files_live(
    scene: &Scene,
    result: &RunResult,
    rrd: Option<&Path>,
    csv: Option<&Path>,
    live: &Live,
) -> Result<Watched, RecordError> {
    let meta = RunMeta::of_run(scene, result).map_err(|e| match rrd {
        Some(p) => RecordError::write_rrd(p, e),
        None => RecordError::Live(crate::LiveError {
            input: false,
            message: e,
        }),
    })?;
    let watched = stream_rrd(rrd, &meta, &result.trace, &result.steps, live)?;
    if let Some(p) = csv {
        write_csv(p, &result.trace)?;
    }
    Ok(watched)
}
