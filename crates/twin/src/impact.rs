//! Newton's impact law for the ball landing on the plate, solved on the flight's parabola
//! within the step.
//!
//! Rapier resolves a landing in the step its contact begins: the ball stops at the surface and
//! leaves at the step's end with e times its normal speed at the *start* of that step. At 1 ms
//! the ball still falls up to a millimetre inside the step, so it hits faster than Rapier's
//! speed, and it leaves from the surface at the step's end rather than at the impact. The
//! rebound falls short by up to about g·dt in speed, whatever the bounce (measured from 50 mm
//! at e = 0.7: 1.5 to 12 mm/s, by where in the step the impact falls), which matters more as
//! the bounces shrink: the fourth apex was 13 % low and the sixth 29 %
//! (scenes/studies/README.md). This module puts the impact where the parabola meets
//! the plate instead: the relative normal speed v* there becomes e·v* (Newton), and the ball
//! flies on from that instant to the end of the step.
//!
//! Rapier's velocity is not the velocity at the step's end: with N solver substeps each adding
//! its share of gravity, the end positions lie on the exact parabola whose velocity differs by
//! g·dt/(2N) (measured: the step's mean velocity is the stored one plus (N−1)/(2N) g·dt). Both
//! ends of the computation convert with that, so the flight after the bounce samples the exact
//! parabola and the apexes lie at e²ⁿ h.

/// The ball's motion along the plate normal at the start of the step in which its contact
/// with the plate began.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Approach {
    /// Gap between the ball's lowest point and the plate [m] (negative: already below it).
    pub gap: f64,
    /// Normal velocity relative to the plate [m/s] (negative: approaching), the true one at
    /// the step start, not Rapier's stored velocity.
    pub normal_speed: f64,
    /// Gravity's pull towards the plate, −g·n [m/s²] (g on a level plate).
    pub gravity: f64,
    /// Step [s].
    pub dt: f64,
}

/// The ball's motion along the plate normal at the end of the step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Gap above the plate [m].
    pub gap: f64,
    /// Normal velocity relative to the plate [m/s], the true one at the step's end.
    pub normal_speed: f64,
}

/// What the step's new contact was.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Landing {
    /// The parabola meets the plate only after the step's end (Rapier's contact margin saw the
    /// ball coming and stopped it early): it has not touched yet and flies on.
    Ahead(Motion),
    /// It met the plate in the step and rebounded.
    Bounce {
        /// The motion at the step's end.
        after: Motion,
        /// The impact's normal impulse per unit mass, (1 + e)·v* [m/s].
        delta_v: f64,
    },
}

/// The landing of `approach` with restitution `e`, or `None` when the twin leaves it to
/// Rapier's contact: the ball does not approach the plate, or its rebound speed e·v* would be
/// at most 2 g·dt, a flight of at most four steps (an apex of 2 g dt² ≈ 20 µm at 1 ms) that
/// the step cannot resolve anyway. Those are the micro-hops of a ball rolling on a moving
/// plate, which so keep Rapier's behaviour.
pub fn landing(approach: &Approach, e: f64) -> Option<Landing> {
    let &Approach {
        gap,
        normal_speed: a,
        gravity,
        dt,
    } = approach;
    if a >= 0.0 {
        return None;
    }
    // Gap on the parabola: gap + a s − γ s²/2. The downward crossing is at
    // s* = 2 gap / (D − a) with D = √(a² + 2γ gap) = v*, the impact speed; s* < 0 when the
    // ball is already below the surface (it crossed during the previous step), so the
    // parabola is followed back to the crossing.
    let impact = (a * a + 2.0 * gravity * gap).max(0.0).sqrt();
    let out = e * impact;
    if out <= 2.0 * gravity * dt {
        return None;
    }
    let s = 2.0 * gap / (impact - a);
    if s > dt {
        return Some(Landing::Ahead(Motion {
            gap: gap + a * dt - 0.5 * gravity * dt * dt,
            normal_speed: a - gravity * dt,
        }));
    }
    let tau = dt - s;
    Some(Landing::Bounce {
        after: Motion {
            gap: out * tau - 0.5 * gravity * tau * tau,
            normal_speed: out - gravity * tau,
        },
        delta_v: out + impact,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 9.80665;

    #[test]
    fn an_impact_inside_the_step_rebounds_from_the_crossing() {
        // 0.5 mm above the plate at 0.4 m/s: the parabola crosses at s* ≈ 1.2 ms, inside a
        // 2 ms step.
        let a = Approach {
            gap: 0.5e-3,
            normal_speed: -0.4,
            gravity: G,
            dt: 2e-3,
        };
        let Some(Landing::Bounce { after: r, delta_v }) = landing(&a, 0.5) else {
            panic!("no bounce");
        };
        let v_star = (0.4f64 * 0.4 + 2.0 * G * 0.5e-3).sqrt();
        let s = (v_star - 0.4) / G;
        let tau = 2e-3 - s;
        assert!((r.normal_speed - (0.5 * v_star - G * tau)).abs() < 1e-12);
        assert!((r.gap - (0.5 * v_star * tau - 0.5 * G * tau * tau)).abs() < 1e-12);
        assert!((delta_v - 1.5 * v_star).abs() < 1e-12);
        // Energy along the normal after the bounce is e² times the one at impact.
        let e_after = 0.5 * r.normal_speed.powi(2) + G * r.gap;
        assert!((e_after / (0.5 * v_star * v_star) - 0.25).abs() < 1e-9);
    }

    #[test]
    fn a_ball_already_below_the_surface_is_followed_back_to_the_crossing() {
        let a = Approach {
            gap: -0.1e-3,
            normal_speed: -1.0,
            gravity: G,
            dt: 1e-3,
        };
        let Some(Landing::Bounce { after: r, .. }) = landing(&a, 0.7) else {
            panic!("no bounce");
        };
        let v_star = (1.0f64 - 2.0 * G * 0.1e-3).sqrt();
        let e_after = 0.5 * r.normal_speed.powi(2) + G * r.gap;
        assert!((e_after / (0.5 * v_star * v_star) - 0.49).abs() < 1e-9);
        assert!(r.gap > 0.0);
    }

    #[test]
    fn no_bounce_when_separating_or_too_slow_to_resolve() {
        let mut a = Approach {
            gap: 0.0,
            normal_speed: 0.1,
            gravity: G,
            dt: 1e-3,
        };
        assert_eq!(landing(&a, 0.5), None);
        // e·v* = 19 mm/s < 2 g·dt = 19.6 mm/s: a flight of under four steps.
        a.normal_speed = -0.038;
        assert_eq!(landing(&a, 0.5), None);
        a.normal_speed = -0.04;
        assert!(matches!(landing(&a, 0.5), Some(Landing::Bounce { .. })));
        assert_eq!(landing(&a, 0.0), None);
    }

    #[test]
    fn a_ball_that_reaches_the_plate_after_the_step_flies_on() {
        // 0.6 mm above at 0.47 m/s: 0.48 mm of fall in the step, the crossing comes later.
        let a = Approach {
            gap: 0.6e-3,
            normal_speed: -0.47,
            gravity: G,
            dt: 1e-3,
        };
        let Some(Landing::Ahead(m)) = landing(&a, 0.7) else {
            panic!("landed");
        };
        assert!((m.gap - (0.6e-3 - 0.47e-3 - 0.5 * G * 1e-6)).abs() < 1e-12);
        assert!((m.normal_speed - (-0.47 - G * 1e-3)).abs() < 1e-12);
    }
}
