//! The paper's controllers as one law, chosen by a loop configuration's gains: what the
//! firmware's `ballplate` and `pil` images and the twin's presets fly. A law known at build
//! time can be flown without the enum (`ControlLoop<ExplicitMpc>`); this one dispatches once
//! per tick.

use crate::config::ControllerGains;
use crate::controllers::mpc::ExplicitMpc;
use crate::controllers::open_loop::OpenLoop;
use crate::controllers::pid::Pid;
use crate::controllers::state_feedback::StateFeedback;
use crate::law::{Action, Applied, ControlLaw, LawInputs};

/// PID | LQR | explicit MPC | open loop, as [`ControllerGains`] names them.
// The literal MPC law is large (about 11 kB) by nature; without allocation it cannot be
// boxed, and a law is built once, so its size costs nothing per tick.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
pub enum PresetLaw {
    /// The PID family (P, PI, PD, PID; Fig. 6).
    Pid(Pid),
    /// LQR state feedback (eq. 40-42).
    StateFeedback(StateFeedback),
    /// The fast explicit MPC (eq. 34).
    Mpc(ExplicitMpc),
    /// Servo-arm angles set by hand.
    OpenLoop(OpenLoop),
}

impl PresetLaw {
    /// The law of `gains`, at power-up.
    #[inline(always)]
    pub fn of(gains: &ControllerGains) -> PresetLaw {
        match gains {
            ControllerGains::Pid(g) => PresetLaw::Pid(Pid::new(*g)),
            ControllerGains::StateFeedback(g) => PresetLaw::StateFeedback(StateFeedback::new(*g)),
            ControllerGains::Mpc(law) => PresetLaw::Mpc(ExplicitMpc::new(*law)),
            ControllerGains::OpenLoop => PresetLaw::OpenLoop(OpenLoop::default()),
        }
    }

    /// Becomes the law of `gains`, at power-up, in place.
    #[inline(always)]
    pub fn set_gains(&mut self, gains: &ControllerGains) {
        *self = PresetLaw::of(gains);
    }

    /// Sets the angles of an open-loop law; the other laws ignore them.
    pub fn set_manual_input(&mut self, u: [f32; 2]) {
        if let PresetLaw::OpenLoop(o) = self {
            o.u = u;
        }
    }
}

impl ControlLaw for PresetLaw {
    #[inline]
    fn control(&mut self, inputs: &LawInputs<'_>) -> Option<Action> {
        // Only the open loop acts without an estimate; one test of it here spares each law
        // its own after the dispatch.
        if let PresetLaw::OpenLoop(l) = self {
            return l.control(inputs);
        }
        inputs.estimate?;
        match self {
            PresetLaw::Pid(l) => l.control(inputs),
            PresetLaw::StateFeedback(l) => l.control(inputs),
            PresetLaw::Mpc(l) => l.control(inputs),
            PresetLaw::OpenLoop(l) => l.control(inputs),
        }
    }

    #[inline]
    fn applied(&mut self, applied: &Applied) {
        match self {
            PresetLaw::Pid(l) => l.applied(applied),
            PresetLaw::StateFeedback(l) => l.applied(applied),
            PresetLaw::Mpc(l) => l.applied(applied),
            PresetLaw::OpenLoop(l) => l.applied(applied),
        }
    }

    #[inline]
    fn reset(&mut self) {
        match self {
            PresetLaw::Pid(l) => l.reset(),
            PresetLaw::StateFeedback(l) => l.reset(),
            PresetLaw::Mpc(l) => l.reset(),
            PresetLaw::OpenLoop(l) => l.reset(),
        }
    }

    #[inline]
    fn reset_axis(&mut self, axis: usize) {
        match self {
            PresetLaw::Pid(l) => l.reset_axis(axis),
            PresetLaw::StateFeedback(l) => l.reset_axis(axis),
            PresetLaw::Mpc(l) => l.reset_axis(axis),
            PresetLaw::OpenLoop(l) => l.reset_axis(axis),
        }
    }

    #[inline]
    fn is_decoupled(&self) -> bool {
        match self {
            PresetLaw::Pid(l) => l.is_decoupled(),
            PresetLaw::StateFeedback(l) => l.is_decoupled(),
            PresetLaw::Mpc(l) => l.is_decoupled(),
            PresetLaw::OpenLoop(l) => l.is_decoupled(),
        }
    }
}
