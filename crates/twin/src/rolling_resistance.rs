//! Coulomb rolling resistance and stiction of the ball on the panel (Rapier has none: a rolling
//! ball never stops on its own, and the MPC2 stall of §5 needs one).
//!
//! Model: a torque on the ball opposing its rolling relative to the plate — the part of the
//! relative angular velocity ω_rel = ω_ball − ω_plate parallel to the plate — of magnitude at
//! most μ_r·N·r (N the normal force). On a plate tilted by Φ that gives
//! I_c·α = m g r sin Φ − μ_r m g r cos Φ about the contact point, I_c = (7/5) m r², so
//! a = (5/7) g (sin Φ − μ_r cos Φ) while it rolls, and a ball at rest stays when tan Φ < μ_r.
//!
//! The cap must see the whole step, not only today's ω_rel. Rolling about the contact point,
//! one step of length dt changes the rolling rate by Δω = (τ_drive + τ) dt / I_c, with
//! τ_drive = m r (n × g) the gravity torque about the contact (magnitude m g r sin slope). The
//! torque that ends the step with no relative rolling is τ* = −I_c ω_t / dt − τ_drive. If
//! |τ*| is within the cap the resistance applies τ* (it stops the ball or holds it exactly);
//! otherwise it applies the whole cap against the rolling. It can therefore stop the rolling
//! but never reverse it. Using only −I_c ω_t/dt would let gravity add a·dt of speed every step
//! before the torque reacts: a resting ball would creep by ~a·dt² per step.
//!
//! ## Stuck: a ball in its dent
//!
//! A ball at rest presses a dent into the panel's PET film; to roll it must climb out, so its
//! breakaway resistance μ_s (`static_rolling_resistance`, μ_s ≥ μ_r) exceeds the rolling one.
//! Being stuck is a *state* ([`Grip`]), not a reading of today's angular rates: it begins when
//! the rolling comes to rest (the stop torque τ* is within μ_r N r, or the rolling would
//! reverse within the step and τ* is within μ_s N r — Karnopp's stick condition) and it lasts
//! while
//!
//! - the static load, the gravity torque |τ_drive| that the dent must carry for the ball to
//!   stay, is within μ_s N₀ r (N₀ = m g cos slope, the static normal force: tan slope ≤ μ_s),
//!   and
//! - the ball's contact point stays within the dent: closer than its half-width δ
//!   (`dent_half_width_m`) to where the ball came to rest, measured along the plate.
//!
//! Either one broken, the ball breaks away: the cap drops to μ_r N r, against the drive. A
//! ball that hops off for a step (a servo step can drop the plate under it faster than g)
//! keeps its dent if it lands back inside it.
//!
//! Why a state and why the travel test: the plate is moved by the servos. In the step a servo
//! starts, the plate gains an angular velocity Ω the ball does not share yet, so ω_rel jumps by
//! −ΔΩ. That jump *is* the plate's pseudo-force on the ball: in the plate's frame its angular
//! acceleration Ω̇ acts on the ball with the Euler force −m Ω̇ × r_c at the centre (lever r
//! about the contact, with the pivot on the plate's surface) and the Euler torque −I Ω̇ about
//! the centre, together −I_c Ω̇ about the contact point: exactly the −I_c ΔΩ/dt that τ* sees.
//! A servo step of 0.1° of arm turns the plate by 2.5e-4 rad within one 1 ms step: τ* is then
//! about 7e-3 N·m, a hundred times μ_s N r, yet the ball only rolls r·Δα ≈ 4 µm inside its dent
//! (the plate turns under it). Reading "at rest" off ω_rel dropped the cap to μ_r at every servo
//! step, so μ_s never acted once the servos moved the plate. The dent test asks the physical
//! question instead: has the ball rolled out of its dent?
//!
//! While stuck, the holding torque (within μ_s N r) aims the ball back to the bottom of its
//! dent: it targets a relative rolling that closes the offset e with time constant
//! [`RETURN_STEPS`] steps, no faster than the hold's margin over the load can brake, so a plate
//! that tilts and comes back leaves the ball where it was instead of ratcheting it out step by
//! step.
//!
//! Viscous part: a torque −c' I_c ω_t (ω_t the rolling part of ω_rel) while the ball touches
//! the plate, so that I_c ω̇_t = −c I_c ω_t on a level plate: the rolling speed decays as
//! e^(−c t), and on a tilt Φ the ball tends to (5/7) g sin Φ / c. c' = (1 − e^(−c dt)) / dt
//! makes the discrete steps decay exactly as e^(−c t). The Coulomb part then acts on what is
//! left: the stop torque it compares with its cap already counts the viscous torque, so
//! together they still stop the rolling but never reverse it.
//!
//! Left to Rapier: the plate's centripetal and Coriolis pseudo-forces on the ball (Ω² r and
//! 2 Ω × v, both below 0.06 m/s² at the servos' top speed) act through the contact as they do
//! on the rig; the stuck ball's return to the bottom of its dent absorbs them.

use rapier3d::math::glamx::DVec3;

/// Below this rolling speed at the contact [m/s] the ball counts as not rolling when choosing
/// the direction of a saturated torque.
const ROLLING_EPS_M_S: f64 = 1e-6;

/// A stuck ball displaced within its dent is brought back with this time constant, in physics
/// steps: long enough that the step's deadbeat velocity control stays smooth, short against
/// the 50 steps of a control period.
pub const RETURN_STEPS: f64 = 10.0;

/// Whether the ball sits in a dent of the film or rolls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Grip {
    /// At rest in the dent it pressed at plate-frame `dent` [m] (its contact point then).
    Stuck { dent: [f64; 2] },
    /// Rolling (or sliding, or in the air).
    Rolling,
}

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
    /// Breakaway resistance μ_s ≥ μ_r, the cap while the ball is stuck.
    pub mu_s: f64,
    /// Viscous rolling resistance c [1/s] (the rolling speed's decay rate on a level plate).
    pub viscous: f64,
    /// Normal force [N] (the previous step's, from the contact impulse).
    pub normal_force: f64,
    /// Physics step [s].
    pub dt: f64,
    /// Stuck in a dent: the contact point's offset from the dent's bottom, along the plate
    /// (world frame) [m]; `None` while rolling.
    pub stuck_offset: Option<DVec3>,
    /// Half-width δ of the dent [m]: a stuck ball rolled farther than this has left it.
    pub dent_half_width: f64,
}

/// What the resistance does over the coming step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resistance {
    /// Torque [N·m] to apply to the ball (zero without contact).
    pub torque: DVec3,
    /// The ball is stuck at the end of the step (it was, and held; or it came to rest).
    pub stuck: bool,
}

/// The resistance over the coming step.
pub fn resistance(s: &RollingState) -> Resistance {
    // Also catches NaN inputs: no torque rather than a poisoned one. A ball that hops off for
    // a step (the plate dropping away under it faster than it falls) lands back in its dent
    // if it has not moved out of it.
    if !(s.normal_force > 0.0 && s.dt > 0.0) {
        return Resistance {
            torque: DVec3::ZERO,
            stuck: s
                .stuck_offset
                .is_some_and(|o| o.length() <= s.dent_half_width),
        };
    }
    let n = s.normal;
    let rel = s.ball_angvel - s.plate_angvel;
    let rolling = rel - rel.dot(n) * n;
    let inertia_contact = 1.4 * s.mass * s.radius * s.radius;
    let viscous = if s.viscous > 0.0 {
        -(1.0 - (-s.viscous * s.dt).exp()) / s.dt * inertia_contact * rolling
    } else {
        DVec3::ZERO
    };
    let rolling_cap = s.mu_r * s.normal_force * s.radius;
    let hold_cap = s.mu_s.max(s.mu_r) * s.normal_force * s.radius;
    if hold_cap.is_nan() || hold_cap <= 0.0 {
        return Resistance {
            torque: viscous,
            stuck: false,
        };
    }
    let drive = s.mass * s.radius * n.cross(s.gravity);
    match s.stuck_offset {
        Some(offset) => {
            let in_dent = offset.length() <= s.dent_half_width;
            // The static load against the dent's strength at the static normal force, so a
            // one-step dip of N (the plate jerking down) does not count as a breakaway:
            // |τ_drive| ≤ μ_s m |g_n| r, i.e. tan(slope) ≤ μ_s.
            let static_normal = (-s.mass * s.gravity.dot(n)).max(0.0);
            let static_cap = s.mu_s.max(s.mu_r) * static_normal * s.radius;
            if in_dent && drive.length() <= static_cap {
                // Back to the bottom of the dent at −offset/T, but never faster than what the
                // hold left over after the load can brake (v² = 2 a e, halved for the discrete
                // steps): near μ_s the margin is small, and a faster return would overshoot the
                // bottom and walk the ball out of its dent. No slip at the contact,
                // v = ω × (−r n), so the rolling that moves the contact at v is n × v / r.
                let e = offset.length();
                let margin = (static_cap - drive.length()) * s.radius / inertia_contact;
                let speed = (e / (RETURN_STEPS * s.dt)).min(0.5 * (2.0 * margin * e).sqrt());
                let v_back = if e > 0.0 {
                    -speed / e * offset
                } else {
                    DVec3::ZERO
                };
                let back = n.cross(v_back) / s.radius;
                let needed = -inertia_contact / s.dt * (rolling - back) - drive - viscous;
                return Resistance {
                    torque: clamp_len(needed, hold_cap) + viscous,
                    stuck: true,
                };
            }
            // Out of the dent, or a load the dent cannot carry: it rolls, against the drive.
            let needed = -inertia_contact / s.dt * rolling - drive - viscous;
            Resistance {
                torque: clamp_len(needed, rolling_cap) + viscous,
                stuck: false,
            }
        }
        None => {
            let needed = -inertia_contact / s.dt * rolling - drive - viscous;
            let needed_len = needed.length();
            let rolling_len = rolling.length();
            if needed_len <= rolling_cap {
                // μ_r alone stops it within the step: at rest, in a dent from now on.
                return Resistance {
                    torque: needed + viscous,
                    stuck: true,
                };
            }
            if rolling_len * s.radius <= ROLLING_EPS_M_S {
                // Not rolling, not held (just landed, or set down on a steep tilt).
                return Resistance {
                    torque: rolling_cap / needed_len * needed + viscous,
                    stuck: false,
                };
            }
            let against = -rolling / rolling_len;
            // The rolling stops or reverses within the step under μ_r: at that instant the
            // ball is at rest, and the dent holds it if τ* is within μ_s N r (Karnopp).
            if needed.dot(against) <= rolling_cap && needed_len <= hold_cap {
                return Resistance {
                    torque: needed + viscous,
                    stuck: true,
                };
            }
            Resistance {
                torque: rolling_cap * against + viscous,
                stuck: false,
            }
        }
    }
}

/// `v` shortened to at most `cap`.
fn clamp_len(v: DVec3, cap: f64) -> DVec3 {
    let len = v.length();
    if len <= cap { v } else { cap / len * v }
}
