//! Plant parameters: every number of the twin in one place, SI units, defaults = the paper's lab.
//!
//! Each default names its source. Values the paper does not print are our choice, marked
//! "chosen" with the reason; the lead calibrates them against the lab later.

pub use crate::per_axis::PerAxis;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;
use std::fmt;

/// All parameters of the plant.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PlantParams {
    /// The ball and its contact with the panel.
    pub ball: BallParams,
    /// The plate (the touch panel itself).
    pub plate: PlateParams,
    /// Servo-arm / rod linkage between servo shafts and plate.
    pub linkage: LinkageParams,
    /// The two servos.
    pub servo: ServoParams,
    /// The timer PWM that drives the servos.
    pub pwm: PwmParams,
    /// The resistive touch panel and its ADC.
    pub panel: PanelParams,
    /// Rapier settings.
    pub physics: PhysicsParams,
}

/// The ball, and the ball–panel contact pair (friction, restitution, rolling resistance).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct BallParams {
    /// Mass [kg]. Default 0.1: the paper (§4.1) needs at least 70 g for the panel and speaks of
    /// balls of 100 g or more.
    #[schemars(extend("x-unit" = "kg", "exclusiveMinimum" = 0))]
    pub mass_kg: f64,
    /// Density [kg/m³]; with the mass it gives the radius. Default 7850: carbon steel
    /// (physics handbook), a steel ball as used on such rigs; 100 g → r ≈ 14.5 mm.
    #[schemars(extend("x-unit" = "kg/m³", "exclusiveMinimum" = 0))]
    pub density_kg_m3: f64,
    /// Coulomb friction coefficient of the ball on the panel's PET top film. Default 0.3:
    /// polymer handbooks list PET on steel at about 0.2–0.4 (chosen mid-range). Rolling
    /// without slip on a tilt Φ needs μ ≥ (2/7) tan Φ, i.e. ≥ 0.05 at 10°.
    #[schemars(extend("x-unit" = "1", "minimum" = 0))]
    pub friction: f64,
    /// Coefficient of restitution of the ball on the panel. Default 0.5: chosen; steel on glass
    /// is ≈ 0.9, the PET film over the panel's air gap and spacer dots absorbs much more.
    #[schemars(extend("x-unit" = "1", "minimum" = 0, "maximum" = 1))]
    pub restitution: f64,
    /// Coefficient of rolling resistance μ_r (dimensionless; resisting torque ≤ μ_r N r).
    /// Default 0.001: the handbook value for a hardened steel ball on a hard surface (order
    /// 1e-3); the panel's PET top film over glass is stiff at a 1 N load. Calibrated once for
    /// all nine paper scenes: it makes MPC2's gentle moves stall (§5) while LQR2/3, which have
    /// no integral action, still stop within a 3 mm band (their stall offset is at most
    /// μ_r / ((d/L) K) ≈ 2.8 mm for K_2). A resting ball stays on any tilt with tan Φ < μ_r
    /// (0.057°, ≈ 0.4° of servo arm on the x axis). 0.005 and above make every controller
    /// without integral action stall far outside any band the paper's Table 4 could use.
    #[schemars(extend("x-unit" = "1", "minimum" = 0))]
    pub rolling_resistance: f64,
    /// Breakaway resistance μ_s ≥ μ_r of a ball at rest (dimensionless; holding torque
    /// ≤ μ_s N r): a resting ball sinks a little into the PET film and must climb out of its
    /// dent before it rolls, after which μ_r applies. Unset (the default): μ_s =
    /// `breakaway_ratio` × μ_r, which is μ_r when the ratio is unset too. Set it to study
    /// stick-slip: a ball held until the drive exceeds μ_s, then rolling against μ_r only.
    /// When set, it takes precedence over `breakaway_ratio`.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1", "minimum" = 0))]
    pub static_rolling_resistance: Option<f64>,
    /// Breakaway resistance as a multiple of the rolling resistance, μ_s/μ_r (dimensionless,
    /// 1 to 10), for a plant whose breakaway is known relative to its rolling: μ_s follows μ_r
    /// when a sweep or a fit changes μ_r. Unset: 1. Rolling bearings start at up to about
    /// twice their running torque (SKF, Rolling bearings catalogue, "Starting torque"), and a
    /// ball dwelling in a viscoelastic film sinks in further; 10 bounds what a ball that rolls
    /// at all could need. `static_rolling_resistance`, when set, gives μ_s instead.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1", "minimum" = 1, "maximum" = 10))]
    pub breakaway_ratio: Option<f64>,
    /// Half-width δ of the dent a resting ball presses into the panel's film [m]: a ball at
    /// rest stays stuck while its contact point stays within δ of where it came to rest (the
    /// plate turning under it, a servo step, rolls it a few µm inside the dent), and breaks away
    /// once it has rolled out (or the static load exceeds μ_s N r). Default 1.5e-4: the Hertz
    /// contact half-width a = (3 N r / 4 E*)^(1/3) of a 100 g steel ball (r = 14.5 mm, N ≈ 1 N)
    /// on PET (E ≈ 2-5 GPa gives 0.13-0.17 mm). Up to 2e-3: the top film bends over the
    /// panel's air gap, which widens the dent to the millimetre the spacer dots allow.
    #[schemars(extend("x-unit" = "m", "exclusiveMinimum" = 0, "maximum" = 0.002))]
    pub dent_half_width_m: f64,
    /// Viscous rolling resistance c [1/s]: a torque opposing the ball's rolling relative to
    /// the plate, proportional to the rolling speed, sized so that on a level plate (μ_r = 0)
    /// the rolling speed decays as e^(−c t) and on a tilt Φ the ball reaches the terminal
    /// speed (5/7) g sin Φ / c. It stands for the viscoelastic loss of a ball pressing a moving
    /// dent into the panel's polymer top film (hysteresis rolling resistance grows with
    /// speed), which the Coulomb μ_r alone leaves out. Acts only while the ball touches the
    /// plate. Default 0: no measurement of the film is at hand; `ballplate calibrate` fits it
    /// (`scenes/calibration/`).
    #[schemars(extend("x-unit" = "1/s", "minimum" = 0, "maximum" = 100))]
    pub viscous_rolling_s: f64,
}

impl Default for BallParams {
    fn default() -> Self {
        Self {
            mass_kg: 0.1,
            density_kg_m3: 7850.0,
            friction: 0.3,
            restitution: 0.5,
            rolling_resistance: 0.001,
            static_rolling_resistance: None,
            breakaway_ratio: None,
            dent_half_width_m: 1.5e-4,
            viscous_rolling_s: 0.0,
        }
    }
}

impl BallParams {
    /// The breakaway resistance μ_s: `static_rolling_resistance`, else `breakaway_ratio` × μ_r,
    /// else μ_r.
    pub fn breakaway_resistance(&self) -> f64 {
        self.static_rolling_resistance
            .unwrap_or(self.breakaway_ratio.unwrap_or(1.0) * self.rolling_resistance)
    }

    /// Radius of a solid sphere of this mass and density [m].
    pub fn radius_m(&self) -> f64 {
        (3.0 * self.mass_kg / (4.0 * std::f64::consts::PI * self.density_kg_m3)).cbrt()
    }
}

/// The plate: the 15" 4-wire resistive panel, mounted on a cross joint at its centre.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PlateParams {
    /// Extent along the plate's x axis [m]. Default 0.322 (§4.1: panel width 322 mm).
    #[schemars(extend("x-unit" = "m", "exclusiveMinimum" = 0))]
    pub width_m: f64,
    /// Extent along the plate's y axis [m]. Default 0.247 (§4.1: panel height 247 mm).
    #[schemars(extend("x-unit" = "m", "exclusiveMinimum" = 0))]
    pub height_m: f64,
    /// Thickness of the collision box [m]. Default 0.004: chosen, a 3 mm glass substrate plus
    /// film; only its top face matters (it sits at the cross-joint centre).
    #[schemars(extend("x-unit" = "m", "exclusiveMinimum" = 0))]
    pub thickness_m: f64,
    /// Tilt [Φ₀, Θ₀] of the rig itself [rad]: the plate's slope when the servos sit at their
    /// neutral pulses (a table that is not level, servo horns trimmed to 1 µs, a cross joint
    /// with play). Modelled as gravity turned by the same cross-joint rotation.
    #[schemars(extend("x-unit" = "rad"), inner(range(min = -0.1, max = 0.1)))]
    pub level_error_rad: [f64; 2],
}

impl Default for PlateParams {
    fn default() -> Self {
        Self {
            width_m: 0.322,
            height_m: 0.247,
            thickness_m: 0.004,
            level_error_rad: [0.0, 0.0],
        }
    }
}

/// The linkage of eq. 11-12 as built: servo arm d, rods attached at L_x, L_y from the cross
/// joint. What the plate does; a scene's controller is designed on its `[model]`, not on these.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct LinkageParams {
    /// Servo arm length d [m]. Default 0.024 (§2, below eq. 12).
    #[schemars(extend("x-unit" = "m", "exclusiveMinimum" = 0))]
    pub arm_m: f64,
    /// Rod attachment distance from the cross joint on the x axis L_x [m]. Default 0.165 (§2).
    #[schemars(extend("x-unit" = "m", "exclusiveMinimum" = 0))]
    pub rod_x_m: f64,
    /// Rod attachment distance from the cross joint on the y axis L_y [m]. Default 0.135 (§2).
    #[schemars(extend("x-unit" = "m", "exclusiveMinimum" = 0))]
    pub rod_y_m: f64,
}

impl Default for LinkageParams {
    fn default() -> Self {
        Self {
            arm_m: 0.024,
            rod_x_m: 0.165,
            rod_y_m: 0.135,
        }
    }
}

/// The servos (Hitec HS-5485HB class), axis order [x, y]. The settings of the servo's own
/// mechanics (`max_speed_rad_s`, `deadband_us`, `lag_s`, `backlash_deg`, `dead_time_s`,
/// `natural_frequency_rad_s`, `damping_ratio`) take one number for
/// both servos or an array [x, y]: the two servos drive rods of different lengths and carry
/// different loads.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ServoParams {
    /// Pulse width that puts the arm at ϕ = 0 (level plate) [µs]. Default [1150, 1100]: the
    /// firmware's offsets (Listing 1), so u = 0 is a level plate.
    #[schemars(extend("x-unit" = "µs"))]
    pub neutral_us: [f64; 2],
    /// Pulse width per degree of arm rotation [µs/°]. Default 10: the firmware's scaling
    /// (Listing 1: u·10·180/π).
    #[schemars(extend("x-unit" = "µs/°", "exclusiveMinimum" = 0))]
    pub us_per_degree: f64,
    /// Mechanical travel limits of the arm about its neutral [rad]. Default ±30°: the servo's
    /// 60° rotational range (§4.1), centred on the level-plate position.
    #[schemars(extend("x-unit" = "rad", "minimum" = -FRAC_PI_2, "maximum" = FRAC_PI_2))]
    pub travel_min_rad: f64,
    /// Upper travel limit [rad]. Default +30° (see `travel_min_rad`).
    #[schemars(extend("x-unit" = "rad", "minimum" = -FRAC_PI_2, "maximum" = FRAC_PI_2))]
    pub travel_max_rad: f64,
    /// Maximum arm speed [rad/s]. Default 60°/0.2 s = 5.236 rad/s (§4.1 and the HS-5485HB
    /// data sheet at 4.8 V, no load).
    #[schemars(extend("x-unit" = "rad/s", "exclusiveMinimum" = 0))]
    pub max_speed_rad_s: PerAxis,
    /// Dead band width [µs]: the servo does not move while the commanded pulse is within ±half
    /// of it from the arm's position, and stops as soon as it gets inside. Default 5 µs:
    /// Hitec's data sheets list the dead band width this way (HS-311 sheet: 5 µs); the
    /// HS-5485HB value was not found, so the family value is used.
    #[schemars(extend("x-unit" = "µs", "minimum" = 0))]
    pub deadband_us: PerAxis,
    /// First-order time constant of the arm's approach [s]; 0 = pure rate limit; not used when
    /// `natural_frequency_rad_s` makes the approach second order. Default 0:
    /// a digital servo's position loop runs at the rate limit until it is within a fraction of
    /// a degree of the target, far below what the 50 ms control period can see.
    #[schemars(extend("x-unit" = "s", "minimum" = 0, "maximum" = 1))]
    pub lag_s: PerAxis,
    /// Gear backlash [°]: total play between the servo's gear train and its output arm. The
    /// arm does not move until the gears have crossed the play, then follows them half the
    /// play behind (a dead zone with hysteresis on the arm angle); a reversing command loses
    /// the whole play before the arm turns back. Default 0: the data sheet prints none;
    /// nylon/Karbonite-geared hobby servos show a fraction of a degree to about 1° of play at
    /// the horn (`ballplate calibrate` fits it).
    #[schemars(extend("x-unit" = "°", "minimum" = 0, "maximum" = 10))]
    pub backlash_deg: PerAxis,
    /// Dead time between a pulse's arrival and the servo acting on it [s], beside the lag: a
    /// digital servo measures the pulse at its falling edge and acts at its own processor's next
    /// cycle; the gear train and the motor's electrical time add to it. Default 0. At most
    /// 0.05: a servo acting more than two and a half 50 Hz frames after its pulse would be
    /// seen to lag by eye.
    #[schemars(extend("x-unit" = "s", "minimum" = 0, "maximum" = 0.05))]
    pub dead_time_s: PerAxis,
    /// Natural frequency of a second-order position loop [rad/s]; 0 = the first-order approach
    /// of `lag_s`. A servo's motor drives its gears and the rod, plate and ball's inertia
    /// through a loop that overshoots and rings when underdamped (ë = −ω² e − 2ζω ė within the
    /// rate limit; inside the dead band only the damping acts, so the arm may coast through it).
    /// Default 0. With it set, the loop is the servo's approach and `lag_s` (the first-order
    /// model's) is not used. At most 500: a loop above 80 Hz rings faster than the 1 ms physics
    /// step resolves.
    #[schemars(extend("x-unit" = "rad/s", "minimum" = 0, "maximum" = 500))]
    pub natural_frequency_rad_s: PerAxis,
    /// Damping ratio ζ of the second-order loop (with `natural_frequency_rad_s`): below 1 the
    /// arm overshoots a small step by exp(−πζ/√(1 − ζ²)). Default 1 (critically damped).
    #[schemars(extend("x-unit" = "1", "minimum" = 0.05, "maximum" = 5))]
    pub damping_ratio: PerAxis,
}

impl Default for ServoParams {
    fn default() -> Self {
        Self {
            neutral_us: [1150.0, 1100.0],
            us_per_degree: 10.0,
            travel_min_rad: -30f64.to_radians(),
            travel_max_rad: 30f64.to_radians(),
            max_speed_rad_s: PerAxis::both(60f64.to_radians() / 0.2),
            deadband_us: PerAxis::both(5.0),
            lag_s: PerAxis::both(0.0),
            backlash_deg: PerAxis::both(0.0),
            dead_time_s: PerAxis::both(0.0),
            natural_frequency_rad_s: PerAxis::both(0.0),
            damping_ratio: PerAxis::both(1.0),
        }
    }
}

/// The timer PWM (TIM2 on the STM32F401).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PwmParams {
    /// Frame period [s]. Default 0.02 (§4.1: 20 ms pulse cycle, 50 Hz).
    #[schemars(extend("x-unit" = "s", "exclusiveMinimum" = 0))]
    pub frame_period_s: f64,
    /// Time of the first frame boundary after t = 0 minus one frame, i.e. frames start at
    /// phase + k·period [s]. Default 0: chosen; TIM2 and TIM3 are free-running.
    #[schemars(extend("x-unit" = "s", "minimum" = 0))]
    pub frame_phase_s: f64,
    /// Length of one compare tick [µs]. Default 1 (Listing 1: CCR counts microseconds).
    #[schemars(extend("x-unit" = "µs", "exclusiveMinimum" = 0))]
    pub tick_us: f64,
    /// Shortest pulse the servo accepts [µs]. Default 900 (§4.1: 900–2100 µs).
    #[schemars(extend("x-unit" = "µs", "exclusiveMinimum" = 0))]
    pub min_pulse_us: f64,
    /// Longest pulse the servo accepts [µs]. Default 2100 (§4.1).
    #[schemars(extend("x-unit" = "µs", "exclusiveMinimum" = 0))]
    pub max_pulse_us: f64,
}

impl Default for PwmParams {
    fn default() -> Self {
        Self {
            frame_period_s: 0.02,
            frame_phase_s: 0.0,
            tick_us: 1.0,
            min_pulse_us: 900.0,
            max_pulse_us: 2100.0,
        }
    }
}

/// The 4-wire resistive panel and the 12-bit ADC that reads it (see [`crate::panel`]).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PanelParams {
    /// ADC resolution [bits]. Default 12 (§4.1: the STM32F401's 12-bit ADC).
    #[schemars(extend("x-unit" = "bit", "minimum" = 1, "maximum" = 16))]
    pub adc_bits: u32,
    /// Gaussian read noise, σ [counts]. Default 2: chosen, a few LSB for a high-impedance
    /// divider read by an unbuffered SAR ADC (≈ 0.16 mm on x).
    #[schemars(extend("x-unit" = "ADC count", "minimum" = 0))]
    pub noise_counts: f64,
    /// Contact force below which the films do not touch: no reading [N]. Default 0.45: chosen
    /// so that a 70 g ball (0.69 N, the paper's minimum, §4.1) is above it at rest.
    #[schemars(extend("x-unit" = "N", "minimum" = 0))]
    pub touch_threshold_n: f64,
    /// Width of the marginal band above the threshold [N], where readings are often displaced
    /// or lost. Default 0.35: chosen, so the band ends at 0.80 N, below a 100 g ball at rest
    /// (0.98 N) — the paper: errors "very rare" at rest with 100 g.
    #[schemars(extend("x-unit" = "N", "minimum" = 0))]
    pub marginal_band_n: f64,
    /// Probability of a displaced reading at the threshold, falling linearly to 0 at the top of
    /// the band. Default 0.3: chosen.
    #[schemars(extend("x-unit" = "1", "minimum" = 0, "maximum" = 1))]
    pub marginal_displaced_prob: f64,
    /// Probability of a lost reading (no touch) at the threshold, falling linearly to 0 at the
    /// top of the band. Default 0.3: chosen.
    #[schemars(extend("x-unit" = "1", "minimum" = 0, "maximum" = 1))]
    pub marginal_dropout_prob: f64,
    /// Per-sample probability of a lost reading with the ball at rest. Default 2e-4: chosen,
    /// "very rarely" (§4.1).
    #[schemars(extend("x-unit" = "1", "minimum" = 0, "maximum" = 1))]
    pub rest_dropout_prob: f64,
    /// Per-sample probability of a displaced reading with the ball at rest. Default 2e-4:
    /// chosen, "very rarely" (§4.1).
    #[schemars(extend("x-unit" = "1", "minimum" = 0, "maximum" = 1))]
    pub rest_displaced_prob: f64,
    /// Growth of the lost-reading probability with rolling speed [per m/s]. Default 0.2:
    /// chosen, "quite often" while rolling (§4.1): 2 % of samples at 0.1 m/s.
    #[schemars(extend("x-unit" = "s/m", "minimum" = 0))]
    pub dropout_per_speed: f64,
    /// Growth of the displaced-reading probability with rolling speed [per m/s]. Default 0.1:
    /// chosen, 1 % of samples at 0.1 m/s.
    #[schemars(extend("x-unit" = "s/m", "minimum" = 0))]
    pub displaced_per_speed: f64,
    /// Fraction of lost readings reported as NaN (the rest as 0.0). Default 0.5: the paper
    /// reports both (§4.1) without a ratio.
    #[schemars(extend("x-unit" = "1", "minimum" = 0, "maximum" = 1))]
    pub nan_fraction: f64,
    /// Scale error of the panel's reading per axis [x, y]: the counts grow by (1 + s) times
    /// what the firmware's counts-to-metres conversion assumes (films whose resistance is not
    /// uniform, electrodes set in from the edges, a calibration off). Default 0. At most ±0.2:
    /// a calibration of counts to millimetres that is off by a fifth would be seen by eye.
    #[schemars(extend("x-unit" = "1", "minimum" = -0.2, "maximum" = 0.2))]
    pub scale_error: PerAxis,
    /// Nonlinearity of the panel's reading per axis [x, y]: the largest deviation of the
    /// reading from a straight line, as a fraction of the panel's size along the axis, shaped
    /// as an odd cubic bow that vanishes at the centre and at the edges. Default 0. At most
    /// 0.05: 4-wire resistive panels are specified to about 1.5 % linearity.
    #[schemars(extend("x-unit" = "1", "minimum" = -0.05, "maximum" = 0.05))]
    pub linearity_error: PerAxis,
    /// Slow read noise, σ [counts]: interference slower than the 1 ms samples (the servos'
    /// current pulses and the mains picked up by the panel's high-impedance divider: "very
    /// sensitive to disturbances", §4.1), which the mean of a period's samples (eq. 37) does
    /// not average away as it does the white `noise_counts`. An Ornstein-Uhlenbeck process
    /// per axis with correlation time `slow_noise_time_s`, added to the reading. Default 0. At
    /// most 20 (1.6 mm on x, 1σ): chosen, half the settling band.
    #[schemars(extend("x-unit" = "ADC count", "minimum" = 0, "maximum" = 20))]
    pub slow_noise_counts: f64,
    /// Correlation time of the slow read noise [s]. Default 0.05: chosen, one control period.
    /// From 1 ms (white at the sampling rate) to 10 s (a drift).
    #[schemars(extend("x-unit" = "s", "minimum" = 0.001, "maximum" = 10))]
    pub slow_noise_time_s: f64,
    /// Read noise that grows with motion, σ per unit of the ball's speed [counts per m/s]:
    /// a rolling ball skips on the top film and its contact resistance varies, so the reading
    /// wanders while it rolls and is clean at rest (§4.1: errors "very rarely" at rest, "quite
    /// often" while rolling; readings that "bounce" while a ball rolls and settle when it stops,
    /// as users of such panels report). An Ornstein-Uhlenbeck process per axis whose innovation
    /// is scaled by the speed, s ← a s + k v √(1 − a²) ξ, correlation time
    /// `motion_noise_time_s`: at a steady speed v it has σ = k v, and at rest it dies away.
    /// Default 0 (off). At most 2000: at 0.1 m/s, the paper's rolling speeds, σ would be 200
    /// counts (16 mm on x) and the mean of 50 independent samples would keep 2.2 mm of it,
    /// where §4.1 says the mean of n = 50 removes every measurement error.
    #[schemars(extend("x-unit" = "ADC count s/m", "minimum" = 0, "maximum" = 2000))]
    pub motion_noise_counts_per_m_s: f64,
    /// Correlation time of the motion noise [s]. Default 0.002: chosen, a few samples, so
    /// that the mean of a period's 50 samples removes most of it but the mean of fewer does
    /// not (§4.1: n = 50 "the smallest one that is able to eliminate all measurement
    /// errors"). From 0.1 ms (white at the 1 ms samples) to 50 ms (one period).
    #[schemars(extend("x-unit" = "s", "minimum" = 0.0001, "maximum" = 0.05))]
    pub motion_noise_time_s: f64,
    /// Mains hum picked up by the panel's floating film, amplitude per sample [counts]: the
    /// high-impedance divider ("very sensitive to disturbances", §4.1) read through an
    /// unpulled input (Table 1) takes the mains field as any unshielded high-impedance node
    /// does. A sinusoid of frequency `hum_hz` per axis, a phase of its own per axis and seed,
    /// added to every touch reading. At 50 Hz and 20 Hz control, 2.5 cycles fall in each
    /// period: the mean of a period's samples keeps a residual that changes sign every period
    /// (the loop's Nyquist frequency), 2 sin(2.5π)/(50 sin(0.05π)) ≈ 0.128 of the amplitude
    /// at most for n = 50 over 50 ms, more for the mean of fewer, all of it for one sample. The
    /// same at rest as in motion, and bounded: it moves a reading by at most its amplitude.
    /// Default 0 (off). At most 100 (8 mm on x per sample): the mean of 50 then leaves up to
    /// 1 mm, twice the reading-error bound, where §4.1 says n = 50 removes every error.
    #[schemars(extend("x-unit" = "ADC count", "minimum" = 0, "maximum" = 100))]
    pub hum_counts: f64,
    /// Frequency of the mains hum [Hz]. Default 50: the paper's lab is in Poland, on the 50 Hz
    /// grid. Off nominal by δf (a grid wanders by some ±0.05 Hz) the residual's size beats
    /// with a period of 1 / (2 δf): 10 s at 0.05 Hz. From 45 to 65 Hz: either grid, off
    /// nominal by more than any grid runs.
    #[schemars(extend("x-unit" = "Hz", "minimum" = 45, "maximum" = 65))]
    pub hum_hz: f64,
}

impl Default for PanelParams {
    fn default() -> Self {
        Self {
            adc_bits: 12,
            noise_counts: 2.0,
            touch_threshold_n: 0.45,
            marginal_band_n: 0.35,
            marginal_displaced_prob: 0.3,
            marginal_dropout_prob: 0.3,
            rest_dropout_prob: 2e-4,
            rest_displaced_prob: 2e-4,
            dropout_per_speed: 0.2,
            displaced_per_speed: 0.1,
            nan_fraction: 0.5,
            scale_error: PerAxis::both(0.0),
            linearity_error: PerAxis::both(0.0),
            slow_noise_counts: 0.0,
            slow_noise_time_s: 0.05,
            motion_noise_counts_per_m_s: 0.0,
            motion_noise_time_s: 0.002,
            hum_counts: 0.0,
            hum_hz: 50.0,
        }
    }
}

/// Rapier and integration settings.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsParams {
    /// Physics step [s]. Default 0.001: 50 steps per 50 ms control period, one panel sample
    /// per step (n = 50, §4.1).
    #[schemars(extend("x-unit" = "s", "exclusiveMinimum" = 0, "maximum" = 0.01))]
    pub dt_s: f64,
    /// Gravity [m/s²]. Default 9.80665 (standard gravity; reproduces C_x, C_y of eq. 13-14).
    #[schemars(extend("x-unit" = "m/s²", "exclusiveMinimum" = 0))]
    pub gravity_m_s2: f64,
    /// Rapier's `length_unit` [m]: the size its tolerances are scaled to. Default 0.03,
    /// about the ball's diameter; Rapier's 1 m default would allow 5 mm of penetration slop
    /// and 2 cm of speculative margin around a 14.5 mm ball.
    #[schemars(extend("x-unit" = "m", "minimum" = 0.001, "maximum" = 1))]
    pub length_unit_m: f64,
    /// Natural frequency of Rapier's soft contact [Hz]. Default 300: chosen; Rapier's 30 Hz
    /// lets a resting 100 g ball sink ≈ g/ω² = 0.28 mm into the plate, which shortens the
    /// rolling radius by 2 % and slows rolling by 1 %; at 300 Hz the sink is ≈ 3 µm. (The real
    /// steel-on-film contact is stiffer still.)
    #[schemars(extend("x-unit" = "Hz", "exclusiveMinimum" = 0))]
    pub contact_frequency_hz: f64,
    /// Damping ratio of Rapier's soft contact. Default 10 (Rapier's default).
    #[schemars(extend("x-unit" = "1", "exclusiveMinimum" = 0))]
    pub contact_damping_ratio: f64,
    /// Rapier solver iterations. Default 4 (Rapier's default; one contact converges at once).
    #[schemars(extend("x-unit" = "1", "minimum" = 1, "maximum" = 64))]
    pub solver_iterations: u32,
    /// Rapier contact recycling. Default false: with it on, a ball resting on the plate keeps
    /// its old contact normal while the plate tilts and never rolls away (DESIGN.md).
    pub contact_recycling: bool,
    /// Continuous collision detection on the ball. Default true, so a dropped or fast ball
    /// cannot tunnel through the thin plate.
    pub ccd: bool,
    /// Ball speed above which the run counts as diverged [m/s]. Default 10: chosen, ten times
    /// anything the rig can produce (a 5 cm drop lands at 1 m/s).
    #[schemars(extend("x-unit" = "m/s", "exclusiveMinimum" = 0))]
    pub diverged_speed_m_s: f64,
}

impl Default for PhysicsParams {
    fn default() -> Self {
        Self {
            dt_s: 0.001,
            gravity_m_s2: 9.80665,
            length_unit_m: 0.03,
            contact_frequency_hz: 300.0,
            contact_damping_ratio: 10.0,
            solver_iterations: 4,
            contact_recycling: false,
            ccd: true,
            diverged_speed_m_s: 10.0,
        }
    }
}

/// A parameter that is out of range; `Display` names the key and the value.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// Dotted key, e.g. `ball.mass_kg`.
    pub key: String,
    /// What was expected.
    pub expected: String,
    /// The offending value, as text.
    pub got: String,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} must be {}, got {}",
            self.key, self.expected, self.got
        )
    }
}

impl std::error::Error for ParamError {}

fn err(key: &str, expected: &str, got: impl fmt::Display) -> ParamError {
    ParamError {
        key: key.to_string(),
        expected: expected.to_string(),
        got: got.to_string(),
    }
}

fn positive(key: &str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(err(key, "> 0 and finite", v))
    }
}

fn non_negative(key: &str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(err(key, ">= 0 and finite", v))
    }
}

fn probability(key: &str, v: f64) -> Result<(), ParamError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(err(key, "in [0, 1]", v))
    }
}

fn finite(key: &str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(err(key, "finite", v))
    }
}

impl PlantParams {
    /// Gravity in the rig's frame [m/s²]: straight down, turned by the rig's level error.
    pub fn gravity_vector(&self) -> rapier3d::math::glamx::DVec3 {
        let down = rapier3d::math::glamx::DVec3::new(0.0, 0.0, -self.physics.gravity_m_s2);
        crate::linkage::plate_rotation(self.plate.level_error_rad).inverse() * down
    }

    /// Checks every parameter; the error names the first bad key.
    pub fn validate(&self) -> Result<(), ParamError> {
        let b = &self.ball;
        positive("ball.mass_kg", b.mass_kg)?;
        positive("ball.density_kg_m3", b.density_kg_m3)?;
        non_negative("ball.friction", b.friction)?;
        probability("ball.restitution", b.restitution)?;
        non_negative("ball.rolling_resistance", b.rolling_resistance)?;
        non_negative("ball.viscous_rolling_s", b.viscous_rolling_s)?;
        if b.viscous_rolling_s > 100.0 {
            return Err(err(
                "ball.viscous_rolling_s",
                "at most 100 1/s (a ball that stops within 10 ms of rolling)",
                b.viscous_rolling_s,
            ));
        }
        if let Some(mu_s) = b.static_rolling_resistance
            && !(mu_s.is_finite() && mu_s >= b.rolling_resistance)
        {
            return Err(err(
                "ball.static_rolling_resistance",
                "finite and >= ball.rolling_resistance",
                mu_s,
            ));
        }

        if let Some(ratio) = b.breakaway_ratio
            && !(ratio.is_finite() && (1.0..=10.0).contains(&ratio))
        {
            return Err(err(
                "ball.breakaway_ratio",
                "between 1 and 10 (breakaway over rolling resistance)",
                ratio,
            ));
        }

        positive("ball.dent_half_width_m", b.dent_half_width_m)?;
        if b.dent_half_width_m > 0.002 {
            return Err(err(
                "ball.dent_half_width_m",
                "at most 0.002 m (the film's bend over the panel's air gap)",
                b.dent_half_width_m,
            ));
        }

        let p = &self.plate;
        positive("plate.width_m", p.width_m)?;
        positive("plate.height_m", p.height_m)?;
        positive("plate.thickness_m", p.thickness_m)?;
        for (i, e) in p.level_error_rad.iter().enumerate() {
            if !(e.is_finite() && e.abs() <= 0.1) {
                return Err(err(
                    &format!("plate.level_error_rad[{i}]"),
                    "finite, at most 0.1 rad in magnitude",
                    e,
                ));
            }
        }
        let r = b.radius_m();
        // Either side may be the wrong one: name the plate's shorter side and the ball keys.
        if 2.0 * r >= p.width_m.min(p.height_m) {
            let (key, side) = if p.width_m <= p.height_m {
                ("plate.width_m", p.width_m)
            } else {
                ("plate.height_m", p.height_m)
            };
            return Err(err(
                key,
                &format!(
                    "larger than the ball's diameter {} m (from ball.mass_kg and ball.density_kg_m3)",
                    2.0 * r
                ),
                side,
            ));
        }

        let l = &self.linkage;
        positive("linkage.arm_m", l.arm_m)?;
        positive("linkage.rod_x_m", l.rod_x_m)?;
        positive("linkage.rod_y_m", l.rod_y_m)?;
        if l.arm_m >= l.rod_x_m {
            return Err(err("linkage.arm_m", "< linkage.rod_x_m", l.arm_m));
        }
        if l.arm_m >= l.rod_y_m {
            return Err(err("linkage.arm_m", "< linkage.rod_y_m", l.arm_m));
        }

        let s = &self.servo;
        finite("servo.neutral_us[0]", s.neutral_us[0])?;
        finite("servo.neutral_us[1]", s.neutral_us[1])?;
        positive("servo.us_per_degree", s.us_per_degree)?;
        finite("servo.travel_min_rad", s.travel_min_rad)?;
        finite("servo.travel_max_rad", s.travel_max_rad)?;
        if s.travel_min_rad >= s.travel_max_rad {
            return Err(err(
                "servo.travel_min_rad",
                "< servo.travel_max_rad",
                s.travel_min_rad,
            ));
        }
        // The arm must stay on its side of the shaft; the error names the limit that does not.
        for (key, v) in [
            ("servo.travel_min_rad", s.travel_min_rad),
            ("servo.travel_max_rad", s.travel_max_rad),
        ] {
            if v.abs() > std::f64::consts::FRAC_PI_2 {
                return Err(err(
                    key,
                    "within ±π/2 (the arm must stay on its side of the shaft)",
                    v,
                ));
            }
        }
        for axis in 0..2 {
            let key = |k: &str| format!("servo.{k}[{axis}]");
            positive(&key("max_speed_rad_s"), s.max_speed_rad_s.of(axis))?;
            non_negative(&key("deadband_us"), s.deadband_us.of(axis))?;
            non_negative(&key("lag_s"), s.lag_s.of(axis))?;
            if s.lag_s.of(axis) > 1.0 {
                return Err(err(
                    &key("lag_s"),
                    "at most 1 s (a servo slower than that cannot hold a ball)",
                    s.lag_s.of(axis),
                ));
            }
            non_negative(&key("dead_time_s"), s.dead_time_s.of(axis))?;
            if s.dead_time_s.of(axis) > 0.05 {
                return Err(err(
                    &key("dead_time_s"),
                    "at most 0.05 s",
                    s.dead_time_s.of(axis),
                ));
            }
            let w = s.natural_frequency_rad_s.of(axis);
            if !(0.0..=500.0).contains(&w) {
                return Err(err(
                    &key("natural_frequency_rad_s"),
                    "within [0, 500] rad/s (0 = the first-order approach)",
                    w,
                ));
            }
            let z = s.damping_ratio.of(axis);
            if !(0.05..=5.0).contains(&z) {
                return Err(err(&key("damping_ratio"), "within [0.05, 5]", z));
            }
            non_negative(&key("backlash_deg"), s.backlash_deg.of(axis))?;
            if s.backlash_deg.of(axis) > 10.0 {
                return Err(err(
                    &key("backlash_deg"),
                    "at most 10° (a sixth of the servo's travel)",
                    s.backlash_deg.of(axis),
                ));
            }
        }

        let w = &self.pwm;
        positive("pwm.frame_period_s", w.frame_period_s)?;
        non_negative("pwm.frame_phase_s", w.frame_phase_s)?;
        positive("pwm.tick_us", w.tick_us)?;
        positive("pwm.min_pulse_us", w.min_pulse_us)?;
        positive("pwm.max_pulse_us", w.max_pulse_us)?;
        if w.min_pulse_us >= w.max_pulse_us {
            return Err(err(
                "pwm.min_pulse_us",
                "< pwm.max_pulse_us",
                w.min_pulse_us,
            ));
        }
        // A pulse must fit in its frame; this also keeps the number of frames per physics step
        // bounded (a picosecond frame would make a run take hours).
        if w.frame_period_s * 1e6 <= w.max_pulse_us {
            return Err(err(
                "pwm.frame_period_s",
                "longer than the longest pulse (pwm.max_pulse_us)",
                w.frame_period_s,
            ));
        }

        let a = &self.panel;
        if !(1..=16).contains(&a.adc_bits) {
            return Err(err("panel.adc_bits", "in 1..=16", a.adc_bits));
        }
        non_negative("panel.noise_counts", a.noise_counts)?;
        non_negative("panel.touch_threshold_n", a.touch_threshold_n)?;
        non_negative("panel.marginal_band_n", a.marginal_band_n)?;
        probability("panel.marginal_displaced_prob", a.marginal_displaced_prob)?;
        probability("panel.marginal_dropout_prob", a.marginal_dropout_prob)?;
        probability("panel.rest_dropout_prob", a.rest_dropout_prob)?;
        probability("panel.rest_displaced_prob", a.rest_displaced_prob)?;
        non_negative("panel.dropout_per_speed", a.dropout_per_speed)?;
        non_negative("panel.displaced_per_speed", a.displaced_per_speed)?;
        probability("panel.nan_fraction", a.nan_fraction)?;
        if !(0.0..=20.0).contains(&a.slow_noise_counts) {
            return Err(err(
                "panel.slow_noise_counts",
                "in [0, 20] counts",
                a.slow_noise_counts,
            ));
        }
        if !(0.001..=10.0).contains(&a.slow_noise_time_s) {
            return Err(err(
                "panel.slow_noise_time_s",
                "in [0.001, 10] s",
                a.slow_noise_time_s,
            ));
        }
        if !(0.0..=2000.0).contains(&a.motion_noise_counts_per_m_s) {
            return Err(err(
                "panel.motion_noise_counts_per_m_s",
                "in [0, 2000] counts per m/s",
                a.motion_noise_counts_per_m_s,
            ));
        }
        if !(0.0001..=0.05).contains(&a.motion_noise_time_s) {
            return Err(err(
                "panel.motion_noise_time_s",
                "in [0.0001, 0.05] s",
                a.motion_noise_time_s,
            ));
        }
        if !(0.0..=100.0).contains(&a.hum_counts) {
            return Err(err("panel.hum_counts", "in [0, 100] counts", a.hum_counts));
        }
        if !(45.0..=65.0).contains(&a.hum_hz) {
            return Err(err("panel.hum_hz", "in [45, 65] Hz", a.hum_hz));
        }
        for axis in 0..2 {
            let (scale, bow) = (a.scale_error.of(axis), a.linearity_error.of(axis));
            if !(scale.is_finite() && scale.abs() <= 0.2) {
                return Err(err(
                    &format!("panel.scale_error[{axis}]"),
                    "within ±0.2",
                    scale,
                ));
            }
            if !(bow.is_finite() && bow.abs() <= 0.05) {
                return Err(err(
                    &format!("panel.linearity_error[{axis}]"),
                    "within ±0.05",
                    bow,
                ));
            }
        }

        let h = &self.physics;
        positive("physics.dt_s", h.dt_s)?;
        if h.dt_s > 0.01 {
            return Err(err(
                "physics.dt_s",
                "<= 0.01 (a 15 mm ball needs short steps)",
                h.dt_s,
            ));
        }
        positive("physics.gravity_m_s2", h.gravity_m_s2)?;
        if !(1e-3..=1.0).contains(&h.length_unit_m) {
            return Err(err(
                "physics.length_unit_m",
                "in 0.001..=1 m (the scale of the ball; Rapier's default is 1 m)",
                h.length_unit_m,
            ));
        }
        positive("physics.contact_frequency_hz", h.contact_frequency_hz)?;
        positive("physics.contact_damping_ratio", h.contact_damping_ratio)?;
        // One contact converges in one iteration; thousands would only make a run crawl.
        if !(1..=64).contains(&h.solver_iterations) {
            return Err(err(
                "physics.solver_iterations",
                "in 1..=64",
                h.solver_iterations,
            ));
        }
        positive("physics.diverged_speed_m_s", h.diverged_speed_m_s)?;
        Ok(())
    }
}
