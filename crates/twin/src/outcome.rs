//! What a control period returns: the typed end of a run, the period report and ground truth.

use serde::{Deserialize, Serialize};

/// Why a run ended before its schedule did. The step returns it; it never panics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunEnd {
    /// The ball's centre left the panel area, or the ball fell below the plate.
    BallLeftPlate,
    /// The state reached absurd speeds (far beyond anything the rig can do).
    Diverged,
    /// NaN or infinity appeared in the state.
    NonFinite,
}

impl RunEnd {
    /// Stable name used in JSON and CSV output.
    pub fn as_str(self) -> &'static str {
        match self {
            RunEnd::BallLeftPlate => "ball_left_plate",
            RunEnd::Diverged => "diverged",
            RunEnd::NonFinite => "non_finite",
        }
    }
}

impl std::fmt::Display for RunEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Summary of one control period's physics steps.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PeriodReport {
    /// Set when the run ended during (or before) this period; later samples are NaN.
    pub end: Option<RunEnd>,
    /// Samples with no touch detected (0 or NaN), in flight or not.
    pub dropouts: u32,
    /// Samples reported at a wrong location.
    pub displaced: u32,
    /// Mean normal force on the panel over the period's steps [N].
    pub mean_normal_force: f64,
    /// Steps in which Rapier had the ball touching the plate.
    pub contact_steps: u32,
}

/// Ground truth at the current time, for recording and tests (SI units).
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
pub struct Truth {
    /// Time [s].
    pub t: f64,
    /// Ball centre in the plate frame [m]: origin at the panel centre, x along the 322 mm side.
    pub ball_plate_pos: [f64; 2],
    /// Ball velocity relative to the plate, in the plate frame [m/s].
    pub ball_plate_vel: [f64; 2],
    /// Ball centre in the world [m] (z up, origin at the cross-joint centre).
    pub ball_world: [f64; 3],
    /// Ball orientation, quaternion [x, y, z, w].
    pub ball_rotation: [f64; 4],
    /// Plate tilts [Φ, Θ] [rad].
    pub plate_tilt: [f64; 2],
    /// Servo arm angles [ϕ, θ] [rad].
    pub servo_angle: [f64; 2],
    /// Normal force on the panel over the last step [N].
    pub normal_force: f64,
    /// Whether the ball touched the plate in the last step.
    pub contact: bool,
    /// Whether the ball sits stuck in its dent of the film, the breakaway resistance holding
    /// it (`rolling_resistance`), rather than rolling.
    pub stuck: bool,
}
