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
        let keys = &mut self.keys[..n];
        select_middle(keys, mid);
        let (below, rest) = keys.split_at(mid);
        let upper = metres(f32::from_bits(rest[0]));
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

/// Puts the `k`-th smallest of `keys` at `keys[k]`, the smaller ones before it and the larger
/// ones after (Wirth's selection, *Algorithms + Data Structures = Programs*, 1976): Hoare
/// partitions around the element at `k` itself. A period's samples come in time order from a
/// ball that moves little within 50 ms, so the element in the middle is close to the median and
/// each partition discards most of the rest: about 2n comparisons, each a load, a compare and a
/// branch, against the general-purpose `select_nth_unstable`'s pivot sampling and
/// block partitions (tick bench, median of 50: 4 278 → 3 793 instructions per tick, the same
/// output bits). The worst case is O(n²): each pass scans [lo, hi] once and shrinks it by at
/// least one, so at most n(n+1)/2 = 8 256 comparisons for n = `SAMPLES_MAX` (128), some
/// 33 000 instructions, 0.4 ms at 84 MHz: a bounded time, under a hundredth of the period.
fn select_middle(keys: &mut [u32], k: usize) {
    // Signed indices: j may step to one below `lo` (to −1 when lo = 0).
    let k = k as isize;
    let (mut lo, mut hi) = (0isize, keys.len() as isize - 1);
    if k > hi {
        return;
    }
    let at = |keys: &[u32], i: isize| keys[i as usize];
    while lo < hi {
        let pivot = at(keys, k);
        let (mut i, mut j) = (lo, hi);
        while i <= j {
            // The pivot itself stops both scans: i never passes k's value, nor j.
            while at(keys, i) < pivot {
                i += 1;
            }
            while pivot < at(keys, j) {
                j -= 1;
            }
            if i <= j {
                keys.swap(i as usize, j as usize);
                i += 1;
                j -= 1;
            }
        }
        if j < k {
            lo = i;
        }
        if k < i {
            hi = j;
        }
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
