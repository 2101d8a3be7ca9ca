//! The plant the closed loop drives: compare values in, raw panel samples out.
//!
//! One physics step, in order: the servos move; the plate pose follows through the linkage
//! (set as the kinematic target, so Rapier sees its velocity); the rolling-resistance torque
//! is set from the previous step's normal force; Rapier steps; the normal force is read from
//! the contact impulse, and a landing's bounce is put on the flight's parabola
//! ([`crate::impact`]); the panel takes its sample; the PWM frame clock runs and a frame
//! boundary latches the firmware's latest compare values into the servos; the end of the run
//! is checked.

use crate::impact::{self, Approach, Landing, Motion};
use crate::linkage;
use crate::outcome::{PeriodReport, RunEnd, Truth};
use crate::panel::{Panel, PanelInput, ReadingKind};
use crate::params::{ParamError, PlantParams};
use crate::pwm::Pwm;
use crate::rolling_resistance::{self, Grip, RollingState};
use crate::scene::{self, Scene, from_vec};
use crate::servo::{Servo, ServoCondition};
use crate::step_log::StepSample;
use rapier3d::dynamics::IntegrationParameters;
use rapier3d::math::glamx::{DQuat, DVec3};

/// The simulated ball-on-plate process.
pub struct Plant {
    params: PlantParams,
    scene: Scene,
    servos: [Servo; 2],
    pwm: Pwm,
    panel: Panel,
    tilt_override: Option<[f64; 2]>,
    tilt: [f64; 2],
    plate_rot: DQuat,
    plate_angvel: DVec3,
    gravity: DVec3,
    radius: f64,
    normal_force: f64,
    contact: bool,
    /// Stuck in a dent of the film, or rolling ([`crate::rolling_resistance`]).
    grip: Grip,
    steps: u64,
    end: Option<RunEnd>,
    /// Every physics step since [`Plant::record_steps`], when asked for.
    step_log: Option<Vec<StepSample>>,
    /// Per axis: PWM frames are lost (the servo keeps its last target).
    frames_lost: [bool; 2],
    /// The ball held off the plate (lifted by a hand): plate-frame [x, y] and the gap, m.
    ball_hold: Option<([f64; 2], f64)>,
}

impl Plant {
    /// A plant with the plate level (servos at the neutral pulses) and the ball at rest on it at
    /// plate-frame `ball_start_xy` [m]; `seed` seeds the panel's random errors.
    pub fn new(
        params: &PlantParams,
        ball_start_xy: [f64; 2],
        seed: u64,
    ) -> Result<Plant, ParamError> {
        params.validate()?;
        let radius = params.ball.radius_m();
        let half = [0.5 * params.plate.width_m, 0.5 * params.plate.height_m];
        for axis in 0..2 {
            let v = ball_start_xy[axis];
            if !(v.is_finite() && v.abs() < half[axis]) {
                return Err(ParamError {
                    key: format!("ball_start_xy[{axis}]"),
                    expected: format!("finite and within ±{} m (on the panel)", half[axis]),
                    got: v.to_string(),
                });
            }
        }
        let servos = [
            Servo::new(&params.servo, 0, 0.0),
            Servo::new(&params.servo, 1, 0.0),
        ];
        let neutral = [
            params.servo.neutral_us[0] / params.pwm.tick_us,
            params.servo.neutral_us[1] / params.pwm.tick_us,
        ];
        let pwm = Pwm::new(
            &params.pwm,
            neutral.map(|t| t.round().clamp(0.0, 65535.0) as u16),
        );
        let tilt = [0.0, 0.0];
        let mut plant = Plant {
            scene: Scene::new(params, tilt, ball_start_xy),
            servos,
            pwm,
            panel: Panel::new(
                &params.panel,
                [params.plate.width_m, params.plate.height_m],
                params.physics.dt_s,
                seed,
            ),
            tilt_override: None,
            tilt,
            plate_rot: linkage::plate_rotation(tilt),
            plate_angvel: DVec3::ZERO,
            gravity: params.gravity_vector(),
            radius,
            normal_force: 0.0,
            contact: false,
            grip: Grip::Rolling,
            steps: 0,
            end: None,
            step_log: None,
            frames_lost: [false; 2],
            ball_hold: None,
            params: params.clone(),
        };
        plant.rest_on_plate();
        Ok(plant)
    }

    /// The contact state of a ball resting on the plate: in contact, carrying its weight's
    /// normal component. The first step's rolling resistance needs it; measured contact takes
    /// over from the first step's impulse on.
    fn rest_on_plate(&mut self) {
        let normal = self.plate_rot * DVec3::Z;
        self.normal_force = (-self.params.ball.mass_kg * self.gravity.dot(normal)).max(0.0);
        self.contact = true;
        self.grip = Grip::Stuck {
            dent: self.truth().ball_plate_pos,
        };
    }

    /// Runs `samples.len()` physics steps (one control period: 50 at 1 ms), with `compare`
    /// the timer compare values [x, y] (1 µs ticks) the firmware wrote at the period start;
    /// the servo latches the pulse at its next 20 ms PWM frame. Writes one raw panel sample
    /// per physics step into `samples` as ADC counts [x, y] (f32; 0.0 or NaN when no touch).
    pub fn step_period(&mut self, compare: [u16; 2], samples: &mut [[f32; 2]]) -> PeriodReport {
        if self.end.is_none() {
            self.pwm.write(compare);
        }
        self.run_steps(samples)
    }

    /// Like [`Plant::step_period`] without a new compare write: the PWM keeps sending what it
    /// sends, so the servos keep their target (after [`Plant::set_servo_angles_now`], the set
    /// angles exactly).
    pub fn step_hold(&mut self, samples: &mut [[f32; 2]]) -> PeriodReport {
        self.run_steps(samples)
    }

    /// Puts the servo arms at `angles` [ϕ, θ] [rad] at rest now, with those angles as their
    /// target and the matching pulses on the PWM; the plate jumps to the pose they give and
    /// the ball is put back at rest on it at its plate-frame position. Ends a tilt override.
    pub fn set_servo_angles_now(&mut self, angles: [f64; 2]) {
        let mut compare = [0u16; 2];
        for (axis, servo) in self.servos.iter_mut().enumerate() {
            servo.set_now(angles[axis]);
            let ticks = servo.pulse_for_angle(servo.angle()) / self.params.pwm.tick_us;
            compare[axis] = ticks.round().clamp(0.0, 65535.0) as u16;
        }
        self.pwm.set_now(compare);
        self.tilt_override = None;
        let tilt = linkage::plate_tilt(&self.params.linkage, self.servo_angles());
        self.teleport_plate(tilt);
    }

    /// Holds the plate at tilts [Φ, Θ] [rad] regardless of the servos (`None`: follow the
    /// servos again from the next step). For tests and studies beyond the linkage's reach
    /// (|Φ| ≤ asin(d/L_x) = 8.4°). Setting a tilt jumps the plate there and puts the ball back
    /// at rest on it at its plate-frame position.
    pub fn override_plate_tilt(&mut self, tilt: Option<[f64; 2]>) {
        self.tilt_override = tilt;
        if let Some(tilt) = tilt {
            self.teleport_plate(tilt);
        }
    }

    /// Puts the ball at rest on the plate at plate-frame `xy` [m].
    pub fn place_ball(&mut self, xy: [f64; 2]) {
        self.place_ball_above(xy, 0.0);
    }

    /// Puts the ball at rest with its lowest point `gap_m` above the plate at plate-frame
    /// `xy` [m] (to drop it).
    pub fn place_ball_above(&mut self, xy: [f64; 2], gap_m: f64) {
        let world = scene::ball_world_on_plate(self.tilt, xy, self.radius + gap_m.max(0.0));
        self.scene.place_ball(world, DQuat::IDENTITY);
        if gap_m > 0.0 {
            self.normal_force = 0.0;
            self.contact = false;
            self.grip = Grip::Rolling;
        } else {
            self.rest_on_plate();
        }
    }

    /// Sets the ball rolling without slip at plate-frame velocity `vel_xy` [m/s] relative to
    /// the plate, where it is now (as a flick of a finger would).
    pub fn launch_ball(&mut self, vel_xy: [f64; 2]) {
        let n = self.plate_rot * DVec3::Z;
        let v = self.plate_rot * DVec3::new(vel_xy[0], vel_xy[1], 0.0);
        let world = DVec3::from_array(self.truth().ball_world);
        let plate_vel = self.plate_angvel.cross(world);
        // No slip at the contact point −r n: v + ω × (−r n) = 0, so ω = n × v / r.
        self.scene
            .set_ball_velocity(v + plate_vel, n.cross(v) / self.radius + self.plate_angvel);
        self.grip = Grip::Rolling;
    }

    /// Degrades (or restores) the servo of `axis` (0 = x, 1 = y) from the next step on.
    pub fn set_servo_condition(&mut self, axis: usize, condition: ServoCondition) {
        if let Some(servo) = self.servos.get_mut(axis) {
            servo.set_condition(condition);
        }
    }

    /// While `lost[axis]`, the PWM frames of that axis do not reach its servo (a broken signal
    /// wire, a glitching timer): the servo keeps the target of the last frame it got.
    pub fn set_pwm_frames_lost(&mut self, lost: [bool; 2]) {
        self.frames_lost = lost;
    }

    /// A push on the ball through its centre (a finger's tap): `impulse_xy` [N·s] in the plate
    /// frame. The ball first slides; the contact's friction sets it rolling.
    pub fn push_ball(&mut self, impulse_xy: [f64; 2]) {
        let body = &self.scene.bodies[self.scene.ball];
        let (v, w) = (from_vec(body.linvel()), from_vec(body.angvel()));
        let dv = self.plate_rot * DVec3::new(impulse_xy[0], impulse_xy[1], 0.0)
            / self.params.ball.mass_kg;
        self.scene.set_ball_velocity(v + dv, w);
        self.grip = Grip::Rolling;
    }

    /// Lifts the ball `gap_m` above the plate where it is and holds it there, at rest, until
    /// [`Plant::release_ball`] (the hand lets go and it drops).
    pub fn lift_ball(&mut self, gap_m: f64) {
        let xy = self.truth().ball_plate_pos;
        self.ball_hold = Some((xy, gap_m.max(0.0)));
        self.place_ball_above(xy, gap_m);
    }

    /// Lets a lifted ball drop.
    pub fn release_ball(&mut self) {
        self.ball_hold = None;
    }

    /// Keeps a [`StepSample`] of every physics step from now on (high-rate recording).
    pub fn record_steps(&mut self) {
        self.step_log.get_or_insert_with(Vec::new);
    }

    /// The steps kept since the last call (empty unless [`Plant::record_steps`] was called).
    pub fn take_step_log(&mut self) -> Vec<StepSample> {
        self.step_log
            .as_mut()
            .map(std::mem::take)
            .unwrap_or_default()
    }

    /// Ground truth now.
    pub fn truth(&self) -> Truth {
        let ball = &self.scene.bodies[self.scene.ball];
        let world = from_vec(ball.translation());
        let vel = from_vec(ball.linvel());
        let local = self.plate_rot.inverse() * world;
        // Velocity relative to the plate: subtract the plate's motion at the ball's centre.
        let rel = self.plate_rot.inverse() * (vel - self.plate_angvel.cross(world));
        let q = ball.rotation().as_dquat();
        Truth {
            t: self.time(),
            ball_plate_pos: [local.x, local.y],
            ball_plate_vel: [rel.x, rel.y],
            ball_world: world.to_array(),
            ball_rotation: [q.x, q.y, q.z, q.w],
            plate_tilt: self.tilt,
            servo_angle: self.servo_angles(),
            normal_force: self.normal_force,
            contact: self.contact,
            stuck: matches!(self.grip, Grip::Stuck { .. }),
        }
    }

    /// ADC counts of the true contact point (no noise, not rounded), for tests and records.
    pub fn counts_truth(&self, panel: &Panel) -> [f64; 2] {
        panel.counts_of(self.truth().ball_plate_pos)
    }

    /// Physics steps run so far.
    pub fn physics_steps(&self) -> u64 {
        self.steps
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.params.physics.dt_s
    }

    /// The run's end, once it ended.
    pub fn end(&self) -> Option<RunEnd> {
        self.end
    }

    /// The parameters the plant was built with.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// Rapier's integration parameters in use (tests pin `contact_recycling == false`).
    pub fn integration_parameters(&self) -> &IntegrationParameters {
        &self.scene.integration
    }

    /// Servo targets [rad] from the latest latched pulses.
    pub fn servo_targets(&self) -> [f64; 2] {
        [self.servos[0].target(), self.servos[1].target()]
    }

    /// Compare values the PWM is sending in the current frame.
    pub fn active_compare(&self) -> [u16; 2] {
        self.pwm.active()
    }

    fn servo_angles(&self) -> [f64; 2] {
        [self.servos[0].angle(), self.servos[1].angle()]
    }

    fn teleport_plate(&mut self, tilt: [f64; 2]) {
        let xy = self.truth().ball_plate_pos;
        self.tilt = tilt;
        self.plate_rot = linkage::plate_rotation(tilt);
        self.plate_angvel = DVec3::ZERO;
        self.scene.teleport_plate(scene::plate_pose(tilt));
        self.place_ball(xy);
    }

    fn run_steps(&mut self, samples: &mut [[f32; 2]]) -> PeriodReport {
        let mut report = PeriodReport {
            end: self.end,
            ..PeriodReport::default()
        };
        let mut force_sum = 0.0;
        let mut done = 0u32;
        for sample in samples.iter_mut() {
            if self.end.is_some() {
                *sample = [f32::NAN; 2];
                continue;
            }
            let (reading, kind) = self.step_once();
            *sample = reading;
            done += 1;
            force_sum += self.normal_force;
            report.contact_steps += u32::from(self.contact);
            match kind {
                ReadingKind::Touch => {}
                ReadingKind::Displaced => report.displaced += 1,
                ReadingKind::NoTouch => report.dropouts += 1,
            }
        }
        report.end = self.end;
        if done > 0 {
            report.mean_normal_force = force_sum / f64::from(done);
        }
        report
    }

    fn step_once(&mut self) -> ([f32; 2], ReadingKind) {
        let dt = self.params.physics.dt_s;
        if let Some((xy, gap)) = self.ball_hold {
            self.place_ball_above(xy, gap);
        }
        for servo in &mut self.servos {
            servo.step(dt);
        }
        let tilt = self
            .tilt_override
            .unwrap_or_else(|| linkage::plate_tilt(&self.params.linkage, self.servo_angles()));
        let rot = linkage::plate_rotation(tilt);
        self.plate_angvel = (rot * self.plate_rot.inverse()).to_scaled_axis() / dt;
        self.scene.set_next_plate_pose(scene::plate_pose(tilt));

        // A stuck ball's offset from the bottom of its dent, along the plate (world frame).
        let stuck_offset = match self.grip {
            Grip::Stuck { dent } => {
                let at = self.truth().ball_plate_pos;
                Some(rot * DVec3::new(at[0] - dent[0], at[1] - dent[1], 0.0))
            }
            Grip::Rolling => None,
        };
        let ball = &self.scene.bodies[self.scene.ball];
        let resistance = rolling_resistance::resistance(&RollingState {
            ball_angvel: from_vec(ball.angvel()),
            plate_angvel: self.plate_angvel,
            normal: rot * DVec3::Z,
            gravity: self.gravity,
            mass: self.params.ball.mass_kg,
            radius: self.radius,
            mu_r: self.params.ball.rolling_resistance,
            mu_s: self.params.ball.breakaway_resistance(),
            viscous: self.params.ball.viscous_rolling_s,
            normal_force: self.normal_force,
            dt,
            stuck_offset,
            dent_half_width: self.params.ball.dent_half_width_m,
        });
        self.scene.set_ball_torque(resistance.torque);

        // A ball in flight may land in this step: its motion along the normal at the start.
        let approach = (!self.contact && self.ball_hold.is_none()).then(|| self.approach());
        self.scene.step();
        self.steps += 1;
        self.tilt = tilt;
        self.plate_rot = rot;

        let impulse = self.scene.contact_impulse();
        self.contact = impulse > 0.0;
        self.normal_force = if impulse.is_finite() {
            impulse / dt
        } else {
            0.0
        };
        if self.contact
            && let Some(approach) = approach
        {
            self.land(&approach);
        }

        let truth = self.truth();
        self.grip = match (resistance.stuck, self.grip) {
            (false, _) => Grip::Rolling,
            (true, Grip::Stuck { dent }) => Grip::Stuck { dent },
            // Came to rest in this step: the dent is where it lies now.
            (true, Grip::Rolling) => Grip::Stuck {
                dent: truth.ball_plate_pos,
            },
        };
        let speed = truth.ball_plate_vel[0].hypot(truth.ball_plate_vel[1]);
        let reading = self.panel.sample(&PanelInput {
            position: truth.ball_plate_pos,
            contact: self.contact,
            normal_force: self.normal_force,
            speed,
        });
        if let Some(log) = &mut self.step_log {
            let local = self.plate_rot.inverse() * DVec3::from_array(truth.ball_world);
            log.push(StepSample {
                t: truth.t,
                ball_world: truth.ball_world,
                ball_rotation: truth.ball_rotation,
                ball_plate_pos: truth.ball_plate_pos,
                height_m: local.z - self.radius,
                normal_force: self.normal_force,
                contact: self.contact,
                raw: reading.0,
                reading: reading.1,
            });
        }

        if self.pwm.advance_to(self.time(), 0.5 * dt) {
            for (axis, servo) in self.servos.iter_mut().enumerate() {
                if !self.frames_lost[axis] {
                    servo.command_pulse(self.pwm.pulse_us(axis));
                }
            }
        }

        self.end = self.check_end(&truth);
        reading
    }

    /// The true velocity at the end of a step is Rapier's stored one plus this many seconds of
    /// gravity: dt/(2N) with N solver substeps, each adding its share of gravity before it
    /// moves the ball ([`crate::impact`]).
    fn velocity_lag(&self) -> f64 {
        self.params.physics.dt_s / (2.0 * self.scene.integration.num_solver_iterations as f64)
    }

    /// The ball's motion along the plate normal now, relative to the plate moving at
    /// `plate_angvel` (the coming step's).
    fn approach(&self) -> Approach {
        let (world, vel) = self.scene.ball_motion();
        let n = self.plate_rot * DVec3::Z;
        let true_vel = vel + self.gravity * self.velocity_lag();
        Approach {
            gap: n.dot(world) - self.radius,
            normal_speed: n.dot(true_vel - self.plate_angvel.cross(world)),
            gravity: -self.gravity.dot(n),
            dt: self.params.physics.dt_s,
        }
    }

    /// The contact that began in this step is a landing: puts the ball's normal gap and
    /// velocity where Newton's impact law on the parabola has them (tangential motion and spin
    /// stay Rapier's, friction included), and the normal force at the impact's impulse over
    /// the step. A ball Rapier stopped short of the plate flies on, untouched; a landing too
    /// slow for the step to resolve its rebound stays Rapier's.
    fn land(&mut self, approach: &Approach) {
        let (world, _) = self.scene.ball_motion();
        let local = self.plate_rot.inverse() * world;
        let on_top = local.x.abs() < 0.5 * self.params.plate.width_m
            && local.y.abs() < 0.5 * self.params.plate.height_m;
        if !on_top {
            return;
        }
        match impact::landing(approach, self.params.ball.restitution) {
            None => {}
            Some(Landing::Ahead(motion)) => {
                self.set_normal_motion(motion);
                self.contact = false;
                self.normal_force = 0.0;
            }
            Some(Landing::Bounce { after, delta_v }) => {
                self.set_normal_motion(after);
                self.normal_force = self.params.ball.mass_kg * delta_v / self.params.physics.dt_s;
            }
        }
    }

    /// Sets the ball's gap and true normal velocity relative to the plate, keeping the rest of
    /// its motion.
    fn set_normal_motion(&mut self, m: Motion) {
        let (world, vel) = self.scene.ball_motion();
        let n = self.plate_rot * DVec3::Z;
        let world = world + n * (m.gap - (n.dot(world) - self.radius));
        let stored = m.normal_speed + n.dot(self.plate_angvel.cross(world))
            - n.dot(self.gravity) * self.velocity_lag();
        self.scene
            .set_ball_motion(world, vel + n * (stored - n.dot(vel)));
    }

    fn check_end(&self, truth: &Truth) -> Option<RunEnd> {
        let ball = &self.scene.bodies[self.scene.ball];
        let vel = from_vec(ball.linvel());
        let angvel = from_vec(ball.angvel());
        let world = DVec3::from_array(truth.ball_world);
        let finite = world.is_finite()
            && vel.is_finite()
            && angvel.is_finite()
            && self.normal_force.is_finite();
        if !finite {
            return Some(RunEnd::NonFinite);
        }
        let limit = self.params.physics.diverged_speed_m_s;
        if vel.length() > limit || angvel.length() * self.radius > limit {
            return Some(RunEnd::Diverged);
        }
        let local = self.plate_rot.inverse() * world;
        let half = [
            0.5 * self.params.plate.width_m,
            0.5 * self.params.plate.height_m,
        ];
        if local.x.abs() > half[0] || local.y.abs() > half[1] || local.z < -self.radius {
            return Some(RunEnd::BallLeftPlate);
        }
        None
    }
}
