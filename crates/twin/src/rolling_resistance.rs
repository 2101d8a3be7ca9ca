//! Coulomb rolling resistance and stiction of the ball on the panel (Rapier has none: a rolling
//! ball never stops on its own, and the MPC2 stall of §5 needs one).
//!
//! Model: a torque on the ball opposing its rolling relative to the plate — the part of the
//! relative angular velocity ω_rel = ω_ball − ω_plate parallel to the plate — of magnitude at
//! most μ_r·N·r (N the normal force). On a plate tilted by Φ that gives
//! I_c·α = m g r sin Φ − μ_r m g r cos Φ about the contact point, I_c = (7/5) m r², so
//! a = (5/7) g (sin Φ − μ_r cos Φ) while it rolls, and a ball at rest stays when tan Φ < μ_r.
//!
//! Stiction needs the cap to see the whole step, not only today's ω_rel. Rolling about the
//! contact point, one step of length dt changes the rolling rate by
//! Δω = (τ_drive + τ) dt / I_c, with τ_drive = m r (n × g) the gravity torque about the contact
//! (magnitude m g r sin slope). The torque that ends the step with no relative rolling is
//! τ* = −I_c ω_t / dt − τ_drive. If |τ*| ≤ μ_r N r the resistance applies τ* (it stops the ball
//! or holds it exactly); otherwise it applies the full μ_r N r against the rolling (or, from
//! rest, against the drive). It can therefore stop the rolling but never reverse it. Using only
//! −I_c ω_t/dt would let gravity add a·dt of speed every step before the torque reacts: a
//! resting ball would creep by ~a·dt² per step.
//!
//! Breakaway: while the ball is at rest the cap is μ_s N r (μ_s ≥ μ_r, the
//! `static_rolling_resistance`), so it stays on tilts up to tan Φ < μ_s; once it rolls the cap
//! drops to μ_r N r and it accelerates at (5/7) g (sin Φ − μ_r cos Φ). With μ_s = μ_r (the
//! default) the two coincide.
//!
//! Viscous part: a torque −c' I_c ω_t (ω_t the rolling part of ω_rel) while the ball touches
//! the plate, so that I_c ω̇_t = −c I_c ω_t on a level plate: the rolling speed decays as
//! e^(−c t), and on a tilt Φ the ball tends to (5/7) g sin Φ / c. c' = (1 − e^(−c dt)) / dt
//! makes the discrete steps decay exactly as e^(−c t). The Coulomb part then acts on what is
//! left: the stop torque it compares with its cap already counts the viscous torque, so
//! together they still stop the rolling but never reverse it.
//!
//! Left out of the drive: the plate's angular acceleration (pseudo-forces at the contact).
//! It only matters in the step a servo starts or stops, where the resistance saturates for a
//! step and Rapier's friction carries the rest.

use rapier3d::math::glamx::DVec3;

/// Below this rolling speed at the contact [m/s] the ball counts as not rolling when choosing
/// the direction of a saturated torque.
const ROLLING_EPS_M_S: f64 = 1e-6;

/// The state the rolling-resistance torque depends on (world frame, SI).
#[derive(Clone, Copy, Debug)]
pub struct RollingState {
    /// Ball angular velocity [rad/s].
    pub ball_angvel: DVec3,
    /// Plate angular velocity over the coming step [rad/s].
    pub plate_angvel: DVec3,
    /// Unit normal of the plate surface, pointing to the ball.
    pub normal: DVec3,
    /// Gravity [m/s²].
    pub gravity: DVec3,
    /// Ball mass [kg].
    pub mass: f64,
    /// Ball radius [m].
    pub radius: f64,
    /// Coefficient of rolling resistance μ_r.
    pub mu_r: f64,
    /// Breakaway resistance μ_s ≥ μ_r, the cap while the ball is at rest.
    pub mu_s: f64,
    /// Viscous rolling resistance c [1/s] (the rolling speed's decay rate on a level plate).
    pub viscous: f64,
    /// Normal force [N] (the previous step's, from the contact impulse).
    pub normal_force: f64,
    /// Physics step [s].
    pub dt: f64,
}

/// Torque [N·m] to apply to the ball during the coming step (zero without contact).
pub fn torque(s: &RollingState) -> DVec3 {
    // Also catches NaN inputs: no torque rather than a poisoned one.
    if !(s.normal_force > 0.0 && s.dt > 0.0) {
        return DVec3::ZERO;
    }
    let cap = s.mu_r * s.normal_force * s.radius;
    let n = s.normal;
    let rel = s.ball_angvel - s.plate_angvel;
    let rolling = rel - rel.dot(n) * n;
    let rolling_len = rolling.length();
    let at_rest = rolling_len * s.radius <= ROLLING_EPS_M_S;
    let inertia_contact = 1.4 * s.mass * s.radius * s.radius;
    let viscous = if s.viscous > 0.0 {
        -(1.0 - (-s.viscous * s.dt).exp()) / s.dt * inertia_contact * rolling
    } else {
        DVec3::ZERO
    };
    // A resting ball is held up to the breakaway torque; once it rolls, μ_r applies.
    let hold_cap = if at_rest {
        s.mu_s.max(s.mu_r) * s.normal_force * s.radius
    } else {
        cap
    };
    if hold_cap.is_nan() || hold_cap <= 0.0 {
        return viscous;
    }
    let drive = s.mass * s.radius * n.cross(s.gravity);
    let needed = -inertia_contact / s.dt * rolling - drive - viscous;
    let needed_len = needed.length();
    let coulomb = if needed_len <= hold_cap {
        needed
    } else if at_rest {
        // Breaking away: against the drive, with the rolling value.
        cap / needed_len * needed
    } else {
        -cap / rolling_len * rolling
    };
    coulomb + viscous
}
