//! An MPC whose model knows the servo's lag: the paper's explicit law (eq. 34, reduced form)
//! designed on each axis's model augmented with the arm's first-order response, with a
//! Kalman filter of its own on that model.
//!
//! The paper's model (eq. 19) takes the commanded arm angle as the angle the plate has; the
//! calibrated rig's servos reach it with a time constant of 70-80 ms, longer than the 50 ms
//! period. Per axis the augmented state is [x, ẋ, ϕ] (position, speed, the arm's actual
//! angle), with ẍ = C ϕ (eq. 13-14) and ϕ̇ = (u − ϕ) / τ, discretised with a zero-order hold.
//! The law runs eq. 28-29's disturbance model on it: ν(k) = x̂(k) − x⁻(k), the Kalman
//! correction, and d(k) = y(k) − C x̂(k), held while a period has no measurement. The arm's
//! angle is never measured: the filter predicts it from the commands and corrects it only
//! through what the position does.
//!
//! The axes are apart (the paper's model, weights and Kalman gain are per axis), so the law is
//! two three-state laws. `no_std`, no allocation, no panic.

use crate::law::{Action, ControlLaw, LawInputs};
use crate::linalg::{add, dot, mat_vec};

/// One axis's model and gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LagAxisGains {
    /// A of the augmented model x(k+1) = A x(k) + B u(k), state [x, ẋ, ϕ].
    pub a: [[f32; 3]; 3],
    /// B of the augmented model.
    pub b: [f32; 3],
    /// The steady-state Kalman gain L of x̂ = x⁻ + L (y − x⁻₀) (the position is measured).
    pub l: [f32; 3],
    /// K_sp of the reduced law (eq. 34 with the set-point held over the horizon).
    pub k_sp: f32,
    /// K_x of the reduced law.
    pub k_x: [f32; 3],
    /// K_v of the reduced law, on B u(k−1) + ν(k).
    pub k_v: [f32; 3],
}

/// Both axes' gains ([x, y]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LagAwareMpcGains {
    /// Per axis.
    pub axes: [LagAxisGains; 2],
}

/// Words of [`LagAwareMpcGains::to_words`]: per axis A (9), B, L (3 each), K_sp, K_x, K_v.
pub const LAG_GAIN_WORDS: usize = 2 * (9 + 3 + 3 + 1 + 3 + 3);

impl LagAwareMpcGains {
    /// The gains as the PIL link's `G` message carries them: per axis A row by row, B, L,
    /// K_sp, K_x, K_v, floats as their bits, so the image runs the very gains the host does.
    pub fn to_words(&self) -> [u32; LAG_GAIN_WORDS] {
        let mut w = [0u32; LAG_GAIN_WORDS];
        let floats = self.axes.iter().flat_map(|g| {
            g.a.iter()
                .flatten()
                .chain(&g.b)
                .chain(&g.l)
                .chain(core::iter::once(&g.k_sp))
                .chain(&g.k_x)
                .chain(&g.k_v)
        });
        for (slot, v) in w.iter_mut().zip(floats) {
            *slot = v.to_bits();
        }
        w
    }

    /// Reads [`LagAwareMpcGains::to_words`]; `None` unless exactly [`LAG_GAIN_WORDS`] words.
    pub fn from_words(words: &[u32]) -> Option<LagAwareMpcGains> {
        let w: &[u32; LAG_GAIN_WORDS] = words.try_into().ok()?;
        let mut f = w.iter().map(|&b| f32::from_bits(b));
        let mut next = || f.next().unwrap_or(0.0);
        let mut axis = || {
            let mut g = LagAxisGains {
                a: [[0.0; 3]; 3],
                b: [0.0; 3],
                l: [0.0; 3],
                k_sp: 0.0,
                k_x: [0.0; 3],
                k_v: [0.0; 3],
            };
            g.a.iter_mut().flatten().for_each(|v| *v = next());
            g.b.iter_mut().for_each(|v| *v = next());
            g.l.iter_mut().for_each(|v| *v = next());
            g.k_sp = next();
            g.k_x.iter_mut().for_each(|v| *v = next());
            g.k_v.iter_mut().for_each(|v| *v = next());
            g
        };
        let x = axis();
        let y = axis();
        Some(LagAwareMpcGains { axes: [x, y] })
    }
}

/// One axis's filter state.
#[derive(Clone, Copy, Debug, Default)]
struct AxisState {
    /// x̂ = [x, ẋ, ϕ], `None` until the axis's first measurement.
    x: Option<[f32; 3]>,
    /// The last output disturbance d, held while a period has no measurement.
    d: f32,
}

/// The lag-aware MPC law.
#[derive(Clone, Copy, Debug)]
pub struct LagAwareMpc {
    gains: LagAwareMpcGains,
    axes: [AxisState; 2],
}

impl LagAwareMpc {
    /// The law of `gains`, nothing seen yet.
    pub fn new(gains: LagAwareMpcGains) -> LagAwareMpc {
        LagAwareMpc {
            gains,
            axes: [AxisState::default(); 2],
        }
    }

    /// The filter's estimate [x, ẋ, ϕ] of `axis`, once it has started.
    pub fn estimate(&self, axis: usize) -> Option<[f32; 3]> {
        self.axes[axis.min(1)].x
    }
}

/// One axis's period: the Kalman step on the augmented model, eq. 28-29, then the move.
/// `None` until the axis has been measured once.
fn axis_move(
    g: &LagAxisGains,
    s: &mut AxisState,
    y: Option<f32>,
    u_prev: f32,
    sp: f32,
) -> Option<f32> {
    let b_u = g.b.map(|b| b * u_prev);
    let (x, nu) = match (s.x, y) {
        (Some(x_prev), y) => {
            // x⁻ = A x̂(k−1) + B u(k−1), then the correction where the panel read the ball.
            let prior = add(&mat_vec(&g.a, &x_prev), &b_u);
            let innovation = y.map_or(0.0, |y| y - prior[0]);
            let nu = g.l.map(|l| l * innovation);
            (add(&prior, &nu), nu)
        }
        (None, Some(y)) => ([y, 0.0, u_prev], [0.0; 3]),
        (None, None) => return None,
    };
    if let Some(y) = y {
        s.d = y - x[0];
    }
    s.x = Some(x);
    let w = add(&b_u, &nu);
    Some(g.k_sp * (sp - s.d) - dot(&g.k_x, &x) - dot(&g.k_v, &w))
}

impl ControlLaw for LagAwareMpc {
    fn control(&mut self, i: &LawInputs<'_>) -> Option<Action> {
        // The loop's own estimate says whether the ball is seen at all; without it the loop
        // levels the plate and this law starts again with it.
        if i.estimate.is_none() {
            self.reset();
            return None;
        }
        let mut du = [None; 2];
        for (a, d) in du.iter_mut().enumerate() {
            let g = &self.gains.axes[a];
            *d = axis_move(
                g,
                &mut self.axes[a],
                i.measured[a],
                i.u_prev[a],
                i.setpoint[a],
            );
        }
        // An axis not read yet (or dead: the loop levels it) holds its angle; the other goes on.
        match du {
            [None, None] => None,
            [x, y] => Some(Action::Move([x.unwrap_or(0.0), y.unwrap_or(0.0)])),
        }
    }

    fn reset(&mut self) {
        self.axes = [AxisState::default(); 2];
    }

    fn reset_axis(&mut self, axis: usize) {
        self.axes[axis.min(1)] = AxisState::default();
    }

    fn is_decoupled(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gains_cross_the_link_as_their_bits() {
        let mut k = 0.0f32;
        let mut next = || {
            k += 1.25;
            k
        };
        let mut axis = || LagAxisGains {
            a: [
                [next(), next(), next()],
                [next(), next(), next()],
                [next(), next(), next()],
            ],
            b: [next(), next(), next()],
            l: [next(), next(), next()],
            k_sp: next(),
            k_x: [next(), next(), next()],
            k_v: [next(), -next(), f32::MIN_POSITIVE],
        };
        let g = LagAwareMpcGains {
            axes: [axis(), axis()],
        };
        let words = g.to_words();
        assert_eq!(LagAwareMpcGains::from_words(&words), Some(g));
        assert_eq!(LagAwareMpcGains::from_words(&words[1..]), None);
    }
}
