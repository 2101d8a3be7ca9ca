//! A cascade, the shortest law that beats the paper's presets on the twin: per axis a velocity
//! reference from the position error, v_ref = −k_p (x − x_sp), and an arm angle from the
//! velocity error, u = −k_v (ẋ − v_ref), on the core's Kalman estimate. Everything else — the
//! filters, supervision, a dead axis, a ball lost and found, the projection and the PWM — is
//! the paper's loop ([`ballplate_control::ControlLoop`]).

use ballplate_control::law::{Action, ControlLaw, LawInputs};

/// The cascade's two gains, the same on both axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cascade {
    /// Position error → velocity reference, 1/s.
    pub k_p: f32,
    /// Velocity error → servo-arm angle, rad per m/s.
    pub k_v: f32,
}

impl ControlLaw for Cascade {
    fn control(&mut self, i: &LawInputs<'_>) -> Option<Action> {
        let x = i.estimate?;
        Some(Action::Target([0, 1].map(|axis| {
            let v_ref = -self.k_p * (x[2 * axis] - i.setpoint[axis]);
            -self.k_v * (x[2 * axis + 1] - v_ref)
        })))
    }
}
