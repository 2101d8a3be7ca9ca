//! One control period (the TIM3 interrupt, 20 Hz): the period's raw panel samples in, timer
//! compare values out, through the paper's loop around a control law:
//! filters → supervision → Kalman → law → dead-axis levelling → projection → PWM scaling.
//! The firmware and the twin both call exactly [`ControlLoop::tick`], whatever the law.

use crate::config::{LoopConfig, LoopSettings};
use crate::controller::Controller;
use crate::controllers::preset::PresetLaw;
use crate::filters::{FilteredPosition, PanelFilter, SAMPLES_MAX};
use crate::kalman::Kalman;
use crate::law::{Action, Applied, ControlLaw, LawInputs};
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

/// The paper's loop around the law `L`, and its state between ticks. `ControlLoop` alone is
/// the loop of the paper's presets ([`PresetLaw`]), built from a [`LoopConfig`].
#[derive(Clone, Copy, Debug)]
pub struct ControlLoop<L = PresetLaw> {
    filter: PanelFilter,
    kalman: Kalman,
    /// u(k−1), the input applied over the last period.
    u_prev: [f32; 2],
    /// The model, the Kalman gain and the law keep the axes apart (eq. 19): their products
    /// run by axis (`linalg::mat_vec_decoupled`).
    decoupled: bool,
    supervisor: Supervisor,
    settings: LoopSettings,
    law: L,
}

impl ControlLoop<PresetLaw> {
    /// The loop of a preset at power-up: servo-arm angles level, no ball seen yet.
    #[inline(always)]
    pub fn new(config: LoopConfig) -> Self {
        ControlLoop::with_law(config.settings(), PresetLaw::of(&config.controller))
    }

    /// Sets the servo-arm angles used by an open-loop controller (still projected and scaled).
    pub fn set_manual_input(&mut self, u: [f32; 2]) {
        self.law.set_manual_input(u);
    }
}

impl<L: ControlLaw> ControlLoop<L> {
    /// The loop around `law` at power-up: servo-arm angles level, no ball seen yet.
    #[inline(always)]
    pub fn with_law(settings: LoopSettings, law: L) -> Self {
        Self {
            filter: PanelFilter::new(settings.filters, settings.calibration),
            kalman: Kalman::new(settings.model, settings.kalman),
            u_prev: [0.0; 2],
            supervisor: Supervisor::default(),
            decoupled: Kalman::is_decoupled(&settings.model, &settings.kalman)
                && law.is_decoupled(),
            settings,
            law,
        }
    }

    /// The loop restarted as at power-up with new `settings` and its law changed in place by
    /// `change` (new gains, say). On a microcontroller this builds a loop without a second
    /// copy of it on the stack (a literal MPC law is some 12 kB).
    pub fn reconfigure(&mut self, settings: LoopSettings, change: impl FnOnce(&mut L)) {
        change(&mut self.law);
        self.law.reset();
        self.settings = settings;
        self.filter = PanelFilter::new(settings.filters, settings.calibration);
        self.kalman = Kalman::new(settings.model, settings.kalman);
        self.supervisor = Supervisor::default();
        self.u_prev = [0.0; 2];
        self.decoupled =
            Kalman::is_decoupled(&settings.model, &settings.kalman) && self.law.is_decoupled();
    }

    /// The loop's settings (everything but the law).
    pub fn settings(&self) -> &LoopSettings {
        &self.settings
    }

    /// u(k−1): the servo-arm angles sent last period, rad.
    pub fn u_prev(&self) -> [f32; 2] {
        self.u_prev
    }

    /// The law.
    pub fn law(&self) -> &L {
        &self.law
    }

    /// The law, to change its settings between ticks.
    pub fn law_mut(&mut self) -> &mut L {
        &mut self.law
    }

    /// Forgets the ball: filters, Kalman filter and the law's memory start again, as at
    /// power-up; u(k−1) stays, so the servos are not jumped.
    fn forget_ball(&mut self) {
        let s = &self.settings;
        self.filter = PanelFilter::new(s.filters, s.calibration);
        self.kalman = Kalman::new(s.model, s.kalman);
        self.law.reset();
    }

    /// One control period. `raw` holds the period's panel samples in ADC counts [x, y]
    /// (0 or NaN for no touch); `setpoint` is [x, y] in m.
    pub fn tick(&mut self, raw: &[[f32; 2]], setpoint: [f32; 2]) -> TickOutput {
        self.tick_with(raw, setpoint, |law, inputs| law.control(inputs))
    }

    /// [`ControlLoop::tick`] with the law's call made by `decide`, given the law and what it
    /// sees this period: a learning environment hands the agent's action in here, after
    /// the law (an observer) has read the period; `tick` is `decide = law.control`.
    pub fn tick_with(
        &mut self,
        raw: &[[f32; 2]],
        setpoint: [f32; 2],
        decide: impl FnOnce(&mut L, &LawInputs<'_>) -> Option<Action>,
    ) -> TickOutput {
        let mut filtered = self.filter.filter_period(raw);
        let samples = raw.len().min(SAMPLES_MAX);
        let flags = self
            .supervisor
            .observe(&self.settings.supervision, samples, &filtered);
        if flags.ball_lost {
            self.forget_ball();
            filtered.position = [None, None];
        }
        // A dead axis' held value is stale: that axis is predicted only.
        let mut measured = filtered.position;
        for (axis, dead) in flags.dead_axis.into_iter().enumerate() {
            if dead {
                measured[axis] = None;
                self.law.reset_axis(axis);
            }
        }
        let (estimate, prediction) = if flags.ball_lost {
            (None, None)
        } else {
            self.kalman
                .step_predicted(self.u_prev, measured, self.decoupled)
        };
        let s = &self.settings;
        let setpoint = [finite_or(setpoint[0], 0.0), finite_or(setpoint[1], 0.0)];
        let u_prev = self.u_prev;
        let action = decide(
            &mut self.law,
            &LawInputs {
                estimate,
                prediction,
                measured,
                setpoint,
                u_prev,
                model: &s.model,
                constraints: &s.constraints,
                flags,
                decoupled: self.decoupled,
            },
        );
        let du = match action {
            Some(Action::Target(target)) => [target[0] - u_prev[0], target[1] - u_prev[1]],
            Some(Action::Move(du)) => du,
            // No action (nothing seen yet, the ball lost, or the Kalman filter restarted after
            // a non-finite step): level the plate, from u(k−1) and within the Δu limits, so a
            // restart mid-run does not jump the servos.
            None => [-u_prev[0], -u_prev[1]],
        };
        // Eq. 36: clip Δu, add u(k−1), clip u.
        let u = project_onto_constraints(du, u_prev, &s.constraints);
        let u = if flags.dead_axis[0] || flags.dead_axis[1] {
            let level = project_onto_constraints([-u_prev[0], -u_prev[1]], u_prev, &s.constraints);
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
        let compare = compare_values(u, &s.pwm);
        if action.is_some() {
            let pwm = &s.pwm;
            self.law.applied(&Applied {
                u,
                requested: [u_prev[0] + du[0], u_prev[1] + du[1]],
                compare,
                timer_saturated: [0, 1].map(|axis| {
                    compare[axis] <= pwm.min_ticks[axis] || compare[axis] >= pwm.max_ticks[axis]
                }),
                levelled: flags.dead_axis,
            });
        }
        self.u_prev = u;
        TickOutput {
            compare,
            u,
            filtered,
            estimate,
            flags,
        }
    }
}

impl<L: ControlLaw> Controller for ControlLoop<L> {
    #[inline]
    fn tick(&mut self, raw: &[[f32; 2]], setpoint: [f32; 2]) -> TickOutput {
        ControlLoop::tick(self, raw, setpoint)
    }

    /// The loop as at power-up (servo-arm angles level, no ball seen yet), the law reset; an
    /// open-loop input set by hand is kept (it is a setting of the law, not its memory).
    fn reset(&mut self) {
        let s = &self.settings;
        self.filter = PanelFilter::new(s.filters, s.calibration);
        self.kalman = Kalman::new(s.model, s.kalman);
        self.supervisor = Supervisor::default();
        self.u_prev = [0.0; 2];
        self.law.reset();
    }
}

#[inline]
fn finite_or(v: f32, fallback: f32) -> f32 {
    if v.is_finite() { v } else { fallback }
}
