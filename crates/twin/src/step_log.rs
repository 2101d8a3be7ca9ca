//! The plant at every physics step (1 ms), for high-rate recordings: a bounce lasts a few
//! milliseconds and is invisible at the 20 Hz control rate. Off unless asked for
//! ([`crate::Plant::record_steps`]), so ordinary runs allocate nothing per step.

use crate::panel::ReadingKind;

/// One physics step, after Rapier stepped and the panel sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepSample {
    /// Simulation time at the end of the step, s.
    pub t: f64,
    /// Ball centre in world coordinates [x, y, z], m.
    pub ball_world: [f64; 3],
    /// Ball orientation, quaternion [x, y, z, w].
    pub ball_rotation: [f64; 4],
    /// Ball position in the plate frame [x, y], m.
    pub ball_plate_pos: [f64; 2],
    /// Gap between the ball's lowest point and the plate surface, along the plate normal, m
    /// (0 at rest, a little negative while the contact is compressed).
    pub height_m: f64,
    /// Normal force of the ball on the plate from this step's contact impulse, N.
    pub normal_force: f64,
    /// True when the ball touched the plate in this step.
    pub contact: bool,
    /// The panel's raw sample of this step, ADC counts [x, y] (0 or NaN: no touch).
    pub raw: [f32; 2],
    /// What the panel did this step.
    pub reading: ReadingKind,
}
