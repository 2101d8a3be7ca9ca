//! LQR state feedback towards a set-point: u = −K (x − x_sp), x_sp = [x_sp, 0, y_sp, 0]
//! (eq. 40-42 give K for LQR1-3).

use crate::config::StateFeedbackGains;
use crate::law::{Action, ControlLaw, LawInputs};
use crate::linalg::{is_decoupled, mat_vec_if};

/// Servo-arm angles [ϕ, θ] in rad, before projection.
pub fn state_feedback(
    gains: &StateFeedbackGains,
    estimate: &[f32; 4],
    setpoint: [f32; 2],
) -> [f32; 2] {
    state_feedback_if(gains, estimate, setpoint, false)
}

/// [`state_feedback`], by axis when `decoupled` (K then must be).
pub(crate) fn state_feedback_if(
    gains: &StateFeedbackGains,
    estimate: &[f32; 4],
    setpoint: [f32; 2],
    decoupled: bool,
) -> [f32; 2] {
    let err = [
        estimate[0] - setpoint[0],
        estimate[1],
        estimate[2] - setpoint[1],
        estimate[3],
    ];
    let ku = mat_vec_if(&gains.k, &err, decoupled);
    [-ku[0], -ku[1]]
}

/// The LQR law: u = −K (x − x_sp), no memory.
#[derive(Clone, Copy, Debug)]
pub struct StateFeedback {
    gains: StateFeedbackGains,
}

impl StateFeedback {
    /// The law of gain `gains`.
    pub fn new(gains: StateFeedbackGains) -> StateFeedback {
        StateFeedback { gains }
    }
}

impl ControlLaw for StateFeedback {
    #[inline]
    fn control(&mut self, i: &LawInputs<'_>) -> Option<Action> {
        let x = i.estimate?;
        Some(Action::Target(state_feedback_if(
            &self.gains,
            &x,
            i.setpoint,
            i.decoupled,
        )))
    }

    #[inline]
    fn is_decoupled(&self) -> bool {
        is_decoupled(&self.gains.k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drives_towards_setpoint() {
        let g = StateFeedbackGains {
            k: [[2.4966, 2.2137, 0.0, 0.0], [0.0, 0.0, 2.4813, 1.9963]],
        };
        // Ball 10 mm short of the set-point in x, at rest: tilt towards +x.
        let u = state_feedback(&g, &[0.0, 0.0, 0.0, 0.0], [0.010, 0.0]);
        assert!((u[0] - 0.024966).abs() < 1e-6 && u[1] == 0.0, "{u:?}");
        // Moving towards the set-point damps the move.
        let u = state_feedback(&g, &[0.0, 0.01, 0.0, 0.0], [0.010, 0.0]);
        assert!(u[0] < 0.024966);
    }
}
