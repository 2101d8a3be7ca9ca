//! Arithmetic mean of the period's samples (eq. 37), accumulated as they arrive.
//!
//! The sum is kept in ADC counts and converted to metres once, at the end: one subtraction and
//! one multiplication per period instead of per sample. Real counts are integers (12 bits), so
//! a period's sum of at most `SAMPLES_MAX` of them is exact in `f32` and the mean is rounded
//! once; summing metres rounded every sample.

use super::Averager;

/// Running sum and count of one axis' samples.
#[derive(Clone, Copy, Debug)]
pub struct Mean {
    sum: f32,
    n: u32,
}

impl Mean {
    /// No samples yet.
    pub fn new() -> Self {
        // −0.0 is the additive identity of IEEE-754: the sum is exactly the samples' sum.
        Self { sum: -0.0, n: 0 }
    }
}

impl Default for Mean {
    fn default() -> Self {
        Self::new()
    }
}

impl Averager for Mean {
    #[inline(always)]
    fn push(&mut self, count: f32) {
        self.sum += count;
        self.n += 1;
    }

    /// The mean in sample order, converted by `metres`; `None` when nothing was pushed.
    fn finish(&mut self, metres: impl Fn(f32) -> f32) -> Option<f32> {
        (self.n > 0).then(|| metres(self.sum / self.n as f32))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mean(values: &[f32]) -> Option<f32> {
        let mut m = Mean::new();
        values.iter().for_each(|&v| m.push(v));
        m.finish(|c| 2.0 * c)
    }

    #[test]
    fn mean_of_values_then_converted() {
        assert_eq!(mean(&[]), None);
        assert_eq!(mean(&[1.0, 2.0, 6.0]), Some(6.0));
        assert!(mean(&[-0.0, -0.0]).unwrap().is_sign_negative());
    }
}
