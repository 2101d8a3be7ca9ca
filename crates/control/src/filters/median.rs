//! Median of the period's samples, the alternative to the mean named in §4.1, by selection
//! (O(n)) instead of a full sort, on a buffer in the filter's stack frame: no allocation.
//!
//! Samples are kept as integer keys of IEEE-754's total order (the map `f32::total_cmp` uses),
//! so selection compares integers and the result is bit for bit the sorted-array median.

use super::{Averager, SAMPLES_MAX};

/// The samples of one axis as total-order keys.
#[derive(Clone, Copy, Debug)]
pub struct Median {
    keys: [i32; SAMPLES_MAX],
    n: usize,
}

/// Total-order key of a float: flipping the magnitude bits of negatives makes signed integer
/// order equal `f32::total_cmp`. The map is its own inverse.
#[inline(always)]
fn key(bits: i32) -> i32 {
    bits ^ (((bits >> 31) as u32) >> 1) as i32
}

fn value(k: i32) -> f32 {
    f32::from_bits(key(k) as u32)
}

impl Averager for Median {
    fn new() -> Self {
        Self {
            keys: [0; SAMPLES_MAX],
            n: 0,
        }
    }

    #[inline(always)]
    fn push(&mut self, v: f32) {
        // The filter offers at most SAMPLES_MAX samples; more are ignored, never a panic.
        if let Some(slot) = self.keys.get_mut(self.n) {
            *slot = key(v.to_bits() as i32);
            self.n += 1;
        }
    }

    /// The middle sample (mean of the two middle ones for an even count), `None` if empty.
    fn finish(&mut self) -> Option<f32> {
        let n = self.n.min(SAMPLES_MAX);
        if n == 0 {
            return None;
        }
        let mid = n / 2;
        let (below, &mut upper, _) = self.keys[..n].select_nth_unstable(mid);
        Some(if n % 2 == 1 {
            value(upper)
        } else {
            // The lower middle one is the largest of those below the upper one.
            let lower = below.iter().copied().max().unwrap_or(upper);
            0.5 * (value(lower) + value(upper))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn median(values: &[f32]) -> Option<f32> {
        let mut m = Median::new();
        values.iter().for_each(|&v| m.push(v));
        m.finish()
    }

    /// The definition: sort by total order, take the middle.
    fn sorted_median(values: &[f32]) -> Option<f32> {
        let mut v = values.to_vec();
        v.sort_unstable_by(f32::total_cmp);
        let mid = v.len() / 2;
        match v.len() {
            0 => None,
            n if n % 2 == 1 => Some(v[mid]),
            _ => Some(0.5 * (v[mid - 1] + v[mid])),
        }
    }

    #[test]
    fn median_odd_even_and_spike() {
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&[1.0, 1.0, 100.0, 1.0, 1.0]), Some(1.0));
    }

    #[test]
    fn selection_equals_the_sorted_median_bit_for_bit() {
        let specials = [
            -0.0,
            0.0,
            f32::NAN,
            -f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        // A small LCG: deterministic, no dev-dependency.
        let mut s = 0x2545_f491u32;
        let mut next = || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            s
        };
        for len in 0..=SAMPLES_MAX {
            let values: std::vec::Vec<f32> = (0..len)
                .map(|_| match next() % 16 {
                    0 => specials[(next() % 6) as usize],
                    // Few distinct values, so ties are common.
                    1..=8 => (next() % 5) as f32 * 0.01 - 0.02,
                    _ => (next() as i32) as f32 * 1e-9,
                })
                .collect();
            let (a, b) = (median(&values), sorted_median(&values));
            assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits), "{values:?}");
        }
    }
}
