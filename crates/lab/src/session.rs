//! The steppable twin: a scene's plant, set-points and faults, advanced one control period at
//! a time by whoever holds the controller — the runner with a preset, a user's own Rust
//! controller, a Python loop, a learning agent.
//!
//! Each period the holder reads [`Twin::period`] (what the firmware sees at the TIM3 tick: the
//! last period's raw panel samples and the set-point), computes a [`Command`] and calls
//! [`Twin::step`]. The step runs the period's physics steps (50 at 1 ms), the panel samples and
//! the PWM frames, exactly as `ballplate run` does, and returns what the panel read, with the
//! privileged truth (ball, plate, servos, contact) and the period's events kept apart. The run
//! is recorded as it goes; [`Twin::result`] gives the trace and the metrics `run` reports.
//!
//! ```no_run
//! use ballplate_lab::session::{Command, Twin};
//! use ballplate_lab::Scene;
//! use std::path::Path;
//!
//! let scene = Scene::load(Path::new("scenes/paper/fig05_mpc3.toml")).unwrap();
//! let mut twin = Twin::new(&scene, None).unwrap();
//! while !twin.is_done() {
//!     let period = twin.period();
//!     // A user's controller would read period.raw and period.setpoint here.
//!     let _ = (period.raw, period.setpoint);
//!     twin.step(Command::ServoAngles([0.0, 0.0]), None);
//! }
//! println!("ISE x {}", twin.result().metrics.ise.x);
//! ```

use crate::controller::plan;
use crate::faults::Injector;
use crate::metrics;
use crate::run_result::{End, RunResult};
use crate::scene::Scene;
use crate::trace::TraceRow;
use ballplate_control::filters::no_touch_hold::is_touch;
use ballplate_control::filters::{FilteredPosition, PanelFilter};
use ballplate_control::pwm::compare_values;
use ballplate_control::{FilterConfig, PanelCalibration, PwmScaling, TickOutput};
use ballplate_twin::{PeriodReport, Plant, RunEnd, Truth};
use std::time::Instant;

/// What the holder of the controller sends for one period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Command {
    /// The timer compare values [x, y] the firmware writes (1 µs ticks).
    Compare([u16; 2]),
    /// Servo-arm angles [ϕ, θ] in rad. They reach the servos as the firmware would send them:
    /// scaled and truncated to whole timer ticks by the scene's `[pwm]` (Listing 1), clamped
    /// to its tick range; a non-finite angle sends the neutral pulse.
    ServoAngles([f64; 2]),
}

/// What the controller sees at the start of a period (the TIM3 tick).
#[derive(Clone, Copy, Debug)]
pub struct Period<'a> {
    /// Period index k, from 0.
    pub k: usize,
    /// Time of the tick, k · T_s, s.
    pub t: f64,
    /// The set-point [x, y] in m for this period.
    pub setpoint: [f64; 2],
    /// The last period's raw panel samples in ADC counts [x, y] (0.0 or NaN: no touch),
    /// after any panel fault; empty at k = 0, before the panel was read.
    pub raw: &'a [[f32; 2]],
    /// A `controller_reset` fault strikes now: the controller starts again from power-up
    /// before this tick ([`ballplate_control::Controller::reset`]).
    pub reset_controller: bool,
    /// The paper's sample filters (§4.1: no-touch hold, jump rejection, mean or median of the
    /// scene's `[filters]`) on `raw`, run by the twin for every controller alike: what the
    /// firmware's filters would make of these samples (the trace's filtered position when the
    /// controller reports none).
    pub filtered: FilteredPosition,
}

/// What one period did to the ball and the panel, besides the samples.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PeriodEvents {
    /// Samples with no touch (0 or NaN) this period, from the panel model.
    pub dropouts: u32,
    /// Samples the panel put somewhere else than the ball.
    pub displaced: u32,
    /// Physics steps in which the ball touched the plate (fewer than the period's steps: it
    /// lifted off or bounced).
    pub contact_steps: u32,
    /// Physics steps in the period.
    pub steps: u32,
    /// The ball left the plate (the run ends).
    pub ball_left_plate: bool,
}

impl PeriodEvents {
    /// The ball was off the plate for part of the period (a bounce, a lift-off).
    pub fn lift_off(&self) -> bool {
        self.contact_steps < self.steps
    }
}

/// What [`Twin::step`] returns: the panel's samples (what the firmware sees), the privileged
/// truth at the period's end, the period's events and the run's end, if it ended.
#[derive(Clone, Debug)]
pub struct StepOutcome<'a> {
    /// The period's raw panel samples the controller will be given next, ADC counts [x, y].
    pub raw: &'a [[f32; 2]],
    /// The paper's sample filters on `raw` (see [`Period::filtered`]).
    pub filtered: FilteredPosition,
    /// Ground truth at the end of the period (not available on a rig).
    pub truth: Truth,
    /// The period's events.
    pub events: PeriodEvents,
    /// Set once the run is over: the scene's duration reached, or the plant ended it.
    pub end: Option<End>,
}

/// A scene's twin, stepped one control period at a time.
pub struct Twin {
    scene: Scene,
    seed: u64,
    controller_name: String,
    ts: f64,
    steps_per_period: usize,
    used: usize,
    periods: usize,
    calibration: PanelCalibration,
    pwm: PwmScaling,
    filters: FilterConfig,
    physics_rate: bool,
    state: State,
}

/// Everything that changes during a run.
struct State {
    plant: Plant,
    faults: Injector,
    /// The paper's filter chain on the panel samples, for the trace of a controller that
    /// does not report its own filtered position (so every controller is measured alike).
    metric_filter: PanelFilter,
    /// The metric filter's output for the last period's samples.
    filtered: FilteredPosition,
    samples: Vec<[f32; 2]>,
    have_samples: bool,
    last_report: Option<PeriodReport>,
    k: usize,
    reset_controller: bool,
    trace: Vec<TraceRow>,
    end: Option<End>,
    started: Instant,
}

impl Twin {
    /// The twin of `scene`, seeded with `seed` (the scene's own seed when `None`), at period 0.
    /// Errors name the scene key at fault.
    pub fn new(scene: &Scene, seed: Option<u64>) -> Result<Twin, String> {
        let plan = plan(scene)?;
        let cfg = plan.loop_config;
        let ts = f64::from(cfg.model.ts);
        let steps_per_period = crate::scene::steps_per_period(ts, scene.plant.physics.dt_s)?;
        let used = scene.filters.samples_per_period.unwrap_or(steps_per_period);
        if used > steps_per_period {
            return Err(format!(
                "filters.samples_per_period = {used}: a period has only {steps_per_period} panel samples"
            ));
        }
        // Validates the faults before any physics.
        scene.resolved_faults()?;
        let seed = seed.unwrap_or(scene.seed);
        let periods = (scene.duration_s / ts).round() as usize;
        let state = State::start(
            scene,
            seed,
            steps_per_period,
            periods,
            &cfg.filters,
            cfg.calibration,
        )?;
        let mut twin = Twin {
            scene: scene.clone(),
            seed,
            controller_name: plan.controller_name,
            ts,
            steps_per_period,
            used,
            periods,
            calibration: cfg.calibration,
            pwm: cfg.pwm,
            filters: cfg.filters,
            physics_rate: false,
            state,
        };
        twin.begin_period();
        Ok(twin)
    }

    /// Starts the run again from the scene's initial state, with `seed` (the last seed when
    /// `None`): a new plant, new panel noise, the faults rearmed, the trace empty.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<(), String> {
        if let Some(s) = seed {
            self.seed = s;
        }
        self.state = State::start(
            &self.scene,
            self.seed,
            self.steps_per_period,
            self.periods,
            &self.filters,
            self.calibration,
        )?;
        if self.physics_rate {
            self.state.plant.record_steps();
        }
        self.begin_period();
        Ok(())
    }

    /// Keeps every physics step from now on, for a recording at the physics rate.
    pub fn record_physics_steps(&mut self) {
        self.physics_rate = true;
        self.state.plant.record_steps();
    }

    /// The scene as it runs.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The seed of the panel noise and the faults' random draws.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The control period T_s, s.
    pub fn control_period(&self) -> f64 {
        self.ts
    }

    /// Periods in the scene's duration.
    pub fn periods(&self) -> usize {
        self.periods
    }

    /// Panel samples per period the controller is given (`filters.samples_per_period`).
    pub fn samples_per_period(&self) -> usize {
        self.used
    }

    /// The panel's ADC scale (counts → metres), as the firmware's loop configuration has it.
    pub fn panel_calibration(&self) -> PanelCalibration {
        self.calibration
    }

    /// The scene's PWM scaling (servo-arm angles → compare values).
    pub fn pwm_scaling(&self) -> PwmScaling {
        self.pwm
    }

    /// Names the controller in the result (the scene's preset unless set).
    pub fn set_controller_name(&mut self, name: &str) {
        self.controller_name = name.to_string();
    }

    /// True once the run is over (duration reached, the ball left the plate, or stopped).
    pub fn is_done(&self) -> bool {
        self.state.end.is_some()
    }

    /// How the run ended, once it has.
    pub fn end(&self) -> Option<End> {
        self.state.end
    }

    /// The current period's inputs for the controller.
    pub fn period(&self) -> Period<'_> {
        let s = &self.state;
        let raw: &[[f32; 2]] = if s.have_samples {
            &s.samples[self.steps_per_period - self.used..]
        } else {
            &[]
        };
        Period {
            k: s.k,
            t: s.k as f64 * self.ts,
            setpoint: self.scene.setpoints.at(s.k as f64 * self.ts),
            raw,
            reset_controller: s.reset_controller,
            filtered: s.filtered,
        }
    }

    /// Ground truth now (not available on a rig).
    pub fn truth(&self) -> Truth {
        self.state.plant.truth()
    }

    /// Runs one control period with `command`. `record` is what the controller's tick reported
    /// (filtered position, estimate, commanded angles, flags) for the trace; without it the
    /// trace carries the paper's filter chain on the samples and the commanded angles or
    /// pulses. After the end, nothing more happens and the outcome says so.
    pub fn step(&mut self, command: Command, record: Option<&TickOutput>) -> StepOutcome<'_> {
        if self.state.end.is_none() {
            self.run_period(command, record);
        }
        let s = &self.state;
        let report = s.last_report.clone().unwrap_or_default();
        StepOutcome {
            raw: if s.have_samples {
                &s.samples[self.steps_per_period - self.used..]
            } else {
                &[]
            },
            filtered: s.filtered,
            truth: s.plant.truth(),
            events: PeriodEvents {
                dropouts: report.dropouts,
                displaced: report.displaced,
                contact_steps: report.contact_steps,
                steps: self.steps_per_period as u32,
                ball_left_plate: report.end == Some(RunEnd::BallLeftPlate),
            },
            end: s.end,
        }
    }

    /// Ends the run now (a stop asked from outside): the result says `interrupted`.
    pub fn interrupt(&mut self) {
        if self.state.end.is_none() {
            self.state.end = Some(End::Interrupted);
        }
    }

    /// The run so far: its trace, metrics (stalls marked) and the physics steps kept.
    pub fn result(&mut self) -> RunResult {
        let settings = metrics::MetricSettings {
            // The filters average the period's last n samples (§4.1, eq. 37).
            sample_span_s: self.used.saturating_sub(1) as f64 * self.scene.plant.physics.dt_s,
            ..self.scene.metrics.settings()
        };
        let changes = self
            .scene
            .setpoints
            .change_times(self.scene.duration_s, self.ts);
        let mut trace = self.state.trace.clone();
        let flags = metrics::stall_flags(&trace, &settings);
        for (row, flag) in trace.iter_mut().zip(flags) {
            row.stalled = flag;
        }
        let end = self.state.end.unwrap_or(End::Interrupted);
        let metrics = metrics::compute(&trace, &changes, &settings, end == End::Completed);
        RunResult {
            scene: self.scene.name.clone(),
            controller: self.controller_name.clone(),
            seed: self.seed,
            end,
            duration_s: trace.last().map_or(0.0, |r| r.t + self.ts),
            trace,
            metrics,
            physics_steps: self.state.plant.physics_steps(),
            steps: self.state.plant.take_step_log(),
            wall_s: self.state.started.elapsed().as_secs_f64(),
        }
    }

    /// Faults acting from this period on, the controller's restart, the run's end by time.
    fn begin_period(&mut self) {
        let s = &mut self.state;
        s.reset_controller = false;
        if s.end.is_some() {
            return;
        }
        if s.k >= self.periods {
            s.end = Some(End::Completed);
            return;
        }
        // Faults keep the plant's own clock (whole physics steps), not k · T_s, which carries
        // T_s through f32 and drifts from it by ~1e-9 s a period.
        let t_plant = s.plant.time();
        if !s.faults.is_empty() {
            s.reset_controller = s.faults.before_period(t_plant, &mut s.plant).reset;
        }
    }

    fn run_period(&mut self, command: Command, record: Option<&TickOutput>) {
        let t = self.state.k as f64 * self.ts;
        let setpoint = self.scene.setpoints.at(t);
        let compare = match command {
            Command::Compare(c) => c,
            Command::ServoAngles(u) => {
                let u = u.map(|a| if a.is_finite() { a as f32 } else { 0.0 });
                compare_values(u, &self.pwm)
            }
        };
        let s = &mut self.state;
        let raw: &[[f32; 2]] = if s.have_samples {
            &s.samples[self.steps_per_period - self.used..]
        } else {
            &[]
        };
        let cal = self.calibration;
        let last_raw = raw.last().copied().unwrap_or([f32::NAN; 2]);
        let panel_pos = std::array::from_fn(|n| {
            let c = last_raw[n];
            if is_touch(c, cal.full_scale_counts) {
                f64::from(cal.position(n, c))
            } else {
                f64::NAN
            }
        });
        // The paper's filters measure every controller's run the same way; a controller's own
        // record takes their place in the trace when it reports one.
        let own = s.filtered;
        let (filtered_pos, kalman, u_cmd, dropouts, rejected, flags) = match record {
            Some(out) => (
                out.filtered.position.map(|p| p.map_or(f64::NAN, f64::from)),
                out.estimate.map_or([f64::NAN; 4], |x| x.map(f64::from)),
                out.u.map(f64::from),
                u32::from(out.filtered.no_touch),
                u32::from(out.filtered.rejected),
                out.flags,
            ),
            None => (
                own.position.map(|p| p.map_or(f64::NAN, f64::from)),
                [f64::NAN; 4],
                match command {
                    Command::ServoAngles(u) => u,
                    Command::Compare(_) => [f64::NAN; 2],
                },
                u32::from(own.no_touch),
                u32::from(own.rejected),
                Default::default(),
            ),
        };
        let truth = s.plant.truth();
        let t_plant = s.plant.time();
        let report = s.last_report.take();
        s.trace.push(TraceRow {
            t,
            setpoint,
            true_pos: truth.ball_plate_pos,
            true_vel: truth.ball_plate_vel,
            ball_world: truth.ball_world,
            ball_rotation: truth.ball_rotation,
            panel_pos,
            filtered_pos,
            kalman,
            u_cmd,
            compare,
            u_actual: truth.servo_angle,
            plate_tilt: truth.plate_tilt,
            normal_force: report
                .as_ref()
                .map_or(truth.normal_force, |r| r.mean_normal_force),
            dropouts,
            rejected,
            displaced: report.as_ref().map_or(0, |r| r.displaced),
            stalled: false,
            contact: truth.contact,
            fault: s.faults.active(t_plant, self.ts),
            flags,
        });
        let delivered = s.faults.deliver(t_plant, compare);
        let rep = s.plant.step_period(delivered, &mut s.samples);
        s.faults.corrupt_samples(t_plant, &mut s.samples, &cal);
        s.have_samples = true;
        s.filtered = s
            .metric_filter
            .filter_period(&s.samples[self.steps_per_period - self.used..]);
        s.k += 1;
        if let Some(e) = rep.end {
            s.end = Some(End::Plant(e));
        }
        s.last_report = Some(rep);
        self.begin_period();
    }
}

impl State {
    fn start(
        scene: &Scene,
        seed: u64,
        steps_per_period: usize,
        periods: usize,
        filters: &FilterConfig,
        calibration: PanelCalibration,
    ) -> Result<State, String> {
        let start = [
            scene.initial.ball_mm[0] * 1e-3,
            scene.initial.ball_mm[1] * 1e-3,
        ];
        let mut plant = Plant::new(&scene.plant, start, seed).map_err(|e| e.to_string())?;
        if scene.initial.drop_mm > 0.0 {
            plant.place_ball_above(start, scene.initial.drop_mm * 1e-3);
        }
        let v = scene.initial.velocity_mm_s;
        if v != [0.0; 2] {
            plant.launch_ball([v[0] * 1e-3, v[1] * 1e-3]);
        }
        let mut metric_filter = PanelFilter::new(*filters, calibration);
        // The first tick has no samples: what the filters make of none.
        let filtered = metric_filter.filter_period(&[]);
        Ok(State {
            plant,
            faults: Injector::new(scene.resolved_faults()?, seed, scene.plant.physics.dt_s),
            metric_filter,
            filtered,
            samples: vec![[0.0f32; 2]; steps_per_period],
            have_samples: false,
            last_report: None,
            k: 0,
            reset_controller: false,
            trace: Vec::with_capacity(periods),
            end: None,
            started: Instant::now(),
        })
    }
}
