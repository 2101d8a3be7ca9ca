//! High-rate series: the plant at every physics step (1 ms), for bounces and contact
//! chatter that the 20 Hz control series cannot show (`ballplate run --rrd F --rate physics`).
//!
//! Entities, all under `physics/` (the 20 Hz `world/` and `plots/` entities are unchanged):
//!
//! - `physics/ball` the ball's pose as a transform (world frame, m);
//! - `physics/ball/height_mm` the gap between the ball's lowest point and the plate, mm;
//! - `physics/ball/x_mm`, `physics/ball/y_mm` the ball on the plate (plate frame), mm;
//! - `physics/normal_force` the step's normal force, N; `physics/contact` 1 or 0;
//! - `physics/panel/x_counts`, `physics/panel/y_counts` the raw ADC samples (a gap where the
//!   panel read no touch), and `physics/panel/reading` 0 touch, 1 displaced, 2 no touch.
//!
//! Each row is on `sim_time` (the step's end, s, so the series line up with the 20 Hz ones)
//! and on the second timeline `physics_step` (the step's number).

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use ballplate_twin::StepSample;
use ballplate_twin::panel::ReadingKind;
use rerun::external::arrow::array::{Array as _, Float64Array};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::{
    RecordingStream, RecordingStreamResult, Scalars, TimeColumn, TimelineName, Transform3D,
};

use crate::RecordError;
use crate::rrd::SIM_TIME;

/// The second timeline of the high-rate series: the physics step's number.
pub const PHYSICS_STEP: &str = "physics_step";

const MM: f64 = 1000.0;

/// One scalar of a step.
type StepValue = fn(&StepSample) -> f64;

/// Logs every step of `steps` (nothing when empty).
pub fn log_steps(rec: &RecordingStream, steps: &[StepSample]) -> RecordingStreamResult<()> {
    if steps.is_empty() {
        return Ok(());
    }
    let times = [
        TimeColumn::new_duration_secs(SIM_TIME, steps.iter().map(|s| s.t)),
        TimeColumn::new_sequence(
            PHYSICS_STEP,
            (0..steps.len()).map(|i| i64::try_from(i).unwrap_or(i64::MAX)),
        ),
    ];
    rec.send_columns(
        "physics/ball",
        times.clone(),
        Transform3D::update_fields()
            .with_many_translation(steps.iter().map(|s| s.ball_world.map(|c| c as f32)))
            .with_many_quaternion(
                steps
                    .iter()
                    .map(|s| rerun::Quaternion::from_xyzw(s.ball_rotation.map(|c| c as f32))),
            )
            .columns_of_unit_batches()?,
    )?;
    let series: [(&str, StepValue); 8] = [
        ("physics/ball/height_mm", |s| s.height_m * MM),
        ("physics/ball/x_mm", |s| s.ball_plate_pos[0] * MM),
        ("physics/ball/y_mm", |s| s.ball_plate_pos[1] * MM),
        ("physics/normal_force", |s| s.normal_force),
        ("physics/contact", |s| f64::from(u8::from(s.contact))),
        ("physics/panel/x_counts", |s| counts(s, 0)),
        ("physics/panel/y_counts", |s| counts(s, 1)),
        ("physics/panel/reading", |s| reading_code(s.reading)),
    ];
    for (path, value) in &series {
        let values: Vec<f64> = steps.iter().map(value).collect();
        let lengths: Vec<usize> = values.iter().map(|v| usize::from(v.is_finite())).collect();
        rec.send_columns(
            *path,
            times.clone(),
            Scalars::new(values.into_iter().filter(|v| v.is_finite())).columns(lengths)?,
        )?;
    }
    Ok(())
}

/// A raw sample in counts, NaN (a gap) when the panel read no touch.
fn counts(s: &StepSample, axis: usize) -> f64 {
    if s.reading == ReadingKind::NoTouch {
        f64::NAN
    } else {
        f64::from(s.raw[axis])
    }
}

fn reading_code(r: ReadingKind) -> f64 {
    match r {
        ReadingKind::Touch => 0.0,
        ReadingKind::Displaced => 1.0,
        ReadingKind::NoTouch => 2.0,
    }
}

/// The values of the scalar entity `entity` (e.g. `physics/ball/height_mm`) in the
/// recording at `path`, as (`sim_time` s, value) in time order; empty rows are left out.
pub fn read_rrd_scalars(path: &Path, entity: &str) -> Result<Vec<(f64, f64)>, RecordError> {
    let err = |e: String| RecordError::read_rrd(path, e);
    let file = File::open(path).map_err(|e| err(e.to_string()))?;
    let decoder = DecoderApp::decode_eager(BufReader::new(file))
        .map_err(|e| err(format!("not a Rerun recording ({e})")))?;
    let want = entity.trim_start_matches('/');
    let mut out = Vec::new();
    for msg in decoder {
        let LogMsg::ArrowMsg(store_id, arrow_msg) =
            msg.map_err(|e| err(format!("corrupt data ({e})")))?
        else {
            continue;
        };
        if store_id.is_blueprint() {
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow_msg)
            .map_err(|e| err(format!("undecodable chunk ({e})")))?;
        if chunk.entity_path().to_string().trim_start_matches('/') != want {
            continue;
        }
        let Some(times) = chunk.timelines().get(&TimelineName::from(SIM_TIME)) else {
            continue;
        };
        let times = times.times_raw();
        for list in chunk.components().list_arrays() {
            let Some(values) = list.values().as_any().downcast_ref::<Float64Array>() else {
                continue;
            };
            let offsets = list.value_offsets();
            for i in 0..chunk.num_rows() {
                if list.is_valid(i) && list.value_length(i) > 0 {
                    let v = values.value(usize::try_from(offsets[i]).unwrap_or(0));
                    out.push((times[i] as f64 * 1e-9, v));
                }
            }
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(out)
}
