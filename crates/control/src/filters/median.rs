//! Median of the period's samples, the alternative to the mean named in §4.1, by selection
//! (O(n)) instead of a full sort, on a buffer the filter keeps between periods: no allocation,
//! and nothing to clear or copy per period.
//!
//! The samples are ADC counts of touches, so positive and finite, and positive floats order
//! like their bit patterns: selection compares integers. Counts → metres is monotone (and
//! applied to the middle sample(s) only), so the median in metres is bit for bit the one of
//! the samples converted first.

use super::{Averager, SAMPLES_MAX};

/// One axis' samples of this period as bit patterns, in a buffer borrowed from the filter.
#[derive(Debug)]
pub struct Median<'a> {
    keys: &'a mut [u32; SAMPLES_MAX],
    n: usize,
}

impl<'a> Median<'a> {
    /// An empty median over `keys`, whose old contents are ignored.
    pub fn new(keys: &'a mut [u32; SAMPLES_MAX]) -> Self {
        Self { keys, n: 0 }
    }
}

impl Averager for Median<'_> {
    /// Takes a touch's count (positive, finite: see the module notes).
    #[inline(always)]
    fn push(&mut self, count: f32) {
        // The filter pushes at most SAMPLES_MAX values per period (it ignores the samples
        // beyond), so the index never wraps; the modulo only spares a bounds test.
        self.keys[self.n % SAMPLES_MAX] = count.to_bits();
        self.n += 1;
    }

    /// The middle sample (mean of the two middle ones for an even count) converted by
    /// `metres`, which must be monotone; `None` if empty.
    fn finish(&mut self, metres: impl Fn(f32) -> f32) -> Option<f32> {
        let n = self.n.min(SAMPLES_MAX);
        if n == 0 {
            return None;
        }
        let mid = n / 2;
        let (below, &mut upper, _) = self.keys[..n].select_nth_unstable(mid);
        let upper = metres(f32::from_bits(upper));
        Some(if n % 2 == 1 {
            upper
        } else {
            // The lower middle one is the largest of those below the upper one.
            let lower = below
                .iter()
                .copied()
                .max()
                .map_or(upper, |k| metres(f32::from_bits(k)));
            0.5 * (lower + upper)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn median(values: &[f32]) -> Option<f32> {
        let mut keys = [0; SAMPLES_MAX];
        let mut m = Median::new(&mut keys);
        values.iter().for_each(|&v| m.push(v));
        m.finish(|c| c)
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
    fn a_reused_buffer_forgets_the_last_period() {
        let mut keys = [0; SAMPLES_MAX];
        let mut m = Median::new(&mut keys);
        [9.0, 8.0, 7.0, 6.0].iter().for_each(|&v| m.push(v));
        m.finish(|c| c);
        let mut m = Median::new(&mut keys);
        [1.0, 3.0].iter().for_each(|&v| m.push(v));
        assert_eq!(m.finish(|c| c), Some(2.0));
    }

    #[test]
    fn selection_equals_the_sorted_median_bit_for_bit() {
        // A small LCG: deterministic, no dev-dependency.
        let mut s = 0x2545_f491u32;
        let mut next = || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            s
        };
        // Counts of touches: positive and finite, from the smallest subnormal to f32::MAX.
        let specials = [f32::from_bits(1), f32::MIN_POSITIVE, 4095.0, f32::MAX];
        for len in 0..=SAMPLES_MAX {
            let values: std::vec::Vec<f32> = (0..len)
                .map(|_| match next() % 16 {
                    0 => specials[(next() % 4) as usize],
                    // Few distinct values, so ties are common.
                    1..=8 => 2046.0 + (next() % 5) as f32,
                    _ => 1.0 + (next() % 4_094_000) as f32 * 1e-3,
                })
                .collect();
            let (a, b) = (median(&values), sorted_median(&values));
            assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits), "{values:?}");
            // Converted through a decreasing map (a panel axis counting the other way), the
            // median is still the middle of the converted samples.
            let flip = |c: f32| (c - 2048.0) * -7.9e-5;
            let mut keys = [0; SAMPLES_MAX];
            let mut m = Median::new(&mut keys);
            values.iter().for_each(|&v| m.push(v));
            let converted: std::vec::Vec<f32> = values.iter().map(|&v| flip(v)).collect();
            assert_eq!(
                m.finish(flip).map(f32::to_bits),
                sorted_median(&converted).map(f32::to_bits),
                "{values:?}"
            );
        }
    }
}
