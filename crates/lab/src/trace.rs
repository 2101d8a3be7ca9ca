//! What one run leaves behind: one row per control period (20 Hz), the series of the paper's
//! figures plus the plant's ground truth. The recorder (`ballplate-record`) writes it as
//! `.rrd` and CSV.

/// The run CSV's header line, without the line end: the schema `ballplate-record` writes a
/// trace in (positions mm, angles degrees), which `ballplate calibrate` reads back as recorded
/// trajectories and a rig's logger writes too.
pub const CSV_HEADER: &str = "t_s,\
x_sp_mm,y_sp_mm,\
x_true_mm,y_true_mm,vx_true_mm_s,vy_true_mm_s,\
x_panel_mm,y_panel_mm,\
x_filtered_mm,y_filtered_mm,\
x_kalman_mm,vx_kalman_mm_s,y_kalman_mm,vy_kalman_mm_s,\
u1_cmd_deg,u2_cmd_deg,u1_actual_deg,u2_actual_deg,\
compare_x_ticks,compare_y_ticks,\
tilt_phi_deg,tilt_theta_deg,\
normal_force_n,dropouts,rejected,displaced,stalled,contact,\
ball_world_x_m,ball_world_y_m,ball_world_z_m,\
fault,ball_lost,dead_axis_x,dead_axis_y";

/// The run CSV's one column that holds text, not a number: the faults acting in the period,
/// their kinds joined with `+` (empty for none).
pub const FAULT_COLUMN: &str = "fault";

use crate::faults::FaultSet;
use ballplate_control::LoopFlags;

/// One control period, sampled at the control tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceRow {
    /// Simulation time at the tick, s.
    pub t: f64,
    /// Set-point [x, y], m.
    pub setpoint: [f64; 2],
    /// True ball position on the plate [x, y], m (plate frame, from the panel centre).
    pub true_pos: [f64; 2],
    /// True ball velocity in the plate frame [ẋ, ẏ], m/s.
    pub true_vel: [f64; 2],
    /// Ball centre in world coordinates [x, y, z], m.
    pub ball_world: [f64; 3],
    /// Ball orientation in world coordinates, quaternion [x, y, z, w].
    pub ball_rotation: [f64; 4],
    /// Last raw panel reading of the period converted to metres (NaN when the panel saw no touch).
    pub panel_pos: [f64; 2],
    /// Output of the sample filters (mean or median of the period), m.
    pub filtered_pos: [f64; 2],
    /// Kalman estimate [x, ẋ, y, ẏ], m and m/s.
    pub kalman: [f64; 4],
    /// Servo-arm angles commanded by the controller [ϕ, θ], rad.
    pub u_cmd: [f64; 2],
    /// Compare values sent to the timer [x, y], ticks.
    pub compare: [u16; 2],
    /// Actual servo-arm angles at the tick [ϕ, θ], rad.
    pub u_actual: [f64; 2],
    /// Plate tilt angles [Φ, Θ], rad.
    pub plate_tilt: [f64; 2],
    /// Mean normal force of the ball on the plate over the period, N.
    pub normal_force: f64,
    /// Panel samples of this period that read no touch (0 or NaN).
    pub dropouts: u32,
    /// Panel samples of this period rejected as jumps.
    pub rejected: u32,
    /// Panel samples of this period displaced to a wrong location by the panel model.
    pub displaced: u32,
    /// True while the ball is in a stall (at rest outside the settling band while a
    /// set-point is held).
    pub stalled: bool,
    /// True while the ball touches the plate at the tick.
    pub contact: bool,
    /// The faults acting in the period that starts at the tick (`[[faults]]`).
    pub fault: FaultSet,
    /// What the tick's supervision rules decided: ball lost, dead axes.
    pub flags: LoopFlags,
}
