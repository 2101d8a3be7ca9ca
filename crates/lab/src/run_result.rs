//! What a run produced and how it ended: the trace, the metrics and the counts that
//! `ballplate run --json` prints. Made by the steppable twin ([`crate::session::Twin::result`]),
//! returned by the runner that drives it.

use crate::metrics::Metrics;
use crate::trace::TraceRow;
use ballplate_twin::{RunEnd, StepSample};

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// The run reached the scene's duration.
    Completed,
    /// The plant ended it first (the ball left the plate, …).
    Plant(RunEnd),
    /// Stopped from outside (`RunOptions::stop`) before the scene's duration.
    Interrupted,
}

impl End {
    /// The end's name as `run --json` prints it (`completed`, `ball_left_plate`, …).
    pub fn as_str(&self) -> &'static str {
        match self {
            End::Completed => "completed",
            End::Plant(e) => e.as_str(),
            End::Interrupted => "interrupted",
        }
    }
}

/// Everything a run produced.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// The scene's name.
    pub scene: String,
    /// The controller's name (the preset, or a user's controller's own).
    pub controller: String,
    /// The seed of every random draw of the run.
    pub seed: u64,
    /// How the run ended.
    pub end: End,
    /// Simulated time at the end, s.
    pub duration_s: f64,
    /// One row per control period.
    pub trace: Vec<TraceRow>,
    /// The paper's metrics of the trace, and the rest.
    pub metrics: Metrics,
    /// Physics steps simulated.
    pub physics_steps: u64,
    /// Wall-clock time of the run, s.
    pub wall_s: f64,
    /// Every physics step, when the run was asked to record at the physics rate (else empty).
    pub steps: Vec<StepSample>,
}

impl RunResult {
    /// The object `ballplate run --json` prints: DESIGN.md's contract (`scene`, `controller`,
    /// `end`, `duration_s`, `ise`, `settling_s`, `overshoot_pct`, `stalls`, `panel_dropouts`,
    /// `physics_steps`, `wall_s`) plus the rest of the metrics.
    pub fn to_json(&self) -> serde_json::Value {
        let m = &self.metrics;
        serde_json::json!({
            "scene": self.scene,
            "controller": self.controller,
            "seed": self.seed,
            "end": self.end.as_str(),
            "duration_s": self.duration_s,
            "ise": m.ise,
            "settling_s": m.settling_s,
            "settling_each_s": m.settling_each_s,
            "overshoot_pct": m.overshoot_pct,
            "steady_error_mm": m.steady_error_mm,
            "stalls": m.stalls,
            "stalled_s": m.stalled_s,
            "panel_dropouts": m.panel_dropouts,
            "rejected_samples": m.rejected_samples,
            "control_effort_deg": m.control_effort_deg,
            "envelope_ratio": m.envelope_ratio,
            "rms_du_deg": m.rms_du_deg,
            "settled_rms_du_deg": m.settled_rms_du_deg,
            "settled_rms_speed_mm_s": m.settled_rms_speed_mm_s,
            "filtered_roughness_mm": m.filtered_roughness_mm,
            "kalman_roughness_mm": m.kalman_roughness_mm,
            "resting_reading_error_mm": m.resting_reading_error_mm,
            "reading_error_share": m.reading_error_share,
            "physics_steps": self.physics_steps,
            "wall_s": self.wall_s,
        })
    }
}
