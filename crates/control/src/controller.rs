//! The one interface the control loop is called through, every control period: the period's
//! raw panel samples and the set-point in, the timer compare values and the tick's record out.
//!
//! The paper's loop ([`crate::ControlLoop`]: filters → Kalman → PID | LQR | MPC → projection →
//! PWM scaling) is one implementation; a user's controller (an observer, another MPC, a learned
//! policy) is another. The twin's runner, sweeps, calibration, the processor-in-the-loop image
//! and the firmware call a controller only through this trait, so whatever implements it runs
//! everywhere the presets run. `no_std`, no allocation: the firmware calls it from TIM3's
//! interrupt.

use crate::tick::TickOutput;

/// A controller of the ball-on-plate rig.
pub trait Controller {
    /// One control period. `raw` holds the period's panel samples in ADC counts [x, y], oldest
    /// first (0.0 or NaN where the panel saw no touch; empty before the first period has been
    /// sampled); `setpoint` is [x, y] in m. Returns the compare values for the servo timer and
    /// what the tick computed on the way (filtered position, estimate, flags), for recording.
    ///
    /// Must not panic on any input: the panel sends garbage when the ball bounces.
    fn tick(&mut self, raw: &[[f32; 2]], setpoint: [f32; 2]) -> TickOutput;

    /// Back to the power-up state: a watchdog reset of the board, or a new episode. The loop
    /// calls it when a `controller_reset` fault strikes.
    fn reset(&mut self);

    /// A controller that runs elsewhere (the processor-in-the-loop image under QEMU) reports a
    /// broken link here; the loop ends the run with this message. Local controllers never fail.
    fn failure(&self) -> Option<&str> {
        None
    }
}
