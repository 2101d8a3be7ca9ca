//! The closed loop: every control period the twin ([`Twin`]) runs its physics steps with the
//! compare values of the last tick, the panel gives one raw sample per step, and a
//! [`Controller`] — the firmware's own `ControlLoop` for the presets, on the host or in the
//! emulated MCU, or a user's — turns them into the next compare values. Nothing goes around
//! the controller trait.

use crate::backend::Backend;
use crate::controller::PresetController;
use crate::run_result::RunResult;
use crate::scene::Scene;
use crate::session::{Command, Twin};
use ballplate_control::Controller;
use std::sync::atomic::{AtomicBool, Ordering};

/// What a run keeps besides its 20 Hz trace.
#[derive(Clone, Copy, Debug, Default)]
pub struct RunOptions {
    /// Keep a [`StepSample`](ballplate_twin::StepSample) of every physics step (high-rate
    /// recording).
    pub physics_rate: bool,
    /// Read before every control period: once true, the run ends as
    /// [`End::Interrupted`](crate::End::Interrupted) (the command line sets it on Ctrl-C, so a
    /// long run stops within one period).
    pub stop: Option<&'static AtomicBool>,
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
/// [`End::Interrupted`](crate::End::Interrupted). A controller that reports a failure ends it
/// with that message.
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
