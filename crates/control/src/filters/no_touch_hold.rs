//! The no-touch filter of §4.1: when the films do not touch, the panel driver returns 0 or NaN;
//! such a value is ignored and the last meaningful one is used instead (the hold itself lives
//! in [`super::jump_reject::JumpReject::held`]).

/// True when a raw reading is a real touch: finite, above zero and within the ADC's range.
#[inline]
pub fn is_touch(count: f32, full_scale_counts: f32) -> bool {
    count.is_finite() && count > 0.0 && count <= full_scale_counts
}

/// [`is_touch`] with its thresholds decided once per period, as one unsigned comparison of
/// the reading's bits. Positive floats order like their bit patterns; zero, negatives (sign
/// bit set), ±inf and NaN (exponent all ones) all fall outside `1 ..= bits(full scale)`, so the
/// sample loop needs no separate finiteness test.
#[derive(Clone, Copy, Debug)]
pub struct TouchWindow {
    /// bits(full scale) for a positive full scale (f32::MAX for +inf), 0 (nothing is a touch)
    /// for zero, negative or NaN.
    limit: u32,
}

impl TouchWindow {
    /// The window (0, `full_scale_counts`] of counts that are a touch.
    pub fn new(full_scale_counts: f32) -> Self {
        let limit = if full_scale_counts > f32::MAX {
            f32::MAX.to_bits()
        } else if full_scale_counts > 0.0 {
            full_scale_counts.to_bits()
        } else {
            0
        };
        Self { limit }
    }

    /// Whether `count` is a touch: above 0 and at most full scale (NaN is not).
    #[inline(always)]
    pub fn contains(&self, count: f32) -> bool {
        count.to_bits().wrapping_sub(1) < self.limit
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_window_agrees_with_is_touch() {
        let counts = [
            0.0,
            -0.0,
            -1.0,
            1.0,
            f32::MIN_POSITIVE,
            2048.0,
            4095.0,
            4096.0,
            f32::MAX,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        for full_scale in [
            4095.0,
            0.0,
            -5.0,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ] {
            let w = TouchWindow::new(full_scale);
            for c in counts {
                assert_eq!(
                    w.contains(c),
                    is_touch(c, full_scale),
                    "{c} of {full_scale}"
                );
            }
        }
    }

    #[test]
    fn zero_nan_inf_and_out_of_range_are_no_touch() {
        for bad in [
            0.0,
            -1.0,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            4096.0,
            1e30,
        ] {
            assert!(!is_touch(bad, 4095.0), "{bad} taken as a touch");
        }
        for good in [1.0, 2048.0, 4095.0] {
            assert!(is_touch(good, 4095.0), "{good} not taken as a touch");
        }
    }
}
