//! The run as a Rerun recording (`rerun out.rrd`), written headless.
//!
//! Layout of the entity tree:
//!
//! - `world/…` the 3D scene in metres, z up: `plate` (box, real tilt), `servo_arm_x`,
//!   `servo_arm_y` (arm and push rod as a polyline), `ball` (sphere, true pose), `ball_path`
//!   (the ball's whole path, drawn at every time), `setpoint` and `measured` (markers on the
//!   plate's surface).
//! - `plots/…` the paper's figures: `x/{setpoint,true,panel,filtered,kalman}` and the same for
//!   `y`, in mm; `u1/{commanded,actual}`, `u2/…` in degrees; `normal_force` (N), `dropouts`,
//!   `rejected`, `stalled`; `fault` (1 while an injected fault acts), `ball_lost` (1 while the
//!   tick levels the plate for a ball it lost) and `dead_axis` (axes flagged dead, 0-2).
//! - `faults` a text log: each change of the injected faults acting, and `faults/controller`
//!   each change of the tick's supervision flags, at the time it happens.
//!
//! The recording's `run` properties name the scene, controller and seed and hold the scene as
//! run (`scene_toml`: every default spelled out, overrides applied), so a file says on its own
//! what produced it.
//!
//! Every series is on the `sim_time` timeline (seconds of simulated time), one row per control
//! period. A missing value (NaN panel reading) becomes an empty row, which Rerun draws as a gap.
//!
//! The recording is built in memory and encoded by Rerun's own encoder, then written through
//! `<path>.partial` and renamed ([`stream_rrd`] sends the same recording to a viewer too). Rerun's file sink would encode on a background thread that only
//! logs its errors; this way every failure reaches the caller and no half-written file is left.

use std::path::Path;

use ballplate_control::LoopFlags;
use ballplate_lab::faults::FaultSet;
use ballplate_lab::trace::TraceRow;
use ballplate_twin::StepSample;
use rerun::components::{FillMode, InterpolationMode, MarkerShape, Text, TextLogLevel};
use rerun::{
    AnyValues, Boxes3D, Color, Ellipsoids3D, LineStrips3D, Points3D, RecordingStream,
    RecordingStreamBuilder, RecordingStreamResult, Scalars, SeriesLines, SeriesPoints, TextLog,
    TimeColumn, ViewCoordinates,
};

use crate::RecordError;
use crate::geometry::{RunMeta, plate_rotation};
use crate::live::{Live, LiveError, Stream, Watched};
use ballplate_lab::files::write_atomically;

/// Application id of every ballplate recording; the viewer keys blueprints on it.
pub const APPLICATION_ID: &str = "ballplate";

/// The timeline every series is on, seconds of simulated time.
pub const SIM_TIME: &str = "sim_time";

const MM: f64 = 1000.0;

/// Height of the plate markers above the surface, so they are not hidden inside the plate, m.
const MARKER_LIFT_M: f64 = 0.001;

/// Writes the run as a `.rrd` recording with a blueprint to `path` (through `<path>.partial`,
/// renamed when complete).
pub fn write_rrd(path: &Path, meta: &RunMeta, rows: &[TraceRow]) -> Result<(), RecordError> {
    write_rrd_with_steps(path, meta, rows, &[])
}

/// [`write_rrd`] with every physics step of the run besides (`crate::high_rate`).
pub fn write_rrd_with_steps(
    path: &Path,
    meta: &RunMeta,
    rows: &[TraceRow],
    steps: &[StepSample],
) -> Result<(), RecordError> {
    check_times(path, rows)?;
    let bytes = encode(meta, rows, steps).map_err(|e| RecordError::write_rrd(path, e))?;
    write_atomically(path, &bytes).map_err(|e| RecordError::write_rrd(path, e))
}

/// Streams the run to the viewer of `live` and, when `path` is given, writes the same
/// recording there as [`write_rrd_with_steps`] does (both sinks at once, `crate::live`).
/// What comes back keeps a `--serve` server serving until it is dropped.
pub fn stream_rrd(
    path: Option<&Path>,
    meta: &RunMeta,
    rows: &[TraceRow],
    steps: &[StepSample],
    live: &Live,
) -> Result<Watched, RecordError> {
    let on_path = |e: String| match path {
        Some(p) => RecordError::write_rrd(p, e),
        None => RecordError::Live(LiveError {
            input: false,
            message: e,
        }),
    };
    if let Some(p) = path {
        check_times(p, rows)?;
    }
    let stream = Stream::open(builder(meta), live, path.is_some()).map_err(RecordError::Live)?;
    log_all(&stream.rec, meta, rows, steps).map_err(on_path)?;
    stream.flush().map_err(RecordError::Live)?;
    if let (Some(p), Some(storage)) = (path, &stream.storage) {
        let bytes = storage
            .drain_as_bytes()
            .map_err(|e| RecordError::write_rrd(p, format!("cannot encode the recording: {e}")))?;
        write_atomically(p, &bytes).map_err(|e| RecordError::write_rrd(p, e))?;
    }
    Ok(stream.into_watched())
}

/// Refuses a trace with a time Rerun cannot place.
fn check_times(path: &Path, rows: &[TraceRow]) -> Result<(), RecordError> {
    match rows.iter().enumerate().find(|(_, r)| !r.t.is_finite()) {
        Some((i, r)) => Err(RecordError::write_rrd(
            path,
            format!("trace row {i} has the non-finite time {}", r.t),
        )),
        None => Ok(()),
    }
}

/// The recording's builder: its application id and name.
fn builder(meta: &RunMeta) -> RecordingStreamBuilder {
    RecordingStreamBuilder::new(APPLICATION_ID)
        // The caller asked for a file: the RERUN=off environment switch must not drop it.
        .enabled(true)
        .recording_name(format!("{} ({})", meta.scene_name, meta.controller))
}

/// The recording's bytes, as Rerun encodes them.
fn encode(meta: &RunMeta, rows: &[TraceRow], steps: &[StepSample]) -> Result<Vec<u8>, String> {
    let (rec, storage) = builder(meta)
        .memory()
        .map_err(|e| format!("cannot start the recording: {e}"))?;
    log_all(&rec, meta, rows, steps)?;
    rec.flush_blocking()
        .map_err(|e| format!("cannot flush the recording: {e}"))?;
    storage
        .drain_as_bytes()
        .map_err(|e| format!("cannot encode the recording: {e}"))
}

/// Logs the whole run into `rec`: the blueprint, the series and the physics steps.
fn log_all(
    rec: &RecordingStream,
    meta: &RunMeta,
    rows: &[TraceRow],
    steps: &[StepSample],
) -> Result<(), String> {
    crate::blueprint::send(rec, meta, rows)
        .map_err(|e| format!("cannot lay out the viewer: {e}"))?;
    log_run(rec, meta, rows)
        .and_then(|()| crate::high_rate::log_steps(rec, steps))
        .map_err(|e| format!("cannot log the run: {e}"))
}

fn log_run(rec: &RecordingStream, meta: &RunMeta, rows: &[TraceRow]) -> RecordingStreamResult<()> {
    log_static(rec, meta)?;
    if rows.is_empty() {
        return Ok(());
    }
    let times = TimeColumn::new_duration_secs(SIM_TIME, rows.iter().map(|r| r.t));
    log_world(rec, meta, rows, &times)?;
    log_plots(rec, rows, &times)?;
    log_fault_events(rec, rows)
}

/// The text log of faults and supervision flags: one entry per change.
fn log_fault_events(rec: &RecordingStream, rows: &[TraceRow]) -> RecordingStreamResult<()> {
    let (mut fault, mut flags) = (FaultSet::default(), LoopFlags::default());
    for r in rows {
        if r.fault != fault {
            let text = if r.fault.is_empty() {
                format!("faults over (were {})", fault.label())
            } else {
                format!("faults acting: {}", r.fault.label())
            };
            rec.set_duration_secs(SIM_TIME, r.t);
            rec.log("faults", &TextLog::new(text).with_level(TextLogLevel::WARN))?;
            fault = r.fault;
        }
        if r.flags != flags {
            let mut said = Vec::new();
            if r.flags.ball_lost {
                said.push("ball lost: levelling the plate".to_string());
            }
            for (axis, name) in ["x", "y"].into_iter().enumerate() {
                if r.flags.dead_axis[axis] {
                    said.push(format!("{name} axis dead: levelled, its readings ignored"));
                }
            }
            let text = if said.is_empty() {
                "controller: all clear".to_string()
            } else {
                format!("controller: {}", said.join("; "))
            };
            rec.set_duration_secs(SIM_TIME, r.t);
            rec.log(
                "faults/controller",
                &TextLog::new(text).with_level(TextLogLevel::WARN),
            )?;
            flags = r.flags;
        }
    }
    rec.reset_time();
    Ok(())
}

/// Run facts, axes and styling: logged once, valid at every time.
fn log_static(rec: &RecordingStream, meta: &RunMeta) -> RecordingStreamResult<()> {
    let g = &meta.geometry;
    let text = |v: String| [Text::from(v)];
    rec.send_property(
        "run",
        &AnyValues::default()
            .with_component::<Text>("scene", text(meta.scene_name.clone()))
            .with_component::<Text>("controller", text(meta.controller.clone()))
            // Text, because a u64 seed does not fit a float exactly.
            .with_component::<Text>("seed", text(meta.seed.to_string()))
            .with_component::<Text>("geometry", text(format!("{g:?}")))
            .with_component::<Text>("scene_toml", text(meta.scene_toml.clone())),
    )?;

    rec.log_static("world", &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    rec.log_static(
        "world/plate",
        &Boxes3D::update_fields()
            .with_colors([Color::from_unmultiplied_rgba(150, 160, 175, 200)])
            .with_fill_mode(FillMode::Solid),
    )?;
    rec.log_static(
        "world/ball",
        &Ellipsoids3D::update_fields()
            .with_colors([Color::from_rgb(200, 200, 210)])
            // A wireframe shows the ball rolling, a plain sphere would not.
            .with_fill_mode(FillMode::TransparentFillMajorWireframe),
    )?;
    for (path, rgb) in [("world/servo_arm_x", RED), ("world/servo_arm_y", GREEN)] {
        rec.log_static(
            path,
            &LineStrips3D::update_fields()
                .with_colors([color(rgb)])
                .with_radii([0.002_f32]),
        )?;
    }
    rec.log_static(
        "world/setpoint",
        &Points3D::update_fields()
            .with_colors([color(BLACK)])
            .with_radii([0.004_f32]),
    )?;
    rec.log_static(
        "world/measured",
        &Points3D::update_fields()
            .with_colors([color(ORANGE)])
            .with_radii([0.003_f32]),
    )?;

    for axis in ["x", "y"] {
        // The set-point is piecewise constant: drawn as steps, not ramps.
        rec.log_static(
            format!("plots/{axis}/setpoint"),
            &series_line("set-point", BLACK, 1.5)
                .with_interpolation_mode(InterpolationMode::StepAfter),
        )?;
        line(rec, &format!("plots/{axis}/true"), "true", BLUE, 2.0)?;
        rec.log_static(
            format!("plots/{axis}/panel"),
            &SeriesPoints::new()
                .with_names(["panel (raw)"])
                .with_colors([color(GREY)])
                .with_markers([MarkerShape::Circle])
                .with_marker_sizes([1.5_f32]),
        )?;
        line(
            rec,
            &format!("plots/{axis}/filtered"),
            "filtered",
            ORANGE,
            1.0,
        )?;
        line(rec, &format!("plots/{axis}/kalman"), "Kalman", GREEN, 1.5)?;
    }
    for u in ["u1", "u2"] {
        line(rec, &format!("plots/{u}/commanded"), "commanded", RED, 1.5)?;
        line(rec, &format!("plots/{u}/actual"), "actual", BLUE, 1.5)?;
    }
    line(rec, "plots/normal_force", "normal force", BLUE, 1.5)?;
    line(rec, "plots/dropouts", "dropouts / period", RED, 1.0)?;
    line(rec, "plots/rejected", "rejected / period", ORANGE, 1.0)?;
    line(rec, "plots/stalled", "stalled (0/1)", BLACK, 1.0)?;
    line(rec, "plots/fault", "fault acting (0/1)", PURPLE, 1.5)?;
    line(rec, "plots/ball_lost", "ball lost (0/1)", GREEN, 1.0)?;
    line(rec, "plots/dead_axis", "dead axes (0-2)", BLUE, 1.0)
}

type Rgb = [u8; 3];
const BLACK: Rgb = [30, 30, 30];
const BLUE: Rgb = [30, 100, 220];
const GREY: Rgb = [150, 150, 150];
const ORANGE: Rgb = [240, 140, 20];
const GREEN: Rgb = [40, 160, 70];
const RED: Rgb = [210, 40, 40];
const PURPLE: Rgb = [140, 60, 170];

fn color([r, g, b]: Rgb) -> Color {
    Color::from_rgb(r, g, b)
}

fn series_line(name: &str, rgb: Rgb, width: f32) -> SeriesLines {
    SeriesLines::new()
        .with_names([name])
        .with_colors([color(rgb)])
        .with_widths([width])
}

fn line(
    rec: &RecordingStream,
    path: &str,
    name: &str,
    rgb: Rgb,
    width: f32,
) -> RecordingStreamResult<()> {
    rec.log_static(path, &series_line(name, rgb, width))
}

fn to_f32<const N: usize>(v: [f64; N]) -> [f32; N] {
    v.map(|c| c as f32)
}

/// A unit quaternion, or the identity when the trace holds none (e.g. a zeroed row).
fn unit_quat(q: [f64; 4]) -> [f32; 4] {
    let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    if n.is_finite() && n > 1e-9 {
        to_f32(q.map(|c| c / n))
    } else {
        [0.0, 0.0, 0.0, 1.0]
    }
}

fn log_world(
    rec: &RecordingStream,
    meta: &RunMeta,
    rows: &[TraceRow],
    times: &TimeColumn,
) -> RecordingStreamResult<()> {
    let g = &meta.geometry;
    let quats: Vec<[f64; 4]> = rows.iter().map(|r| plate_rotation(r.plate_tilt)).collect();
    let half = to_f32([
        g.plate_size_m[0] / 2.0,
        g.plate_size_m[1] / 2.0,
        g.plate_thickness_m / 2.0,
    ]);

    rec.send_columns(
        "world/plate",
        [times.clone()],
        Boxes3D::from_centers_and_half_sizes(
            quats.iter().map(|&q| to_f32(g.plate_center_world(q))),
            std::iter::repeat_n(half, rows.len()),
        )
        .with_quaternions(
            quats
                .iter()
                .map(|&q| rerun::Quaternion::from_xyzw(to_f32(q))),
        )
        .columns_of_unit_batches()?,
    )?;

    let r = g.ball_radius_m as f32;
    rec.send_columns(
        "world/ball",
        [times.clone()],
        Ellipsoids3D::from_centers_and_half_sizes(
            rows.iter().map(|row| to_f32(row.ball_world)),
            std::iter::repeat_n([r, r, r], rows.len()),
        )
        .with_quaternions(
            rows.iter()
                .map(|row| rerun::Quaternion::from_xyzw(unit_quat(row.ball_rotation))),
        )
        .columns_of_unit_batches()?,
    )?;

    // Where the ball went, visible from the first frame on.
    let path: Vec<[f32; 3]> = rows
        .iter()
        .map(|row| to_f32(row.ball_world))
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .collect();
    rec.log_static(
        "world/ball_path",
        &LineStrips3D::new([path])
            .with_colors([Color::from_unmultiplied_rgba(30, 100, 220, 160)])
            .with_radii([0.0008_f32]),
    )?;

    for (axis, path) in [(0, "world/servo_arm_x"), (1, "world/servo_arm_y")] {
        let strips = rows.iter().zip(&quats).map(|(row, &q)| {
            let angle = if row.u_actual[axis].is_finite() {
                row.u_actual[axis]
            } else {
                0.0
            };
            g.servo_linkage(axis, angle, q).map(to_f32)
        });
        rec.send_columns(
            path,
            [times.clone()],
            LineStrips3D::new(strips).columns_of_unit_batches()?,
        )?;
    }

    let on_plate = |p: [f64; 2], q: [f64; 4]| {
        (p[0].is_finite() && p[1].is_finite())
            .then(|| to_f32(g.plate_to_world(q, [p[0], p[1], MARKER_LIFT_M])))
    };
    markers(
        rec,
        "world/setpoint",
        times,
        rows.iter()
            .zip(&quats)
            .map(|(row, &q)| on_plate(row.setpoint, q)),
    )?;
    markers(
        rec,
        "world/measured",
        times,
        rows.iter()
            .zip(&quats)
            .map(|(row, &q)| on_plate(row.filtered_pos, q)),
    )
}

/// One point per row, or an empty row where there is no position.
fn markers(
    rec: &RecordingStream,
    path: &str,
    times: &TimeColumn,
    points: impl Iterator<Item = Option<[f32; 3]>>,
) -> RecordingStreamResult<()> {
    let points: Vec<Option<[f32; 3]>> = points.collect();
    let lengths: Vec<usize> = points.iter().map(|p| usize::from(p.is_some())).collect();
    rec.send_columns(
        path,
        [times.clone()],
        Points3D::new(points.into_iter().flatten()).columns(lengths)?,
    )
}

/// One scalar per row, or an empty row (a gap in the plot) where the value is not finite.
fn scalars(
    rec: &RecordingStream,
    path: &str,
    times: &TimeColumn,
    values: impl Iterator<Item = f64>,
) -> RecordingStreamResult<()> {
    let values: Vec<f64> = values.collect();
    let lengths: Vec<usize> = values.iter().map(|v| usize::from(v.is_finite())).collect();
    rec.send_columns(
        path,
        [times.clone()],
        Scalars::new(values.into_iter().filter(|v| v.is_finite())).columns(lengths)?,
    )
}

fn log_plots(
    rec: &RecordingStream,
    rows: &[TraceRow],
    times: &TimeColumn,
) -> RecordingStreamResult<()> {
    for (i, axis) in ["x", "y"].into_iter().enumerate() {
        let p = |name: &str| format!("plots/{axis}/{name}");
        let it = rows.iter();
        scalars(
            rec,
            &p("setpoint"),
            times,
            it.clone().map(|r| r.setpoint[i] * MM),
        )?;
        scalars(
            rec,
            &p("true"),
            times,
            it.clone().map(|r| r.true_pos[i] * MM),
        )?;
        scalars(
            rec,
            &p("panel"),
            times,
            it.clone().map(|r| r.panel_pos[i] * MM),
        )?;
        scalars(
            rec,
            &p("filtered"),
            times,
            it.clone().map(|r| r.filtered_pos[i] * MM),
        )?;
        // Kalman state is [x, ẋ, y, ẏ].
        scalars(rec, &p("kalman"), times, it.map(|r| r.kalman[2 * i] * MM))?;
    }
    for (i, u) in ["u1", "u2"].into_iter().enumerate() {
        let p = |name: &str| format!("plots/{u}/{name}");
        scalars(
            rec,
            &p("commanded"),
            times,
            rows.iter().map(|r| r.u_cmd[i].to_degrees()),
        )?;
        scalars(
            rec,
            &p("actual"),
            times,
            rows.iter().map(|r| r.u_actual[i].to_degrees()),
        )?;
    }
    scalars(
        rec,
        "plots/normal_force",
        times,
        rows.iter().map(|r| r.normal_force),
    )?;
    scalars(
        rec,
        "plots/dropouts",
        times,
        rows.iter().map(|r| f64::from(r.dropouts)),
    )?;
    scalars(
        rec,
        "plots/rejected",
        times,
        rows.iter().map(|r| f64::from(r.rejected)),
    )?;
    scalars(
        rec,
        "plots/stalled",
        times,
        rows.iter().map(|r| f64::from(u8::from(r.stalled))),
    )?;
    scalars(
        rec,
        "plots/fault",
        times,
        rows.iter()
            .map(|r| f64::from(u8::from(!r.fault.is_empty()))),
    )?;
    scalars(
        rec,
        "plots/ball_lost",
        times,
        rows.iter().map(|r| f64::from(u8::from(r.flags.ball_lost))),
    )?;
    scalars(
        rec,
        "plots/dead_axis",
        times,
        rows.iter()
            .map(|r| f64::from(u8::from(r.flags.dead_axis[0]) + u8::from(r.flags.dead_axis[1]))),
    )
}
