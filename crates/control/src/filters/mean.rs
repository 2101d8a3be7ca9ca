//! Arithmetic mean of the period's samples (eq. 37), accumulated as they arrive.

use super::Averager;

/// Running sum and count of one axis' samples.
#[derive(Clone, Copy, Debug)]
pub struct Mean {
    sum: f32,
    n: u32,
}

impl Averager for Mean {
    fn new() -> Self {
        // −0.0 is the additive identity of IEEE-754 (0.0 would turn a sum of −0.0 into +0.0),
        // and what `Iterator::sum` starts from.
        Self { sum: -0.0, n: 0 }
    }

    #[inline(always)]
    fn push(&mut self, value: f32) {
        self.sum += value;
        self.n += 1;
    }

    /// The mean in sample order, `None` when nothing was pushed.
    fn finish(&mut self) -> Option<f32> {
        (self.n > 0).then(|| self.sum / self.n as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mean(values: &[f32]) -> Option<f32> {
        let mut m = Mean::new();
        values.iter().for_each(|&v| m.push(v));
        m.finish()
    }

    #[test]
    fn mean_of_values() {
        assert_eq!(mean(&[]), None);
        assert_eq!(mean(&[1.0, 2.0, 6.0]), Some(3.0));
        assert!(mean(&[-0.0, -0.0]).unwrap().is_sign_negative());
    }
}
