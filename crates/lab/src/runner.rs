//! The closed loop, software in the loop: every control period the twin runs its physics
//! steps with the compare values of the last tick, the panel gives one raw sample per step,
//! and the `ballplate-control` tick — the firmware's own code — turns them into the next
//! compare values. Nothing goes around the shared tick.

use crate::controller::{ScenePlan, plan};
use crate::faults::Injector;
use crate::metrics::{self, Metrics};
use crate::pil::PilLoop;
use crate::scene::Scene;
use crate::trace::TraceRow;
use ballplate_control::filters::no_touch_hold::is_touch;
use ballplate_control::{ControlLoop, LoopConfig, TickOutput};
use ballplate_twin::{Plant, RunEnd, StepSample};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    Completed,
    Plant(RunEnd),
    /// Stopped from outside ([`RunOptions::stop`]) before the scene's duration.
    Interrupted,
}

impl End {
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
    pub scene: String,
    pub controller: String,
    pub seed: u64,
    pub end: End,
    pub duration_s: f64,
    pub trace: Vec<TraceRow>,
    pub metrics: Metrics,
    pub physics_steps: u64,
    pub wall_s: f64,
    /// Every physics step, when the run was asked to record at the physics rate (else empty).
    pub steps: Vec<StepSample>,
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
    Pil { elf: &'a Path },
}

/// The controller the loop ticks: the same `ControlLoop::tick` either way.
enum Controller {
    Sil(Box<ControlLoop>),
    Pil(PilLoop),
}

impl Controller {
    fn start(backend: &Backend, config: &LoopConfig) -> Result<Controller, String> {
        Ok(match backend {
            Backend::Sil => Controller::Sil(Box::new(ControlLoop::new(*config))),
            Backend::Pil { elf } => Controller::Pil(PilLoop::start(elf, config)?),
        })
    }

    fn tick(&mut self, raw: &[[f32; 2]], setpoint: [f32; 2]) -> Result<TickOutput, String> {
        match self {
            Controller::Sil(c) => Ok(c.tick(raw, setpoint)),
            Controller::Pil(p) => p.tick(raw, setpoint),
        }
    }

    fn set_manual_input(&mut self, u: [f32; 2]) -> Result<(), String> {
        match self {
            Controller::Sil(c) => {
                c.set_manual_input(u);
                Ok(())
            }
            Controller::Pil(p) => p.set_manual_input(u),
        }
    }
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
    let started = Instant::now();
    let seed = seed.unwrap_or(scene.seed);
    let ScenePlan {
        loop_config,
        open_loop,
        controller_name,
    } = plan(scene)?;
    let ts = f64::from(loop_config.model.ts);
    let steps_per_period = crate::scene::steps_per_period(ts, scene.plant.physics.dt_s)?;
    let start = [
        scene.initial.ball_mm[0] * 1e-3,
        scene.initial.ball_mm[1] * 1e-3,
    ];
    let used = scene.filters.samples_per_period.unwrap_or(steps_per_period);
    if used > steps_per_period {
        return Err(format!(
            "filters.samples_per_period = {used}: a period has only {steps_per_period} panel samples"
        ));
    }
    let mut plant = Plant::new(&scene.plant, start, seed).map_err(|e| e.to_string())?;
    if scene.initial.drop_mm > 0.0 {
        plant.place_ball_above(start, scene.initial.drop_mm * 1e-3);
    }
    if options.physics_rate {
        plant.record_steps();
    }
    let mut control = Controller::start(&backend, &loop_config)?;
    let mut faults = Injector::new(scene.resolved_faults()?, seed, scene.plant.physics.dt_s);
    let periods = (scene.duration_s / ts).round() as usize;
    let mut samples = vec![[0.0f32; 2]; steps_per_period];
    let mut have_samples = false;
    let mut last_report = None;
    let mut trace = Vec::with_capacity(periods);
    let mut end = End::Completed;

    for k in 0..periods {
        if options.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            end = End::Interrupted;
            break;
        }
        let t = k as f64 * ts;
        // Faults keep the plant's own clock (whole physics steps), not k · T_s, which carries
        // T_s through f32 and drifts from it by ~1e-9 s a period.
        let t_plant = plant.time();
        if !faults.is_empty() && faults.before_period(t_plant, &mut plant).reset {
            // A watchdog reset: the firmware starts again, as at power-up.
            control = Controller::start(&backend, &loop_config)?;
        }
        let setpoint = scene.setpoints.at(t);
        if let Some(u) = open_loop.as_ref().map(|s| s.at(t)) {
            control.set_manual_input(u)?;
        }
        // The last `used` samples of the period: the panel is read that many times.
        let raw: &[[f32; 2]] = if have_samples {
            &samples[steps_per_period - used..]
        } else {
            &[]
        };
        let out = control.tick(raw, [setpoint[0] as f32, setpoint[1] as f32])?;
        let truth = plant.truth();
        let cal = loop_config.calibration;
        let last_raw = raw.last().copied().unwrap_or([f32::NAN; 2]);
        let panel_pos = std::array::from_fn(|n| {
            let c = last_raw[n];
            if is_touch(c, cal.full_scale_counts) {
                f64::from(cal.position(n, c))
            } else {
                f64::NAN
            }
        });
        let kalman = out.estimate.map_or([f64::NAN; 4], |x| x.map(f64::from));
        let report: Option<ballplate_twin::PeriodReport> = last_report.take();
        trace.push(TraceRow {
            t,
            setpoint,
            true_pos: truth.ball_plate_pos,
            true_vel: truth.ball_plate_vel,
            ball_world: truth.ball_world,
            ball_rotation: truth.ball_rotation,
            panel_pos,
            filtered_pos: out.filtered.position.map(|p| p.map_or(f64::NAN, f64::from)),
            kalman,
            u_cmd: out.u.map(f64::from),
            compare: out.compare,
            u_actual: truth.servo_angle,
            plate_tilt: truth.plate_tilt,
            normal_force: report
                .as_ref()
                .map_or(truth.normal_force, |r| r.mean_normal_force),
            dropouts: u32::from(out.filtered.no_touch),
            rejected: u32::from(out.filtered.rejected),
            displaced: report.as_ref().map_or(0, |r| r.displaced),
            stalled: false,
            contact: truth.contact,
            fault: faults.active(t_plant, ts),
            flags: out.flags,
        });
        let compare = faults.deliver(t_plant, out.compare);
        let rep = plant.step_period(compare, &mut samples);
        faults.corrupt_samples(t_plant, &mut samples, &cal);
        have_samples = true;
        if let Some(e) = rep.end {
            end = End::Plant(e);
            break;
        }
        last_report = Some(rep);
    }

    let settings = scene.metrics.settings();
    let changes = scene.setpoints.change_times(scene.duration_s, ts);
    let flags = metrics::stall_flags(&trace, &settings);
    for (row, flag) in trace.iter_mut().zip(flags) {
        row.stalled = flag;
    }
    let metrics = metrics::compute(&trace, &changes, &settings, end == End::Completed);
    Ok(RunResult {
        scene: scene.name.clone(),
        controller: controller_name,
        seed,
        end,
        duration_s: trace.last().map_or(0.0, |r| r.t + ts),
        trace,
        metrics,
        physics_steps: plant.physics_steps(),
        steps: plant.take_step_log(),
        wall_s: started.elapsed().as_secs_f64(),
    })
}
