//! Two single-loop PID controllers (Fig. 6) in the paper's parametrisation
//! u = K (e + (1/T_i) ∫e dt + T_d de/dt), error in millimetres, output in degrees.
//!
//! The derivative acts on the Kalman velocity estimate, de/dt = −ẋ for a held set-point:
//! differentiating the panel measurement makes the plate vibrate (§5), and a set-point step
//! gives no derivative kick. That variant, de/dt = −Δy / T_s of the filtered measurement, is
//! kept to show the vibration (`PidDerivative::Measurement`), and so is the change of the
//! Kalman position over a period (`PidDerivative::EstimateDifference`), another reading of the
//! paper's words. Anti-windup by conditional integration: the integral does not grow while the
//! output sits at a limit and the error pushes it further out; `PidIntegral::ResetAtStep` also
//! empties an axis' integral when its set-point steps.

use crate::config::{Constraints, PidDerivative, PidGains, PidIntegral};
use crate::law::{Action, ControlLaw, LawInputs};

/// The two PIDs' memory between ticks: the integrals, and the last measurement (for the
/// derivative on the measurement).
#[derive(Clone, Copy, Debug)]
pub struct PidState {
    /// (1/T_i) ∫ e dt per axis, in mm.
    integral: [f32; 2],
    /// The last period's position per axis the derivative differences, m (NaN: none): the
    /// filtered measurement's or the estimate's.
    last_position: [f32; 2],
    /// The last period's set-point per axis, m (NaN: none), to see a step.
    last_setpoint: [f32; 2],
}

impl Default for PidState {
    fn default() -> Self {
        Self {
            integral: [0.0; 2],
            last_position: [f32::NAN; 2],
            last_setpoint: [f32::NAN; 2],
        }
    }
}

impl PidState {
    /// Empties one axis' integral (its measurement is gone: nothing to integrate).
    pub fn reset_axis(&mut self, axis: usize) {
        if let Some(i) = self.integral.get_mut(axis) {
            *i = 0.0;
        }
        if let Some(m) = self.last_position.get_mut(axis) {
            *m = f32::NAN;
        }
    }

    /// The ball's speed per axis the derivative part uses, m/s: the estimate's velocity, or
    /// the change over the period of the measurement or of the estimated position (0 without
    /// two in a row). Remembers this period's position.
    fn speed(
        &mut self,
        source: PidDerivative,
        estimate: &[f32; 4],
        measured: [Option<f32>; 2],
        ts: f32,
    ) -> [f32; 2] {
        let mut v = [estimate[1], estimate[3]];
        for n in 0..2 {
            let now = match source {
                PidDerivative::Estimate => continue,
                PidDerivative::Measurement => measured[n].unwrap_or(f32::NAN),
                PidDerivative::EstimateDifference => estimate[2 * n],
            };
            let dy = now - self.last_position[n];
            v[n] = if dy.is_finite() { dy / ts } else { 0.0 };
            self.last_position[n] = now;
        }
        v
    }

    /// Empties the integral of every axis whose set-point stepped since the last period (with
    /// `ResetAtStep`), and remembers this period's set-point.
    fn reset_at_steps(&mut self, integral: PidIntegral, setpoint: [f32; 2]) {
        for ((now, last), i) in setpoint
            .iter()
            .zip(self.last_setpoint.iter_mut())
            .zip(self.integral.iter_mut())
        {
            let stepped = *now != *last && last.is_finite();
            if integral == PidIntegral::ResetAtStep && stepped {
                *i = 0.0;
            }
            *last = *now;
        }
    }

    /// Servo-arm angles [ϕ, θ] in rad, before projection.
    /// `estimate` is [x, ẋ, y, ẏ] in SI; `measured` the filtered position [x, y] in m (used
    /// by the derivative on the measurement only); `setpoint` [x, y] in m.
    pub fn step(
        &mut self,
        gains: &PidGains,
        estimate: &[f32; 4],
        measured: [Option<f32>; 2],
        setpoint: [f32; 2],
        ts: f32,
        limits: &Constraints,
    ) -> [f32; 2] {
        let speed = self.speed(gains.derivative, estimate, measured, ts);
        self.reset_at_steps(gains.integral, setpoint);
        let mut u = [0.0; 2];
        for n in 0..2 {
            let g = gains.axes[n];
            let e_mm = (setpoint[n] - estimate[2 * n]) * 1000.0;
            let de_mm = -speed[n] * 1000.0;
            let integrating = g.ti.is_finite() && g.ti > 0.0;
            let increment = if integrating { e_mm * ts / g.ti } else { 0.0 };
            let p_d = e_mm + g.td * de_mm;
            let candidate = self.integral[n] + increment;
            let u_rad = (g.k * (p_d + candidate)).to_radians();
            let pushing_out = (u_rad > limits.u_max[n] && g.k * increment > 0.0)
                || (u_rad < limits.u_min[n] && g.k * increment < 0.0);
            if integrating && !pushing_out && candidate.is_finite() {
                self.integral[n] = candidate;
            }
            u[n] = (g.k * (p_d + self.integral[n])).to_radians();
        }
        u
    }
}

/// The PID law: the two single loops of Fig. 6 on the Kalman estimate.
#[derive(Clone, Copy, Debug)]
pub struct Pid {
    gains: PidGains,
    state: PidState,
}

impl Pid {
    /// The law of `gains`, integrals empty.
    pub fn new(gains: PidGains) -> Pid {
        Pid {
            gains,
            state: PidState::default(),
        }
    }
}

impl ControlLaw for Pid {
    #[inline]
    fn control(&mut self, i: &LawInputs<'_>) -> Option<Action> {
        let x = i.estimate?;
        // Its anti-windup looks at u_max before the projection (conditional integration).
        let target = self.state.step(
            &self.gains,
            &x,
            i.measured,
            i.setpoint,
            i.model.ts,
            i.constraints,
        );
        Some(Action::Target(target))
    }

    #[inline]
    fn reset(&mut self) {
        self.state = PidState::default();
    }

    #[inline]
    fn reset_axis(&mut self, axis: usize) {
        self.state.reset_axis(axis);
    }

    #[inline]
    fn is_decoupled(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PidAxis;

    fn gains(k: f32, ti: f32, td: f32) -> PidGains {
        PidGains {
            axes: [PidAxis { k, ti, td }; 2],
            derivative: PidDerivative::Estimate,
            integral: PidIntegral::ConditionalIntegration,
        }
    }

    #[test]
    fn proportional_part_in_paper_units() {
        // 10 mm error × 0.09 °/mm = 0.9°.
        let mut s = PidState::default();
        let u = s.step(
            &gains(0.09, f32::INFINITY, 0.0),
            &[0.0; 4],
            [None; 2],
            [0.010, -0.010],
            0.05,
            &Constraints::paper(),
        );
        assert!((u[0].to_degrees() - 0.9).abs() < 1e-4, "{u:?}");
        assert!((u[1].to_degrees() + 0.9).abs() < 1e-4, "{u:?}");
    }

    #[test]
    fn derivative_on_estimated_velocity() {
        // Ball moving towards +x at 0.1 m/s = 100 mm/s; T_d = 0.6 s: −0.09·60 = −5.4°.
        let mut s = PidState::default();
        let u = s.step(
            &gains(0.09, f32::INFINITY, 0.6),
            &[0.0, 0.1, 0.0, 0.0],
            [None; 2],
            [0.0, 0.0],
            0.05,
            &Constraints::paper(),
        );
        assert!((u[0].to_degrees() + 5.4).abs() < 1e-3, "{u:?}");
    }

    #[test]
    fn derivative_on_the_measurement_differences_two_periods() {
        // The estimate says the ball is still; the measurement moved 5 mm in 50 ms (0.1 m/s):
        // −0.09·0.6·100 = −5.4° from the second period on, nothing in the first (one sample).
        let mut g = gains(0.09, f32::INFINITY, 0.6);
        g.derivative = PidDerivative::Measurement;
        let limits = Constraints::paper();
        let mut s = PidState::default();
        let first = s.step(&g, &[0.0; 4], [Some(0.0), None], [0.0; 2], 0.05, &limits);
        assert_eq!(first, [0.0, 0.0]);
        let u = s.step(&g, &[0.0; 4], [Some(0.005), None], [0.0; 2], 0.05, &limits);
        assert!((u[0].to_degrees() + 5.4).abs() < 1e-3, "{u:?}");
        // An axis without a measurement has no derivative part.
        assert_eq!(u[1], 0.0);
        // The estimate's default ignores the measurement.
        g.derivative = PidDerivative::Estimate;
        let mut s = PidState::default();
        s.step(&g, &[0.0; 4], [Some(0.0), None], [0.0; 2], 0.05, &limits);
        let u = s.step(&g, &[0.0; 4], [Some(0.005), None], [0.0; 2], 0.05, &limits);
        assert_eq!(u, [0.0, 0.0]);
    }

    #[test]
    fn derivative_on_the_estimates_difference_ignores_its_velocity() {
        // The estimate's velocity says 1 m/s, its position moved 5 mm in 50 ms (0.1 m/s):
        // −0.09·0.6·100 = −5.4° from the second period on, nothing in the first.
        let mut g = gains(0.09, f32::INFINITY, 0.6);
        g.derivative = PidDerivative::EstimateDifference;
        let limits = Constraints::paper();
        let mut s = PidState::default();
        let first = s.step(
            &g,
            &[0.0, 1.0, 0.0, 1.0],
            [None; 2],
            [0.0; 2],
            0.05,
            &limits,
        );
        assert_eq!(first, [0.0, 0.0]);
        let u = s.step(
            &g,
            &[-0.005, 1.0, 0.0, 1.0],
            [None; 2],
            [-0.005, 0.0],
            0.05,
            &limits,
        );
        assert!((u[0].to_degrees() - 5.4).abs() < 1e-3, "{u:?}");
        assert_eq!(u[1], 0.0);
    }

    #[test]
    fn the_integral_is_emptied_at_a_step_only_when_asked() {
        let limits = Constraints::paper();
        let mut g = gains(0.06, 5.0, 0.0);
        let run = |g: &PidGains| {
            let mut s = PidState::default();
            // 10 mm error for 1 s (integral 2 mm), then the x set-point steps 10 mm back.
            for _ in 0..20 {
                s.step(g, &[0.0; 4], [None; 2], [0.010, 0.010], 0.05, &limits);
            }
            s.step(g, &[0.0; 4], [None; 2], [0.0, 0.010], 0.05, &limits);
            s.integral
        };
        // Conditional integration keeps 2 mm (+ the step period's 0 mm·s/5).
        let kept = run(&g);
        assert!(
            (kept[0] - 2.0).abs() < 1e-4 && (kept[1] - 2.1).abs() < 1e-4,
            "{kept:?}"
        );
        g.integral = PidIntegral::ResetAtStep;
        let reset = run(&g);
        // x stepped: emptied, then this period's error (0) integrated; y held: kept.
        assert_eq!(reset[0], 0.0);
        assert!((reset[1] - 2.1).abs() < 1e-4, "{reset:?}");
    }

    #[test]
    fn integral_accumulates_and_stops_at_limit() {
        let limits = Constraints::paper();
        let g = gains(0.06, 5.0, 0.0);
        let mut s = PidState::default();
        // 10 mm error for 1 s: integral = 10·1/5 = 2 mm-equivalent → u = 0.06·(10+2) = 0.72°.
        let mut u = [0.0; 2];
        for _ in 0..20 {
            u = s.step(&g, &[0.0; 4], [None; 2], [0.010, 0.0], 0.05, &limits);
        }
        assert!((u[0].to_degrees() - 0.72).abs() < 1e-3, "{u:?}");
        // A huge error saturates the output; the integral must not wind up behind it.
        let mut s = PidState::default();
        for _ in 0..2000 {
            s.step(&g, &[0.0; 4], [None; 2], [1.0, 0.0], 0.05, &limits);
        }
        let wound = s.integral[0];
        // Output without the integral is 0.06·1000 = 60° ≫ 20°: no integration at all.
        assert_eq!(wound, 0.0);
    }
}
