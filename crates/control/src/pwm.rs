//! Servo-arm angle to timer compare value, as in the paper's Listing 1:
//! CCR = u · ticks_per_degree · 180/π + offset, converted to an integer register value
//! (truncation, as C's float-to-unsigned assignment) and clamped.

use crate::config::PwmScaling;

/// Compare values [x → TIM2 CCR3, y → TIM2 CCR2] for servo-arm angles u [ϕ, θ] in rad.
pub fn compare_values(u: [f32; 2], pwm: &PwmScaling) -> [u16; 2] {
    let mut out = [0u16; 2];
    for n in 0..2 {
        let ticks = u[n] * pwm.ticks_per_degree * (180.0 / core::f32::consts::PI) + pwm.offset[n];
        // `as` saturates (NaN → 0), so any input lands inside [min, max] after the clamp.
        // In u32: the FPU converts to 32 bits, saturating the same way, in one instruction
        // (the 16-bit conversion takes a dozen), and since max ≤ u16::MAX the clamp gives
        // what it gives after `as u16`.
        let ticks = (ticks as u32)
            .max(u32::from(pwm.min_ticks[n]))
            .min(u32::from(pwm.max_ticks[n]));
        out[n] = ticks as u16;
    }
    out
}

/// The servo-arm angle a compare value asks for (the inverse of [`compare_values`] up to the
/// truncation), in rad. Used for open-loop schedules and for recording.
pub fn angle_of_compare(ticks: u16, axis: usize, pwm: &PwmScaling) -> f32 {
    let axis = axis.min(1);
    (f32::from(ticks) - pwm.offset[axis]) / pwm.ticks_per_degree * (core::f32::consts::PI / 180.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn listing_one_scaling() {
        let p = PwmScaling::PAPER;
        assert_eq!(compare_values([0.0, 0.0], &p), [1150, 1100]);
        // 10° → 100 ticks above the offset.
        let ten = 10.0f32.to_radians();
        let c = compare_values([ten, ten], &p);
        assert!((1249..=1250).contains(&c[0]), "{c:?}");
        assert!((1199..=1200).contains(&c[1]), "{c:?}");
        // x clamps at 1300 (Listing 1): +20° would be 1350.
        assert_eq!(compare_values([20f32.to_radians(), 0.0], &p)[0], 1300);
        // Truncation: 0.09° is 0.9 ticks and is lost, as on the board.
        assert_eq!(compare_values([0.09f32.to_radians(), 0.0], &p)[0], 1150);
    }

    #[test]
    fn garbage_angles_stay_in_range() {
        let p = PwmScaling::PAPER;
        for u in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e30] {
            let c = compare_values([u, u], &p);
            for n in 0..2 {
                assert!(
                    c[n] >= p.min_ticks[n] && c[n] <= p.max_ticks[n],
                    "{u} → {c:?}"
                );
            }
        }
    }

    #[test]
    fn clamping_in_u32_is_clamping_after_the_16_bit_conversion() {
        let specials = [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.5,
            65535.9,
            65536.0,
        ];
        let ramp = (-20_000..20_000).map(|i| i as f32 * 3.7);
        for t in specials.into_iter().chain(ramp) {
            for (lo, hi) in [(900, 1300), (0, u16::MAX), (1300, 900), (70, 70)] {
                let in_u32 = (t as u32).max(u32::from(lo)).min(u32::from(hi)) as u16;
                assert_eq!(in_u32, (t as u16).max(lo).min(hi), "{t} in {lo}..{hi}");
            }
        }
    }

    #[test]
    fn angle_of_compare_inverts() {
        let p = PwmScaling::PAPER;
        let a = angle_of_compare(1250, 0, &p);
        assert!((a.to_degrees() - 10.0).abs() < 1e-4);
    }
}
