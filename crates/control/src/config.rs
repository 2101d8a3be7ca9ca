//! Plain-data configuration of the control loop. Everything is computed offline
//! (`ballplate-design`) and handed in; nothing here allocates.

/// Largest prediction horizon the literal MPC form can hold (Table 2's largest is 80).
pub const N_MAX: usize = 80;
/// Rows of Ã and V in the literal form: n_x · N_MAX.
pub const STATE_ROWS_MAX: usize = 4 * N_MAX;
/// Columns of K_nu in the literal form: n_y · N_MAX.
pub const OUTPUT_ROWS_MAX: usize = 2 * N_MAX;

/// The discrete model x(k+1) = A x(k) + B u(k), y(k) = C x(k) (eq. 19-20).
/// State [x, ẋ, y, ẏ] in m and m/s, input [ϕ, θ] in rad, output [x, y] in m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscreteModel {
    /// The state matrix A (4×4).
    pub a: [[f32; 4]; 4],
    /// The input matrix B (4×2).
    pub b: [[f32; 2]; 4],
    /// The output matrix C (2×4).
    pub c: [[f32; 4]; 2],
    /// Sampling time T_s in s.
    pub ts: f32,
}

/// Converts raw panel readings (ADC counts) into metres from the panel centre:
/// position = (count − count_at_centre) · metres_per_count, per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PanelCalibration {
    /// The count [x, y] the panel reads at its centre.
    pub count_at_centre: [f32; 2],
    /// Metres per count [x, y] (the sign follows the axis).
    pub metres_per_count: [f32; 2],
    /// Largest count the ADC can return (4095 for 12 bits); anything above is no reading.
    pub full_scale_counts: f32,
}

/// Which averaging filter closes the sample chain (§4.1: mean, eq. 37, or median).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Averaging {
    /// The mean of the period's accepted samples (eq. 37).
    Mean,
    /// Their median.
    Median,
}

/// The panel sample filters of §4.1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterConfig {
    /// The filter that closes the chain.
    pub averaging: Averaging,
    /// A sample farther than this from the last accepted one (m) is a false reading and is
    /// dropped.
    pub jump_threshold_m: f32,
    /// After this many consecutive jump rejections the filter accepts the reading: the ball
    /// really is elsewhere (it moved during a long dropout). 0 disables re-acquisition.
    pub reacquire_after: u16,
}

/// Steady-state Kalman filter on the discrete model: predictor–corrector with gain L (4×2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KalmanConfig {
    /// The steady-state gain L (4×2).
    pub l: [[f32; 2]; 4],
}

/// Limits of eq. 32-33 applied by the projection of eq. 36, per input, in rad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constraints {
    /// Lowest servo-arm angle u.
    pub u_min: [f32; 2],
    /// Highest servo-arm angle u.
    pub u_max: [f32; 2],
    /// Largest step down per period, Δu (negative).
    pub du_min: [f32; 2],
    /// Largest step up per period, Δu.
    pub du_max: [f32; 2],
}

/// One axis of a PID controller in the paper's parametrisation
/// u = K (e + (1/T_i)∫e dt + T_d de/dt), with e in millimetres and u in degrees.
/// `ti = f32::INFINITY` removes the integral part, `td = 0` the derivative part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidAxis {
    /// The proportional gain K, degrees per millimetre.
    pub k: f32,
    /// The integral time T_i, s.
    pub ti: f32,
    /// The derivative time T_d, s.
    pub td: f32,
}

/// Two independent single-loop PID controllers (Fig. 6), x → ϕ and y → θ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains {
    /// The x axis' (→ ϕ) and the y axis' (→ θ) controller.
    pub axes: [PidAxis; 2],
}

/// State feedback u = −K (x − x_sp), x_sp = [x_sp, 0, y_sp, 0].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateFeedbackGains {
    /// The gain K (2×4).
    pub k: [[f32; 4]; 2],
}

/// Eq. 34 collapsed for a set-point constant over the horizon:
/// Δu = K_sp (y_sp − d) − K_x x − K_v (B u(k−1) + ν),
/// with K_sp = K_nu Ĩ_y, K_x = K_nu C̃ Ã, K_v = K_nu C̃ V.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpcReduced {
    /// K_sp = K_nu Ĩ_y (2×2).
    pub k_sp: [[f32; 2]; 2],
    /// K_x = K_nu C̃ Ã (2×4).
    pub k_x: [[f32; 4]; 2],
    /// K_v = K_nu C̃ V (2×4).
    pub k_v: [[f32; 4]; 2],
}

/// Eq. 34 as the paper multiplies it online: Ã (4N×4), V (4N×4), K_nu (2×2N).
/// Rows past `n` are unused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpcLiteral {
    /// The prediction horizon N, at most [`N_MAX`].
    pub n: usize,
    /// Ã, the stacked powers of A (4N×4).
    pub a_tilde: [[f32; 4]; STATE_ROWS_MAX],
    /// V, the stacked sums of the powers of A (4N×4).
    pub v: [[f32; 4]; STATE_ROWS_MAX],
    /// K_nu, the first move of the unconstrained solution (2×2N).
    pub k_nu: [[f32; OUTPUT_ROWS_MAX]; 2],
}

/// The explicit MPC law in one of its two equivalent forms.
// The literal form is large (about 11 kB) by nature; without allocation it cannot be boxed,
// and a configuration is built once, so its size costs nothing per tick.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MpcLaw {
    /// The gains collapsed for a constant set-point (the flown form).
    Reduced(MpcReduced),
    /// The paper's online products.
    Literal(MpcLiteral),
}

/// The controller and its gains.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ControllerGains {
    /// Two single-loop PIDs (P, PI, PD, PID).
    Pid(PidGains),
    /// State feedback on the Kalman estimate (the LQRs).
    StateFeedback(StateFeedbackGains),
    /// The explicit MPC law (MPC1-3).
    Mpc(MpcLaw),
    /// No feedback: the tick leaves u where the caller sets it (open-loop experiments).
    OpenLoop,
}

/// Timer compare values from servo-arm angles, as in the paper's Listing 1:
/// CCR = u · ticks_per_degree · 180/π + offset, truncated to an integer and clamped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PwmScaling {
    /// Timer ticks per degree of servo-arm angle.
    pub ticks_per_degree: f32,
    /// The compare value [x, y] at a level arm.
    pub offset: [f32; 2],
    /// Lowest compare value [x, y] written.
    pub min_ticks: [u16; 2],
    /// Highest compare value [x, y] written.
    pub max_ticks: [u16; 2],
}

/// The limits of the loop's supervision rules (`supervision`), in control periods; 0 turns a
/// rule off. Not in the paper: its filters hold the last value through any dropout. The
/// design (`ballplate-design`) sets them from times in seconds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Supervision {
    /// A ball unseen on both axes for more than this many periods restarts the loop, which
    /// levels the plate.
    pub level_after_unseen_periods: u16,
    /// An axis with no touch for this many periods in a row while the other axis reads is
    /// flagged dead, levelled and ignored.
    pub dead_axis_after_periods: u16,
}

impl Supervision {
    /// Both rules off: the paper's loop, which holds the last value through any dropout.
    pub const OFF: Supervision = Supervision {
        level_after_unseen_periods: 0,
        dead_axis_after_periods: 0,
    };
}

/// Everything the control loop needs. Plain data, `Copy`, no allocation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopConfig {
    /// The discrete model the estimator and the controller use.
    pub model: DiscreteModel,
    /// ADC counts → metres.
    pub calibration: PanelCalibration,
    /// The panel sample filters.
    pub filters: FilterConfig,
    /// The Kalman gain.
    pub kalman: KalmanConfig,
    /// The controller and its gains.
    pub controller: ControllerGains,
    /// The limits of the projection.
    pub constraints: Constraints,
    /// Servo-arm angles → timer compare values.
    pub pwm: PwmScaling,
    /// The supervision rules.
    pub supervision: Supervision,
}

/// The paper's loop around a law: everything of a [`LoopConfig`] but the controller's gains.
/// What [`crate::ControlLoop::with_law`] takes for a law of its own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopSettings {
    /// The discrete model the estimator (and a law that predicts) uses.
    pub model: DiscreteModel,
    /// ADC counts → metres.
    pub calibration: PanelCalibration,
    /// The panel sample filters.
    pub filters: FilterConfig,
    /// The Kalman gain.
    pub kalman: KalmanConfig,
    /// The limits of the projection (eq. 36).
    pub constraints: Constraints,
    /// Servo-arm angles → timer compare values (Listing 1).
    pub pwm: PwmScaling,
    /// The supervision rules (ball lost, dead axis).
    pub supervision: Supervision,
}

impl LoopConfig {
    /// A configuration of zeros and an open loop, to read one into
    /// ([`crate::wire::decode_config_into`]); it controls nothing.
    pub const EMPTY: LoopConfig = LoopConfig {
        model: DiscreteModel {
            a: [[0.0; 4]; 4],
            b: [[0.0; 2]; 4],
            c: [[0.0; 4]; 2],
            ts: 0.0,
        },
        calibration: PanelCalibration {
            count_at_centre: [0.0; 2],
            metres_per_count: [0.0; 2],
            full_scale_counts: 0.0,
        },
        filters: FilterConfig {
            averaging: Averaging::Mean,
            jump_threshold_m: 0.0,
            reacquire_after: 0,
        },
        kalman: KalmanConfig { l: [[0.0; 2]; 4] },
        controller: ControllerGains::OpenLoop,
        constraints: Constraints {
            u_min: [0.0; 2],
            u_max: [0.0; 2],
            du_min: [0.0; 2],
            du_max: [0.0; 2],
        },
        pwm: PwmScaling {
            ticks_per_degree: 0.0,
            offset: [0.0; 2],
            min_ticks: [0; 2],
            max_ticks: [0; 2],
        },
        supervision: Supervision::OFF,
    };

    /// The loop's settings, without the controller's gains.
    pub fn settings(&self) -> LoopSettings {
        LoopSettings {
            model: self.model,
            calibration: self.calibration,
            filters: self.filters,
            kalman: self.kalman,
            constraints: self.constraints,
            pwm: self.pwm,
            supervision: self.supervision,
        }
    }
}

impl PwmScaling {
    /// The paper's board (Listing 1): 10 ticks per degree, offsets 1150 (x) and 1100 (y),
    /// clamped at 1300 above; 900 below is the servo's shortest pulse.
    pub const PAPER: PwmScaling = PwmScaling {
        ticks_per_degree: 10.0,
        offset: [1150.0, 1100.0],
        min_ticks: [900, 900],
        max_ticks: [1300, 1300],
    };
}

impl Constraints {
    /// Eq. 38-39: −20° ≤ ϕ, θ ≤ 20°; the paper sets no rate limit on Δu.
    pub fn paper() -> Constraints {
        let lim = 20.0f32.to_radians();
        Constraints {
            u_min: [-lim, -lim],
            u_max: [lim, lim],
            du_min: [f32::NEG_INFINITY, f32::NEG_INFINITY],
            du_max: [f32::INFINITY, f32::INFINITY],
        }
    }
}

impl PanelCalibration {
    /// Position in m from the panel centre of a raw reading on `axis` (0 = x, 1 = y). Says
    /// nothing about whether the reading is a touch (see `filters::no_touch_hold`).
    #[inline]
    pub fn position(&self, axis: usize, count: f32) -> f32 {
        let axis = axis.min(1);
        (count - self.count_at_centre[axis]) * self.metres_per_count[axis]
    }

    /// A 12-bit ADC spanning the 322 mm × 247 mm panel, centre at mid-scale.
    pub fn paper() -> PanelCalibration {
        PanelCalibration {
            count_at_centre: [2048.0, 2048.0],
            metres_per_count: [0.322 / 4096.0, 0.247 / 4096.0],
            full_scale_counts: 4095.0,
        }
    }
}

impl FilterConfig {
    /// Mean of n (eq. 37); a jump of more than 20 mm between consecutive samples is a false
    /// reading (the ball moves < 1 mm per 1 ms sample even at 0.5 m/s).
    pub fn paper() -> FilterConfig {
        FilterConfig {
            averaging: Averaging::Mean,
            jump_threshold_m: 0.020,
            reacquire_after: 25,
        }
    }
}
