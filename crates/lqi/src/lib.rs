//! A user's own control law for the ball-on-plate rig, written outside the core crate against
//! its law interface, [`ballplate_control::law::ControlLaw`]: an LQR with integral action
//! (LQI).
//!
//! The paper's LQRs (eq. 40-42) feed back [x − x_sp, ẋ] per axis. A rig that is not level
//! (`plant.plate.level_error_rad`) pushes the ball with a constant g·sin(lean) that such a
//! feedback can only balance with a constant error: the ball rests a few millimetres off the
//! set-point. The LQI adds per axis the integral of the tracking error,
//! z(k+1) = z(k) + T_s (x(k) − x_sp), and feeds it back too, u = −K [x − x_sp, ẋ, z], which
//! drives that error to zero.
//!
//! Only the law is here. The paper's loop around it — the panel filters (§4.1), the
//! supervision rules, the Kalman filter, the projection onto the constraints (eq. 36), the
//! dead-axis levelling and the PWM scaling (Listing 1) — is the core's
//! [`ballplate_control::ControlLoop`], the very code the presets run. The integral stops while
//! the loop reports the input clipped ([`Applied::limited`], anti-windup), so a long saturation
//! does not leave a large integral behind, and starts again with the loop when the ball is lost.
//!
//! `#![no_std]`, no allocation, no panic on any input: the same code runs on the twin, in the
//! firmware and in the processor-in-the-loop image. The offline design (feature `design`,
//! std) computes the gains by dlqr on the augmented model ([`design`]).
#![no_std]
#![forbid(unsafe_code)]
// Every public item says what it is (CI's clippy turns the warning into an error).
#![warn(missing_docs)]

#[cfg(feature = "design")]
extern crate std;

pub mod cascade;
#[cfg(feature = "design")]
pub mod design;

use ballplate_control::law::{Action, Applied, ControlLaw, LawInputs};
use ballplate_control::{ControlLoop, Controller, LoopConfig, TickOutput};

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

/// The LQI law: the gains and the integral states.
#[derive(Clone, Copy, Debug)]
pub struct LqiLaw {
    gains: LqiGains,
    /// z = Σ T_s (x − x_sp) per axis, m·s.
    integral: [f32; 2],
    /// This period's z(k+1), kept if the loop sends what the law asked for.
    next_integral: [f32; 2],
}

impl LqiLaw {
    /// The law at power-up: integrals empty.
    pub fn new(gains: LqiGains) -> LqiLaw {
        LqiLaw {
            gains,
            integral: [0.0; 2],
            next_integral: [0.0; 2],
        }
    }

    /// The gains.
    pub fn gains(&self) -> &LqiGains {
        &self.gains
    }

    /// The integral states z [x, y], m·s.
    pub fn integral(&self) -> [f32; 2] {
        self.integral
    }
}

impl ControlLaw for LqiLaw {
    fn control(&mut self, i: &LawInputs<'_>) -> Option<Action> {
        let x = i.estimate?;
        let target = [0, 1].map(|axis| {
            let k = &self.gains.k[axis];
            let error = x[2 * axis] - i.setpoint[axis];
            self.next_integral[axis] = self.integral[axis] + i.model.ts * error;
            -(k[0] * error + k[1] * x[2 * axis + 1] + k[2] * self.integral[axis])
        });
        Some(Action::Target(target))
    }

    /// Anti-windup: integrate only an axis the loop passed through untouched.
    fn applied(&mut self, a: &Applied) {
        for axis in 0..2 {
            let z = self.next_integral[axis];
            if !a.limited(axis) && z.is_finite() {
                self.integral[axis] = z;
            }
        }
    }

    fn reset(&mut self) {
        self.integral = [0.0; 2];
    }

    fn reset_axis(&mut self, axis: usize) {
        if let Some(z) = self.integral.get_mut(axis) {
            *z = 0.0;
        }
    }

    fn is_decoupled(&self) -> bool {
        true
    }
}

/// The LQI in the paper's loop: what the twin runs and the firmware flies. It dereferences to
/// its [`ControlLoop`] (settings, law, `tick`).
#[derive(Clone, Copy, Debug)]
pub struct Lqi(ControlLoop<LqiLaw>);

impl Lqi {
    /// The LQI in the loop of `config` (its filters, Kalman gain, limits, PWM and
    /// supervision; the preset's gains are not used), at power-up.
    pub fn new(config: &LoopConfig, gains: LqiGains) -> Lqi {
        Lqi(ControlLoop::with_law(config.settings(), LqiLaw::new(gains)))
    }

    /// The gains.
    pub fn gains(&self) -> &LqiGains {
        self.0.law().gains()
    }

    /// The integral states z [x, y], m·s.
    pub fn integral(&self) -> [f32; 2] {
        self.0.law().integral()
    }
}

impl core::ops::Deref for Lqi {
    type Target = ControlLoop<LqiLaw>;
    fn deref(&self) -> &Self::Target {
        &self.0
    }
}

impl core::ops::DerefMut for Lqi {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.0
    }
}

impl Controller for Lqi {
    #[inline]
    fn tick(&mut self, raw: &[[f32; 2]], setpoint: [f32; 2]) -> TickOutput {
        self.0.tick(raw, setpoint)
    }

    /// Back to [`Lqi::new`]: the board's watchdog reset.
    fn reset(&mut self) {
        Controller::reset(&mut self.0);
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
