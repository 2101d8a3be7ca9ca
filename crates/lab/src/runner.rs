//! The closed loop: every control period the twin ([`Twin`]) runs its physics steps with the
//! compare values of the last tick, the panel gives one raw sample per step, and a
//! [`Controller`] — the firmware's own `ControlLoop` for the presets, on the host or in the
//! emulated MCU, or a user's — turns them into the next compare values. Nothing goes around
//! the controller trait.

use crate::controller::PresetController;
use crate::metrics::Metrics;
use crate::scene::Scene;
use crate::session::{Command, Twin};
use crate::trace::TraceRow;
use ballplate_control::Controller;
use ballplate_twin::{RunEnd, StepSample};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// The run reached the scene's duration.
    Completed,
    /// The plant ended it first (the ball left the plate, …).
    Plant(RunEnd),
    /// Stopped from outside ([`RunOptions::stop`]) before the scene's duration.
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
            "physics_steps": self.physics_steps,
            "wall_s": self.wall_s,
        })
    }
}

/// What a run keeps besides its 20 Hz trace.
#[derive(Clone, Copy, Debug, Default)]
pub struct RunOptions {
    /// Keep a [`StepSample`] of every physics step (high-rate recording).
    pub physics_rate: bool,
    /// Read before every control period: once true, the run ends as [`End::Interrupted`]
    /// (the command line sets it on Ctrl-C, so a long run stops within one period).
    pub stop: Option<&'static AtomicBool>,
}

/// Where the controller runs.
pub enum Backend<'a> {
    /// Software in the loop: the shared tick on the host.
    Sil,
    /// Processor in the loop: the shared tick in the firmware's `pil` image under QEMU.
    Pil {
        /// The firmware's `pil` image.
        elf: &'a Path,
    },
}

/// Runs a scene (software in the loop) with its own seed, or `seed` when given.
pub fn run(scene: &Scene, seed: Option<u64>) -> Result<RunResult, String> {
    run_on(scene, seed, Backend::Sil)
}

/// Runs a scene with the controller on `backend`.
pub fn run_on(scene: &Scene, seed: Option<u64>, backend: Backend) -> Result<RunResult, String> {
    run_with(scene, seed, backend, RunOptions::default())
}

/// Runs a scene with the controller on `backend`, keeping what `options` ask for.
pub fn run_with(
    scene: &Scene,
    seed: Option<u64>,
    backend: Backend,
    options: RunOptions,
) -> Result<RunResult, String> {
    let mut twin = Twin::new(scene, seed)?;
    let mut controller = PresetController::start(scene, &backend)?;
    if options.physics_rate {
        twin.record_physics_steps();
    }
    drive(&mut twin, &mut controller, options.stop)
}

/// Drives `twin` to its end with `controller`, ticked once a period through the one
/// [`Controller`] interface, and returns the run. The controller restarts where a
/// `controller_reset` fault strikes; `stop`, read before every period, ends the run as
/// [`End::Interrupted`]. A controller that reports a failure ends it with that message.
pub fn drive(
    twin: &mut Twin,
    controller: &mut dyn Controller,
    stop: Option<&AtomicBool>,
) -> Result<RunResult, String> {
    while !twin.is_done() {
        if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            twin.interrupt();
            break;
        }
        let period = twin.period();
        if period.reset_controller {
            controller.reset();
        }
        let setpoint = [period.setpoint[0] as f32, period.setpoint[1] as f32];
        let out = controller.tick(period.raw, setpoint);
        if let Some(e) = controller.failure() {
            return Err(e.to_string());
        }
        twin.step(Command::Compare(out.compare), Some(&out));
    }
    Ok(twin.result())
}
