//! The control law: the one part of the paper's loop that users change.
//!
//! The loop around it is fixed by the paper (§4.1, eq. 28-36, Listing 1) and written once in
//! [`crate::ControlLoop`]: panel filters → supervision → Kalman filter → **law** → dead-axis
//! levelling → projection (eq. 36) → PWM scaling. A law sees what one period gives it
//! ([`LawInputs`]) and answers with the servo-arm angles it wants ([`Action`]); the loop
//! projects that onto the limits, levels what must be levelled, scales it for the timer and
//! tells the law what was sent ([`Applied`]), so a law with memory can stop integrating while
//! its output is clipped (anti-windup).
//!
//! The paper's PID, LQR and explicit MPC are laws (`controllers`), and so is the open loop; a
//! user's law is one more, and runs everywhere the presets run: on the twin, in sweeps, in the
//! firmware and in the processor-in-the-loop image. `no_std`, no allocation, and it must not
//! panic: the firmware calls it from TIM3's interrupt.

use crate::config::{Constraints, DiscreteModel};
use crate::kalman::Prediction;
use crate::supervision::LoopFlags;

/// What one period gives the law, after the filters, the supervision rules and the Kalman
/// step.
#[derive(Clone, Copy, Debug)]
pub struct LawInputs<'a> {
    /// The Kalman estimate x(k) = [x, ẋ, y, ẏ] (m, m/s). `None` before the ball was first
    /// seen and while it is lost: a law that needs it returns `None` then, and the loop
    /// levels the plate.
    pub estimate: Option<[f32; 4]>,
    /// The Kalman filter's prediction of this period from the last one, x⁻ = A x(k−1) +
    /// B u(k−1), with B u(k−1) (the MPC's state disturbance, eq. 28, is x(k) − x⁻). `None` in
    /// the period the filter (re)started.
    pub prediction: Option<Prediction>,
    /// The filtered panel position [x, y] in m per axis, `None` where the period gave no
    /// measurement (no touch, a dead axis, the ball lost).
    pub measured: [Option<f32>; 2],
    /// The set-point [x, y] in m (a non-finite set-point arrives as 0).
    pub setpoint: [f32; 2],
    /// u(k−1): the servo-arm angles [ϕ, θ] applied over the last period, rad.
    pub u_prev: [f32; 2],
    /// The design model (eq. 19-20); `model.ts` is the period T_s.
    pub model: &'a DiscreteModel,
    /// The limits the loop projects onto (eq. 32-33, 36).
    pub constraints: &'a Constraints,
    /// What the supervision rules decided this period.
    pub flags: LoopFlags,
    /// The model, the Kalman gain and the law keep the axes apart: products may run by axis.
    pub decoupled: bool,
}

/// What a law asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action {
    /// Absolute servo-arm angles u(k) = [ϕ, θ] in rad (PID, LQR, most users' laws).
    Target([f32; 2]),
    /// The move Δu(k|k) = u(k) − u(k−1) in rad (the MPC's eq. 34).
    Move([f32; 2]),
}

/// What the loop sent after the law's action: its answer to the law, for anti-windup.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Applied {
    /// u(k) as sent: projected (eq. 36) and, on a dead axis, levelled.
    pub u: [f32; 2],
    /// What the law asked for, as u(k−1) + Δu: equal to `u` on an axis the loop passed
    /// through untouched.
    pub requested: [f32; 2],
    /// The compare values sent to the servo timer.
    pub compare: [u16; 2],
    /// Per axis, the compare value sits at an end of the timer's range (Listing 1's clamp).
    pub timer_saturated: [bool; 2],
    /// Per axis, the loop levelled it (a dead panel axis).
    pub levelled: [bool; 2],
}

impl Applied {
    /// The loop did not send on `axis` what the law asked for: the projection clipped the move
    /// (or found it non-finite), the timer is at an end of its range, or the axis was
    /// levelled. A law that integrates stops integrating on that axis.
    #[inline]
    pub fn limited(&self, axis: usize) -> bool {
        let a = axis.min(1);
        self.u[a] != self.requested[a] || self.timer_saturated[a] || self.levelled[a]
    }
}

/// A control law run inside the paper's loop ([`crate::ControlLoop`]).
///
/// The loop calls [`ControlLaw::control`] once per period, then [`ControlLaw::applied`] when
/// the law acted. It calls [`ControlLaw::reset`] at power-up's equivalents (a watchdog reset
/// of the board, a new episode) and when the ball is lost, so a law's memory starts again with
/// the loop's; [`ControlLaw::reset_axis`] when one panel axis stops reading.
///
/// A law returning a non-finite action gets the projection's treatment: u(k−1) is held on
/// that axis (no move), so the timer never receives a NaN.
pub trait ControlLaw {
    /// This period's action, or `None` to have the loop level the plate (from u(k−1), within
    /// the Δu limits): what every law does without an estimate.
    fn control(&mut self, inputs: &LawInputs<'_>) -> Option<Action>;

    /// What the loop sent after the law acted (anti-windup). The default ignores it, at no
    /// cost: the loop's arguments are pure values the compiler drops.
    #[inline]
    fn applied(&mut self, _applied: &Applied) {}

    /// Back to the state at construction: the board's watchdog, a new episode, the ball lost.
    #[inline]
    fn reset(&mut self) {}

    /// `axis` (0 = x, 1 = y) has no measurement for now (a dead panel axis): forget what was
    /// accumulated on it.
    #[inline]
    fn reset_axis(&mut self, _axis: usize) {}

    /// The law's gains keep the axes apart, so the loop may run the model's products by axis
    /// (eq. 19 is decoupled). `false` is always correct, only slower.
    #[inline]
    fn is_decoupled(&self) -> bool {
        false
    }
}
