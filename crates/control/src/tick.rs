//! One control period (the TIM3 interrupt, 20 Hz): the period's raw panel samples in, timer
//! compare values out, through filters → Kalman → controller → projection → PWM scaling.
//! The firmware and the twin both call exactly [`ControlLoop::tick`].

use crate::config::{ControllerGains, LoopConfig};
use crate::controller::Controller;
use crate::controllers::mpc::{
    MpcInputs, explicit_move_given_bu, law_is_decoupled, output_disturbance_if,
};
use crate::controllers::pid::PidState;
use crate::controllers::state_feedback::state_feedback_if;
use crate::filters::{FilteredPosition, PanelFilter, SAMPLES_MAX};
use crate::kalman::Kalman;
use crate::linalg::{is_decoupled, mat_vec, sub};
use crate::projection::project_onto_constraints;
use crate::pwm::compare_values;
use crate::supervision::{LoopFlags, Supervisor};

/// What one tick produced, for the timer and for recording.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickOutput {
    /// Compare values [x, y] for the servo PWM timer.
    pub compare: [u16; 2],
    /// Servo-arm angles u(k) = [ϕ, θ] after projection, rad.
    pub u: [f32; 2],
    /// The sample filters' result for this period (no position while the ball is lost).
    pub filtered: FilteredPosition,
    /// Kalman estimate [x, ẋ, y, ẏ], `None` until the ball was first seen and while it is
    /// lost.
    pub estimate: Option<[f32; 4]>,
    /// What the supervision rules decided (`supervision`): ball lost, dead axes.
    pub flags: LoopFlags,
}

/// The control loop's state between ticks.
#[derive(Clone, Copy, Debug)]
pub struct ControlLoop {
    config: LoopConfig,
    filter: PanelFilter,
    kalman: Kalman,
    pid: PidState,
    /// u(k−1), the input applied over the last period.
    u_prev: [f32; 2],
    /// The last output disturbance, held while a period has no measurement.
    d_prev: [f32; 2],
    /// Servo-arm angles for [`ControllerGains::OpenLoop`].
    manual_u: [f32; 2],
    /// The model, the Kalman gain and the controller's gains keep the axes apart (eq. 19):
    /// their products run by axis (`linalg::mat_vec_decoupled`).
    decoupled: bool,
    supervisor: Supervisor,
}

impl ControlLoop {
    /// The loop at power-up: servo-arm angles level, no ball seen yet.
    pub fn new(config: LoopConfig) -> Self {
        Self {
            config,
            filter: PanelFilter::new(config.filters, config.calibration),
            kalman: Kalman::new(config.model, config.kalman),
            pid: PidState::default(),
            u_prev: [0.0; 2],
            d_prev: [0.0; 2],
            manual_u: [0.0; 2],
            supervisor: Supervisor::default(),
            decoupled: Kalman::is_decoupled(&config.model, &config.kalman)
                && match &config.controller {
                    ControllerGains::Mpc(law) => law_is_decoupled(law),
                    ControllerGains::StateFeedback(g) => is_decoupled(&g.k),
                    ControllerGains::Pid(_) | ControllerGains::OpenLoop => true,
                },
        }
    }

    /// Forgets the ball: filters, Kalman filter, PID integral and the MPC's memories start
    /// again, as at power-up; u(k−1) stays, so the servos are not jumped.
    fn forget_ball(&mut self) {
        let cfg = &self.config;
        self.filter = PanelFilter::new(cfg.filters, cfg.calibration);
        self.kalman = Kalman::new(cfg.model, cfg.kalman);
        self.pid = PidState::default();
        self.d_prev = [0.0; 2];
    }

    /// The configuration the loop was built with.
    pub fn config(&self) -> &LoopConfig {
        &self.config
    }

    /// Sets the servo-arm angles used by an open-loop controller (still projected and scaled).
    pub fn set_manual_input(&mut self, u: [f32; 2]) {
        self.manual_u = u;
    }

    /// One control period. `raw` holds the period's panel samples in ADC counts [x, y]
    /// (0 or NaN for no touch); `setpoint` is [x, y] in m.
    pub fn tick(&mut self, raw: &[[f32; 2]], setpoint: [f32; 2]) -> TickOutput {
        let mut filtered = self.filter.filter_period(raw);
        let samples = raw.len().min(SAMPLES_MAX);
        let flags = self
            .supervisor
            .observe(&self.config.supervision, samples, &filtered);
        if flags.ball_lost {
            self.forget_ball();
            filtered.position = [None, None];
        }
        // A dead axis' held value is stale: that axis is predicted only.
        let mut measured = filtered.position;
        for (axis, dead) in flags.dead_axis.into_iter().enumerate() {
            if dead {
                measured[axis] = None;
                self.pid.reset_axis(axis);
            }
        }
        let (estimate, prediction) = if flags.ball_lost {
            (None, None)
        } else {
            self.kalman
                .step_predicted(self.u_prev, measured, self.decoupled)
        };
        let cfg = &self.config;
        let setpoint = [finite_or(setpoint[0], 0.0), finite_or(setpoint[1], 0.0)];

        let u = match (&cfg.controller, estimate) {
            (ControllerGains::OpenLoop, _) => project_onto_constraints(
                [
                    self.manual_u[0] - self.u_prev[0],
                    self.manual_u[1] - self.u_prev[1],
                ],
                self.u_prev,
                &cfg.constraints,
            ),
            // No estimate (nothing seen yet, or the Kalman filter restarted after a
            // non-finite step): level the plate, from u(k−1) and within the Δu limits, so a
            // restart mid-run does not jump the servos.
            (_, None) => project_onto_constraints(
                [-self.u_prev[0], -self.u_prev[1]],
                self.u_prev,
                &cfg.constraints,
            ),
            (ControllerGains::Pid(g), Some(x)) => {
                let target = self
                    .pid
                    .step(g, &x, setpoint, cfg.model.ts, &cfg.constraints);
                self.absolute(target)
            }
            (ControllerGains::StateFeedback(g), Some(x)) => {
                let target = state_feedback_if(g, &x, setpoint, self.decoupled);
                self.absolute(target)
            }
            (ControllerGains::Mpc(law), Some(x)) => {
                // ν(k) = x(k) − A x(k−1) − B u(k−1) (eq. 28), where x(k−1) is the last tick's
                // estimate, the state the Kalman step started from: its prediction x⁻ is
                // exactly A x(k−1) + B u(k−1). When the filter started this tick there is no
                // x(k−1), and x(k) stands in for it.
                let (nu, b_u) = match prediction {
                    Some(p) => (sub(&x, &p.x), p.b_u),
                    None => (
                        Kalman::state_disturbance(&cfg.model, &x, &x, &self.u_prev),
                        mat_vec(&cfg.model.b, &self.u_prev),
                    ),
                };
                let d = match measured {
                    [Some(px), Some(py)] => {
                        output_disturbance_if(&cfg.model, &[px, py], &x, self.decoupled)
                    }
                    _ => self.d_prev,
                };
                self.d_prev = d;
                let du = explicit_move_given_bu(
                    law,
                    &cfg.model,
                    &MpcInputs {
                        x,
                        u_prev: self.u_prev,
                        state_disturbance: nu,
                        output_disturbance: d,
                        setpoint,
                    },
                    &b_u,
                    self.decoupled,
                );
                project_onto_constraints(du, self.u_prev, &cfg.constraints)
            }
        };
        let u = if flags.dead_axis[0] || flags.dead_axis[1] {
            let level = project_onto_constraints(
                [-self.u_prev[0], -self.u_prev[1]],
                self.u_prev,
                &cfg.constraints,
            );
            [0, 1].map(|axis| {
                if flags.dead_axis[axis] {
                    level[axis]
                } else {
                    u[axis]
                }
            })
        } else {
            u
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

    /// Projection of an absolute target (PID, LQR): Δu = target − u(k−1).
    fn absolute(&self, target: [f32; 2]) -> [f32; 2] {
        let du = [target[0] - self.u_prev[0], target[1] - self.u_prev[1]];
        project_onto_constraints(du, self.u_prev, &self.config.constraints)
    }
}

impl Controller for ControlLoop {
    #[inline]
    fn tick(&mut self, raw: &[[f32; 2]], setpoint: [f32; 2]) -> TickOutput {
        ControlLoop::tick(self, raw, setpoint)
    }

    /// The loop as [`ControlLoop::new`] builds it from its configuration (servo-arm angles
    /// level, no ball seen yet; an open-loop input set by hand is kept).
    fn reset(&mut self) {
        let manual_u = self.manual_u;
        *self = ControlLoop::new(self.config);
        self.manual_u = manual_u;
    }
}

#[inline]
fn finite_or(v: f32, fallback: f32) -> f32 {
    if v.is_finite() { v } else { fallback }
}
