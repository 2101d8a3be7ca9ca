//! The Rapier scene: a kinematic plate on the cross joint and a dynamic steel ball.
//!
//! The plate is a position-based kinematic body whose origin is the cross-joint centre; its
//! box hangs below the origin so the top surface passes through the joint (plate frame z = 0).
//! Its pose is set with `set_next_kinematic_position` every step, so the solver sees the
//! plate's velocity and a tilting plate carries the ball as the real one does.

use crate::linkage;
use crate::params::PlantParams;
use rapier3d::math::glamx::{DQuat, DVec3};
use rapier3d::prelude::*;

/// Rapier integration parameters for these physics settings. The bare-Rapier benchmark uses
/// the same function so both loops solve the same problem.
pub fn integration_parameters(params: &PlantParams) -> IntegrationParameters {
    let h = &params.physics;
    let softness = SpringCoefficients {
        natural_frequency: h.contact_frequency_hz as Real,
        damping_ratio: h.contact_damping_ratio as Real,
    };
    IntegrationParameters {
        // The plate is kinematic, not fixed, so `contact_softness` is the one in use; both
        // are set so the choice does not depend on that.
        contact_softness: softness,
        static_contact_softness: softness,
        dt: h.dt_s as Real,
        length_unit: h.length_unit_m as Real,
        num_solver_iterations: h.solver_iterations as usize,
        // A tilting plate under a resting ball must refresh the contact every step; with
        // recycling the pair keeps its old normal and the ball never rolls (DESIGN.md).
        contact_recycling: h.contact_recycling,
        max_ccd_substeps: usize::from(h.ccd),
        // One Coulomb constraint per contact point: the simplified model adds a "twist"
        // constraint on the manifold's angular motion, which a rolling sphere must not see.
        friction_model: FrictionModel::Coulomb,
        ..IntegrationParameters::default()
    }
}

/// Converts an f64 vector to Rapier's.
pub(crate) fn to_vec(v: DVec3) -> Vector {
    v.as_vec3()
}

/// Converts Rapier's vector to f64.
pub(crate) fn from_vec(v: Vector) -> DVec3 {
    v.as_dvec3()
}

/// Plate pose for tilts [Φ, Θ]: rotation about the cross-joint centre at the world origin.
pub fn plate_pose(tilt: [f64; 2]) -> Pose {
    Pose::from_parts(Vector::ZERO, linkage::plate_rotation(tilt).as_quat())
}

/// Every Rapier set of the two-body world.
pub struct Scene {
    /// Integration parameters (dt, tolerances, recycling).
    pub integration: IntegrationParameters,
    /// Gravity vector.
    pub gravity: Vector,
    pipeline: PhysicsPipeline,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    /// Narrow phase (contact pairs).
    pub narrow_phase: NarrowPhase,
    /// Rigid bodies.
    pub bodies: RigidBodySet,
    /// Colliders.
    pub colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    /// The ball body.
    pub ball: RigidBodyHandle,
    /// The ball's collider.
    pub ball_collider: ColliderHandle,
    /// The plate body.
    pub plate: RigidBodyHandle,
    /// The plate's collider.
    pub plate_collider: ColliderHandle,
}

impl Scene {
    /// Builds the scene with the plate at `tilt` and the ball at rest touching the plate at
    /// plate-frame `ball_xy`.
    pub fn new(params: &PlantParams, tilt: [f64; 2], ball_xy: [f64; 2]) -> Self {
        let integration = integration_parameters(params);
        let g = params.gravity_vector();
        let gravity = Vector::new(g.x as Real, g.y as Real, g.z as Real);
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let b = &params.ball;
        let p = &params.plate;

        let plate = bodies.insert(
            RigidBodyBuilder::kinematic_position_based()
                .pose(plate_pose(tilt))
                .can_sleep(false),
        );
        // Both colliders carry the pair's coefficients, so any combine rule gives them.
        let plate_collider = colliders.insert_with_parent(
            ColliderBuilder::cuboid(
                (0.5 * p.width_m) as Real,
                (0.5 * p.height_m) as Real,
                (0.5 * p.thickness_m) as Real,
            )
            .translation(Vector::new(0.0, 0.0, -(0.5 * p.thickness_m) as Real))
            .friction(b.friction as Real)
            .restitution(b.restitution as Real),
            plate,
            &mut bodies,
        );

        let radius = b.radius_m();
        let start = ball_world_on_plate(tilt, ball_xy, radius);
        let ball = bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(to_vec(start))
                .ccd_enabled(params.physics.ccd)
                // A resting ball must feel the plate start to tilt.
                .can_sleep(false),
        );
        let ball_collider = colliders.insert_with_parent(
            ColliderBuilder::ball(radius as Real)
                .mass(b.mass_kg as Real)
                .friction(b.friction as Real)
                .restitution(b.restitution as Real),
            ball,
            &mut bodies,
        );

        Self {
            integration,
            gravity,
            pipeline: PhysicsPipeline::new(),
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            bodies,
            colliders,
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            ball,
            ball_collider,
            plate,
            plate_collider,
        }
    }

    /// Sets where the plate must be at the end of the coming step.
    pub fn set_next_plate_pose(&mut self, pose: Pose) {
        self.bodies[self.plate].set_next_kinematic_position(pose);
    }

    /// Teleports the plate (no velocity seen by the solver).
    pub fn teleport_plate(&mut self, pose: Pose) {
        let body = &mut self.bodies[self.plate];
        body.set_position(pose, true);
        body.set_next_kinematic_position(pose);
    }

    /// Puts the ball at rest at a world position.
    pub fn place_ball(&mut self, world: DVec3, rotation: DQuat) {
        let body = &mut self.bodies[self.ball];
        body.set_position(Pose::from_parts(to_vec(world), rotation.as_quat()), true);
        body.set_linvel(Vector::ZERO, true);
        body.set_angvel(Vector::ZERO, true);
        body.reset_forces(true);
        body.reset_torques(true);
    }

    /// Sets the ball's linear [m/s] and angular [rad/s] velocity (world frame).
    pub fn set_ball_velocity(&mut self, linvel: DVec3, angvel: DVec3) {
        let body = &mut self.bodies[self.ball];
        body.set_linvel(to_vec(linvel), true);
        body.set_angvel(to_vec(angvel), true);
    }

    /// The ball's centre [m] and linear velocity [m/s] (world frame; Rapier's stored velocity).
    pub fn ball_motion(&self) -> (DVec3, DVec3) {
        let body = &self.bodies[self.ball];
        (from_vec(body.translation()), from_vec(body.linvel()))
    }

    /// Moves the ball's centre to `world` with linear velocity `linvel`, keeping its
    /// orientation and spin.
    pub fn set_ball_motion(&mut self, world: DVec3, linvel: DVec3) {
        let body = &mut self.bodies[self.ball];
        body.set_translation(to_vec(world), true);
        body.set_linvel(to_vec(linvel), true);
    }

    /// Replaces the user torque on the ball for the coming step (Rapier keeps user torques
    /// until reset, so it is reset every step).
    pub fn set_ball_torque(&mut self, torque: DVec3) {
        let body = &mut self.bodies[self.ball];
        body.reset_torques(false);
        if torque != DVec3::ZERO {
            body.add_torque(to_vec(torque), false);
        }
    }

    /// One physics step.
    pub fn step(&mut self) {
        self.pipeline.step(
            self.gravity,
            &self.integration,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &(),
            &(),
        );
    }

    /// Normal impulse of the ball–plate contact over the last step [N·s] (0 without contact).
    pub fn contact_impulse(&self) -> f64 {
        self.narrow_phase
            .contact_pair(self.ball_collider, self.plate_collider)
            .map_or(0.0, |pair| f64::from(pair.total_impulse_magnitude()))
    }
}

/// World position of a ball of `radius` resting on the plate at plate-frame `xy`.
pub fn ball_world_on_plate(tilt: [f64; 2], xy: [f64; 2], radius: f64) -> DVec3 {
    linkage::plate_rotation(tilt) * DVec3::new(xy[0], xy[1], radius)
}
