//! A user's own controller for the ball-on-plate rig, written outside the core crate against
//! its one interface, [`ballplate_control::Controller`]: an LQR with integral action (LQI).
//!
//! The paper's LQRs (eq. 40-42) feed back [x − x_sp, ẋ] per axis. A rig that is not level
//! (`plant.plate.level_error_rad`) pushes the ball with a constant g·sin(lean) that such a
//! feedback can only balance with a constant error: the ball rests a few millimetres off the
//! set-point. The LQI adds per axis the integral of the tracking error,
//! z(k+1) = z(k) + T_s (x(k) − x_sp), and feeds it back too, u = −K [x − x_sp, ẋ, z], which
//! drives that error to zero.
//!
//! Everything else is the paper's loop, reused from the core: the panel filters (§4.1), the
//! Kalman filter, the supervision rules, the projection onto the constraints (eq. 36) and the
//! PWM scaling (Listing 1). The integral stops while the projection or the timer's range
//! clips the input (anti-windup), so a long saturation does not leave a large integral behind.
//!
//! `#![no_std]`, no allocation, no panic on any input: the same code runs on the twin, in the
//! firmware and in the processor-in-the-loop image. The offline design (feature `design`,
//! std) computes the gains by dlqr on the augmented model ([`design`]).
#![no_std]
#![forbid(unsafe_code)]
// Every public item says what it is (CI's clippy turns the warning into an error).
#![warn(missing_docs)]
// Loops over the two axes [x, y] index several arrays at once; indices read best there.
#![allow(clippy::needless_range_loop)]

#[cfg(feature = "design")]
extern crate std;

#[cfg(feature = "design")]
pub mod design;

use ballplate_control::filters::{PanelFilter, SAMPLES_MAX};
use ballplate_control::kalman::Kalman;
use ballplate_control::linalg::is_decoupled;
use ballplate_control::projection::project_onto_constraints;
use ballplate_control::pwm::compare_values;
use ballplate_control::supervision::Supervisor;
use ballplate_control::{
    Constraints, Controller, DiscreteModel, FilterConfig, KalmanConfig, LoopConfig,
    PanelCalibration, PwmScaling, Supervision, TickOutput,
};

/// Words of [`LqiGains`] on the processor-in-the-loop wire (six f32 as their bits).
pub const GAIN_WORDS: usize = 6;

/// The LQI's gains: per axis [x, y] the row [k_e, k_v, k_z] of u = −(k_e e + k_v ẋ + k_z z),
/// e = position − set-point in m, ẋ in m/s, z = Σ T_s e in m·s, u in rad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LqiGains {
    /// Rows [k_e, k_v, k_z] for the x axis (ϕ) and the y axis (θ).
    pub k: [[f32; 3]; 2],
}

impl LqiGains {
    /// The gains as the wire carries them: the six floats' bits, x row first.
    pub fn to_words(&self) -> [u32; GAIN_WORDS] {
        let k = &self.k;
        [k[0][0], k[0][1], k[0][2], k[1][0], k[1][1], k[1][2]].map(f32::to_bits)
    }

    /// Reads [`LqiGains::to_words`]; `None` unless exactly [`GAIN_WORDS`] words.
    pub fn from_words(words: &[u32]) -> Option<LqiGains> {
        let w: &[u32; GAIN_WORDS] = words.try_into().ok()?;
        let f = w.map(f32::from_bits);
        Some(LqiGains {
            k: [[f[0], f[1], f[2]], [f[3], f[4], f[5]]],
        })
    }
}

/// The loop around the LQI: the parts of a [`LoopConfig`] it runs (all but the paper's
/// controller gains, which would make the controller the size of the literal MPC law).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LqiLoop {
    /// The discrete model (eq. 19-20); T_s is the integration step of z.
    pub model: DiscreteModel,
    /// ADC counts → metres.
    pub calibration: PanelCalibration,
    /// The panel sample filters (§4.1).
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

impl LqiLoop {
    /// The loop of `config`, whose `controller` is not used.
    pub fn of(config: &LoopConfig) -> LqiLoop {
        LqiLoop {
            model: config.model,
            calibration: config.calibration,
            filters: config.filters,
            kalman: config.kalman,
            constraints: config.constraints,
            pwm: config.pwm,
            supervision: config.supervision,
        }
    }
}

/// The LQI controller's state between ticks.
#[derive(Clone, Copy, Debug)]
pub struct Lqi {
    config: LqiLoop,
    gains: LqiGains,
    filter: PanelFilter,
    kalman: Kalman,
    supervisor: Supervisor,
    /// z = Σ T_s (x − x_sp) per axis, m·s.
    integral: [f32; 2],
    /// u(k−1), the input applied over the last period.
    u_prev: [f32; 2],
    /// The model and the Kalman gain keep the axes apart (eq. 19): products by axis.
    decoupled: bool,
}

impl Lqi {
    /// The controller at power-up: plate level, no ball seen, integrals empty. Takes the
    /// loop of `config` ([`LqiLoop::of`]); its `controller` is not used.
    pub fn new(config: &LoopConfig, gains: LqiGains) -> Lqi {
        Lqi::with_loop(LqiLoop::of(config), gains)
    }

    /// [`Lqi::new`] from the loop's parts.
    pub fn with_loop(config: LqiLoop, gains: LqiGains) -> Lqi {
        Lqi {
            config,
            gains,
            filter: PanelFilter::new(config.filters, config.calibration),
            kalman: Kalman::new(config.model, config.kalman),
            supervisor: Supervisor::default(),
            integral: [0.0; 2],
            u_prev: [0.0; 2],
            decoupled: Kalman::is_decoupled(&config.model, &config.kalman)
                && is_decoupled(&config.model.a),
        }
    }

    /// The loop the controller was built with.
    pub fn config(&self) -> &LqiLoop {
        &self.config
    }

    /// The gains.
    pub fn gains(&self) -> &LqiGains {
        &self.gains
    }

    /// The integral states z [x, y], m·s.
    pub fn integral(&self) -> [f32; 2] {
        self.integral
    }

    /// The ball was lost: filters, estimate and integrals start again; u(k−1) stays, so the
    /// servos are not jumped.
    fn forget_ball(&mut self) {
        let cfg = &self.config;
        self.filter = PanelFilter::new(cfg.filters, cfg.calibration);
        self.kalman = Kalman::new(cfg.model, cfg.kalman);
        self.integral = [0.0; 2];
    }
}

impl Controller for Lqi {
    fn tick(&mut self, raw: &[[f32; 2]], setpoint: [f32; 2]) -> TickOutput {
        let mut filtered = self.filter.filter_period(raw);
        let samples = raw.len().min(SAMPLES_MAX);
        let flags = self
            .supervisor
            .observe(&self.config.supervision, samples, &filtered);
        if flags.ball_lost {
            self.forget_ball();
            filtered.position = [None, None];
        }
        // A dead axis' held value is stale: that axis is predicted only, and levelled.
        let mut measured = filtered.position;
        for axis in 0..2 {
            if flags.dead_axis[axis] {
                measured[axis] = None;
                self.integral[axis] = 0.0;
            }
        }
        let estimate = if flags.ball_lost {
            None
        } else {
            self.kalman
                .step_predicted(self.u_prev, measured, self.decoupled)
                .0
        };
        let cfg = &self.config;
        let setpoint = setpoint.map(|v| if v.is_finite() { v } else { 0.0 });
        // Level the plate from u(k−1), within the Δu limits: before the ball is first seen,
        // after it was lost, and on a dead axis.
        let level = project_onto_constraints(
            [-self.u_prev[0], -self.u_prev[1]],
            self.u_prev,
            &cfg.constraints,
        );
        let u = match estimate {
            None => level,
            Some(x) => {
                let mut error = [0.0f32; 2];
                let mut du = [0.0f32; 2];
                for axis in 0..2 {
                    let k = &self.gains.k[axis];
                    error[axis] = x[2 * axis] - setpoint[axis];
                    let target =
                        -(k[0] * error[axis] + k[1] * x[2 * axis + 1] + k[2] * self.integral[axis]);
                    du[axis] = target - self.u_prev[axis];
                }
                // Eq. 36: clip Δu, add u(k−1), clip u.
                let u = project_onto_constraints(du, self.u_prev, &cfg.constraints);
                let compare = compare_values(u, &cfg.pwm);
                for axis in 0..2 {
                    // The projection passes an unclipped move as u(k−1) + Δu, this very sum;
                    // anything else (a clip, a non-finite move) is saturation, and so is the
                    // timer at the end of its range. Integrate only without it (anti-windup).
                    let clipped = u[axis] != self.u_prev[axis] + du[axis]
                        || compare[axis] <= cfg.pwm.min_ticks[axis]
                        || compare[axis] >= cfg.pwm.max_ticks[axis];
                    let z = self.integral[axis] + cfg.model.ts * error[axis];
                    if !clipped && !flags.dead_axis[axis] && z.is_finite() {
                        self.integral[axis] = z;
                    }
                }
                [0, 1].map(|axis| {
                    if flags.dead_axis[axis] {
                        level[axis]
                    } else {
                        u[axis]
                    }
                })
            }
        };
        self.u_prev = u;
        TickOutput {
            compare: compare_values(u, &cfg.pwm),
            u,
            filtered,
            estimate,
            flags,
        }
    }

    /// Back to [`Lqi::new`]: the board's watchdog reset.
    fn reset(&mut self) {
        *self = Lqi::with_loop(self.config, self.gains);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_cross_the_wire_unchanged() {
        let g = LqiGains {
            k: [[2.5, 2.2, 3.1], [-0.0, f32::MIN_POSITIVE, 1.0e-7]],
        };
        let back = LqiGains::from_words(&g.to_words()).unwrap();
        assert_eq!(back.to_words(), g.to_words());
        assert!(LqiGains::from_words(&g.to_words()[..5]).is_none());
    }
}
