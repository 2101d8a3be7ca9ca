//! The open loop as a law: servo-arm angles set by hand (an open-loop experiment's schedule),
//! with or without a ball seen. The loop still projects, levels a dead axis and scales them.

use crate::law::{Action, ControlLaw, LawInputs};

/// Servo-arm angles [ϕ, θ] in rad, held until set again.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OpenLoop {
    /// The angles asked for.
    pub u: [f32; 2],
}

impl ControlLaw for OpenLoop {
    #[inline]
    fn control(&mut self, _inputs: &LawInputs<'_>) -> Option<Action> {
        Some(Action::Target(self.u))
    }

    // The angles are a setting, not memory: a reset keeps them.

    #[inline]
    fn is_decoupled(&self) -> bool {
        true
    }
}
