//! The panel sample filters of §4.1, chained over one control period:
//! no-touch hold → jump rejection → mean (eq. 37) or median of the n samples.
//! Each axis is filtered on its own: the panel reads x and y in separate pin
//! configurations (Table 1), so one can fail while the other does not.
//!
//! The chain runs in one pass over the samples and in ADC counts: the jump threshold is
//! converted to counts once (per axis, at construction) and only the period's average, or the
//! held value, is converted to metres. Everything that does not change within a period (the
//! touch window, the thresholds) is decided before the loop, and the average is accumulated
//! as the samples arrive. On the Cortex-M4F the sample loop is the bulk of a tick (50 sample
//! pairs against one Kalman step and one control law).
//!
//! Counts instead of metres changes results only in their last bits: the jump test
//! |c − l| ≤ t / |s| is |c − l|·|s| ≤ t up to rounding, which decides differently only for a
//! reading within a few parts per million of the threshold; the median is the same sample, so
//! the same bits; the mean is rounded differently, by at most 3 µm (a twenty-fifth of a
//! count) for 50 samples (see `tests::counts_match_the_chain_in_metres`). Real counts are
//! whole numbers, whose sum is exact: the mean in counts is the more accurate one.

pub mod jump_reject;
pub mod mean;
pub mod median;
pub mod no_touch_hold;

use crate::config::{Averaging, FilterConfig, PanelCalibration};
use jump_reject::{JumpReject, Verdict};
use mean::Mean;
use median::Median;
use no_touch_hold::TouchWindow;

/// Most samples one period may average; the paper uses 50 (and notes > 100 fit in 50 ms).
/// Samples beyond this are ignored, which keeps the median's buffer a fixed size.
pub const SAMPLES_MAX: usize = 128;

/// What the filters made of one period.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FilteredPosition {
    /// Filtered position [x, y] in m; `None` per axis when no sample of this period, nor any
    /// earlier one, was good.
    pub position: [Option<f32>; 2],
    /// Samples of this period that read no touch (0, NaN, ±inf or beyond full scale) on
    /// either axis.
    pub no_touch: u16,
    /// Samples of this period that read no touch, per axis [x, y]: an axis that reads nothing
    /// while the other reads the ball is what a broken panel wire looks like.
    pub no_touch_axis: [u16; 2],
    /// Samples of this period dropped as jumps on either axis.
    pub rejected: u16,
}

/// The closing average of the chain, fed one held value (ADC counts) per sample.
pub trait Averager {
    /// Adds one sample's count.
    fn push(&mut self, count: f32);
    /// The average of what was pushed, converted to metres by `metres` (monotone), `None` if
    /// nothing was pushed.
    fn finish(&mut self, metres: impl Fn(f32) -> f32) -> Option<f32>;
}

/// State of the sample filters across periods.
#[derive(Clone, Copy, Debug)]
pub struct PanelFilter {
    averaging: Averaging,
    calibration: PanelCalibration,
    touch: TouchWindow,
    /// Jump rejection per axis, on counts.
    axes: [JumpReject; 2],
    /// The median's samples per axis: scratch, overwritten every period.
    median_keys: [[u32; SAMPLES_MAX]; 2],
}

impl PanelFilter {
    /// The filter chain of `config` on readings converted by `calibration`, nothing seen yet.
    pub fn new(config: FilterConfig, calibration: PanelCalibration) -> Self {
        let axis = |a: usize| {
            let threshold =
                threshold_in_counts(config.jump_threshold_m, calibration.metres_per_count[a]);
            JumpReject::new(threshold, config.reacquire_after)
        };
        Self {
            averaging: config.averaging,
            calibration,
            touch: TouchWindow::new(calibration.full_scale_counts),
            axes: [axis(0), axis(1)],
            median_keys: [[0; SAMPLES_MAX]; 2],
        }
    }

    /// Filters one period of raw readings in ADC counts.
    pub fn filter_period(&mut self, raw: &[[f32; 2]]) -> FilteredPosition {
        let raw = &raw[..raw.len().min(SAMPLES_MAX)];
        let (axes, touch, cal) = (&mut self.axes, self.touch, &self.calibration);
        match self.averaging {
            Averaging::Mean => one_pass(axes, touch, cal, raw, [Mean::new(), Mean::new()]),
            Averaging::Median => {
                let [kx, ky] = &mut self.median_keys;
                one_pass(axes, touch, cal, raw, [Median::new(kx), Median::new(ky)])
            }
        }
    }
}

/// The jump threshold of one axis in counts: |c − l|·|s| ≤ t ⇔ |c − l| ≤ t / |s|.
fn threshold_in_counts(metres: f32, metres_per_count: f32) -> f32 {
    if metres_per_count == 0.0 {
        // Every reading is at 0 m, so within any threshold that is not negative.
        return if metres >= 0.0 {
            f32::INFINITY
        } else {
            f32::NAN
        };
    }
    metres / metres_per_count.abs()
}

/// The chain over one period (at most [`SAMPLES_MAX`] samples).
fn one_pass<A: Averager>(
    axes: &mut [JumpReject; 2],
    touch: TouchWindow,
    cal: &PanelCalibration,
    raw: &[[f32; 2]],
    mut average: [A; 2],
) -> FilteredPosition {
    let mut out = FilteredPosition::default();
    // Until both axes have held a value, each sample asks whether there is one to average.
    let mut rest = raw;
    while let [sample, tail @ ..] = rest {
        if axes[0].held().is_some() && axes[1].held().is_some() {
            break;
        }
        let mut touched = true;
        let mut jumped = false;
        for (axis, filter) in axes.iter_mut().enumerate() {
            if touch.contains(sample[axis]) {
                jumped |= filter.offer(sample[axis]) == Verdict::Rejected;
            } else {
                touched = false;
                out.no_touch_axis[axis] += 1;
            }
            // A bad sample counts as the last meaningful value (§4.1).
            if let Some(held) = filter.held() {
                average[axis].push(held);
            }
        }
        out.no_touch += u16::from(!touched);
        out.rejected += u16::from(jumped);
        rest = tail;
    }
    // The rest of the period (all of it after the first one): the same chain, with the
    // `held` tests known true.
    let mut average = steady(touch, rest, axes, average, &mut out);
    for (axis, average) in average.iter_mut().enumerate() {
        let metres = |count| cal.position(axis, count);
        // Before the first good sample ever, the last good value is all there is.
        out.position[axis] = average
            .finish(metres)
            .or_else(|| axes[axis].held().map(metres));
    }
    out
}

/// The chain over `samples` once both axes hold a value; adds its counts to `out`. Kept out
/// of line so that its few values stay in registers: the common sample (a touch on both
/// axes, no jump) needs the held values and the thresholds only. The rest of the filters'
/// state, the jump streaks, is touched by the rare samples alone, in memory.
#[inline(never)]
fn steady<A: Averager>(
    touch: TouchWindow,
    samples: &[[f32; 2]],
    axes: &mut [JumpReject; 2],
    [mut ax, mut ay]: [A; 2],
    out: &mut FilteredPosition,
) -> [A; 2] {
    let (mut x, mut y) = (axes[0].last(), axes[1].last());
    let (near_x, near_y) = (axes[0].near(), axes[1].near());
    // Dropouts on both axes: the common no-touch, one increment.
    let mut dropouts = 0u16;
    // Whether both axes accepted a sample since the last rare one, which ends their streaks
    // of rejections. Between rare samples every sample is common or a dropout, so that is
    // whether the samples since outnumber the dropouts since: counted in the rare path alone,
    // from the samples' addresses (the loop's own pointer, so no counter of its own) and the
    // dropouts at the last rare sample (`mark`), which keeps the common sample free of any
    // bookkeeping.
    const SAMPLE: usize = core::mem::size_of::<[f32; 2]>();
    let mut mark = (samples.as_ptr() as usize, 0u16);
    let accepted_since = |mark: (usize, u16), at: usize, dropouts: u16| {
        (at - mark.0) / SAMPLE > usize::from(dropouts - mark.1)
    };
    let mut it = samples.iter();
    while let Some(&[cx, cy]) = it.next() {
        let touched = [touch.contains(cx), touch.contains(cy)];
        match touched {
            // The common sample: a touch on both axes, and no jump.
            [true, true] if near_x.contains(x, cx) && near_y.contains(y, cy) => {
                (x, y) = (cx, cy);
            }
            // A dropout (the films do not touch): both axes hold.
            [false, false] => dropouts += 1,
            // The rare samples, out of line on the filters in memory: a jump on some axis,
            [true, true] => {
                // Where this sample is: the samples since the last rare one end before it.
                let at = it.as_slice().as_ptr() as usize - SAMPLE;
                write_back(axes, [x, y], accepted_since(mark, at, dropouts));
                mark = (at + SAMPLE, dropouts);
                out.rejected += u16::from(jump_sample([cx, cy], axes));
                (x, y) = (axes[0].last(), axes[1].last());
            }
            // or a touch on one axis only.
            [x_touched, _] => {
                let at = it.as_slice().as_ptr() as usize - SAMPLE;
                write_back(axes, [x, y], accepted_since(mark, at, dropouts));
                mark = (at + SAMPLE, dropouts);
                one_axis_sample([cx, cy], x_touched, axes, out);
                (x, y) = (axes[0].last(), axes[1].last());
            }
        }
        // A bad sample counts as the last meaningful value (§4.1).
        ax.push(x);
        ay.push(y);
    }
    let end = samples.as_ptr_range().end as usize;
    write_back(axes, [x, y], accepted_since(mark, end, dropouts));
    out.no_touch += dropouts;
    for n in &mut out.no_touch_axis {
        *n += dropouts;
    }
    [ax, ay]
}

/// Puts the loop's held values back into the filters, and ends their streaks of rejections
/// if both axes accepted a sample since.
#[inline(always)]
fn write_back(axes: &mut [JumpReject; 2], held: [f32; 2], both_accepted: bool) {
    for (filter, held) in axes.iter_mut().zip(held) {
        filter.set_last(held);
        if both_accepted {
            filter.end_streak();
        }
    }
}

/// A sample with a touch on both axes and a jump on some axis: rare, so out of the loop,
/// on the filters in memory. Returns whether either axis rejected it.
#[cold]
#[inline(never)]
fn jump_sample(sample: [f32; 2], axes: &mut [JumpReject; 2]) -> bool {
    let [x, y] = axes;
    let rejected_x = x.offer_after_first(sample[0]) == Verdict::Rejected;
    let rejected_y = y.offer_after_first(sample[1]) == Verdict::Rejected;
    rejected_x || rejected_y
}

/// A sample with a touch on one axis only (`x_touched`, or else y): rare, so out of the loop,
/// on the filters in memory.
#[cold]
#[inline(never)]
fn one_axis_sample(
    sample: [f32; 2],
    x_touched: bool,
    axes: &mut [JumpReject; 2],
    out: &mut FilteredPosition,
) {
    let (axis, other) = if x_touched { (0, 1) } else { (1, 0) };
    let rejected = axes[axis].offer_after_first(sample[axis]) == Verdict::Rejected;
    out.no_touch += 1;
    out.no_touch_axis[other] += 1;
    out.rejected += u16::from(rejected);
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    /// Which domain the sample-by-sample chain runs in.
    #[derive(Clone, Copy, PartialEq)]
    enum Domain {
        /// The definition of the one-pass filter: jump test and average in counts, the result
        /// converted to metres.
        Counts,
        /// The chain as first written: every sample converted to metres, then the jump test
        /// (threshold in metres) and the average.
        Metres,
    }

    /// The chain one sample at a time through `is_touch` and `offer`, then a sorted median
    /// or an iterator sum.
    fn reference(
        domain: Domain,
        cfg: FilterConfig,
        cal: PanelCalibration,
        axes: &mut [JumpReject; 2],
        raw: &[[f32; 2]],
    ) -> FilteredPosition {
        let raw = &raw[..raw.len().min(SAMPLES_MAX)];
        // What the filter holds and averages, and how that becomes metres.
        type Map = fn(&PanelCalibration, usize, f32) -> f32;
        let (same, position): (Map, Map) = (|_, _, v| v, PanelCalibration::position);
        let (value, metres) = match domain {
            Domain::Counts => (same, position),
            Domain::Metres => (position, same),
        };
        let mut out = FilteredPosition::default();
        let mut values = [Vec::new(), Vec::new()];
        for sample in raw {
            let (mut touched, mut jumped) = (true, false);
            for axis in 0..2 {
                if no_touch_hold::is_touch(sample[axis], cal.full_scale_counts) {
                    let v = value(&cal, axis, sample[axis]);
                    jumped |= axes[axis].offer(v) == Verdict::Rejected;
                } else {
                    touched = false;
                    out.no_touch_axis[axis] += 1;
                }
                if let Some(h) = axes[axis].held() {
                    values[axis].push(h);
                }
            }
            out.no_touch += u16::from(!touched);
            out.rejected += u16::from(jumped);
        }
        for axis in 0..2 {
            let m = |v: f32| metres(&cal, axis, v);
            let v = &mut values[axis];
            let avg = match cfg.averaging {
                Averaging::Mean => {
                    (!v.is_empty()).then(|| m(v.iter().sum::<f32>() / v.len() as f32))
                }
                Averaging::Median => {
                    v.sort_unstable_by(f32::total_cmp);
                    let mid = v.len() / 2;
                    match v.len() {
                        0 => None,
                        n if n % 2 == 1 => Some(m(v[mid])),
                        _ => Some(0.5 * (m(v[mid - 1]) + m(v[mid]))),
                    }
                }
            };
            out.position[axis] = avg.or(axes[axis].held().map(m));
        }
        out
    }

    fn counts(p: &FilteredPosition) -> (u16, [u16; 2], u16) {
        (p.no_touch, p.no_touch_axis, p.rejected)
    }

    fn bits(p: &FilteredPosition) -> [Option<u32>; 2] {
        p.position.map(|v| v.map(f32::to_bits))
    }

    /// Random periods of every length (some beyond SAMPLES_MAX, some with no touch at all),
    /// with NaN, ±0, ±inf, out-of-range and far readings among a ball moving in whole
    /// counts, as a 12-bit ADC reads it. `check` gets each period's samples and averaging.
    fn random_periods(mut check: impl FnMut(Averaging, u16, &[[f32; 2]], usize)) {
        let mut s = 0x9e37_79b9u32;
        let mut next = move || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            s >> 8
        };
        let specials = [
            0.0,
            -0.0,
            -3.0,
            f32::NAN,
            f32::INFINITY,
            4096.0,
            4095.0,
            1.0,
        ];
        for (averaging, reacquire_after) in [
            (Averaging::Mean, 25),
            (Averaging::Median, 25),
            (Averaging::Mean, 0),
            (Averaging::Median, 3),
            (Averaging::Mean, 2),
        ] {
            let mut ball = [2048.0f32, 2048.0];
            for period in 0..300 {
                let n = (next() % 140) as usize;
                let raw: Vec<[f32; 2]> = (0..n)
                    .map(|_| {
                        let mut sample = [0.0; 2];
                        for (a, c) in sample.iter_mut().enumerate() {
                            ball[a] = (ball[a] + (next() % 21) as f32 - 10.0).clamp(1.0, 4095.0);
                            *c = match next() % 12 {
                                _ if period < 3 => 0.0,
                                0 => specials[(next() % 8) as usize],
                                1 => (next() % 4095) as f32,
                                _ => ball[a],
                            };
                        }
                        sample
                    })
                    .collect();
                check(averaging, reacquire_after, &raw, period);
            }
        }
    }

    fn config(averaging: Averaging, reacquire_after: u16) -> FilterConfig {
        FilterConfig {
            averaging,
            reacquire_after,
            ..FilterConfig::paper()
        }
    }

    #[test]
    fn one_pass_equals_the_sample_by_sample_chain_bit_for_bit() {
        let cal = PanelCalibration::paper();
        let mut state = None;
        random_periods(|averaging, reacquire_after, raw, period| {
            let cfg = config(averaging, reacquire_after);
            if period == 0 {
                let fast = PanelFilter::new(cfg, cal);
                state = Some((fast, fast.axes));
            }
            let (fast, axes) = state.as_mut().unwrap();
            let a = fast.filter_period(raw);
            let b = reference(Domain::Counts, cfg, cal, axes, raw);
            assert_eq!(counts(&a), counts(&b), "{averaging:?}, period {period}");
            assert_eq!(bits(&a), bits(&b), "{averaging:?}, period {period}");
        });
    }

    /// The chain in counts against the chain in metres it replaced. Jump decisions can differ
    /// only for a reading within a few parts per million of the threshold, which whole counts
    /// never are with the paper's thresholds (254.4 and 331.7 counts): the counts are equal.
    /// The median is the same sample, so the same bits. The mean is rounded differently: to
    /// first order, summing n counts of at most F and converting costs
    /// (n + 2)·u·(F + |c₀|)·|s| (u = 2⁻²⁴), and so does converting n samples and summing
    /// metres; the two differ by at most the sum, with slack for the second-order terms.
    /// For the paper's 50 samples that is 3 µm, a twenty-fifth of a count.
    #[test]
    fn counts_match_the_chain_in_metres() {
        let cal = PanelCalibration::paper();
        let u = f32::EPSILON / 2.0;
        let mut state = None;
        let mut worst = [0.0f32; 2];
        random_periods(|averaging, reacquire_after, raw, period| {
            let cfg = config(averaging, reacquire_after);
            if period == 0 {
                let in_metres = JumpReject::new(cfg.jump_threshold_m, cfg.reacquire_after);
                state = Some((PanelFilter::new(cfg, cal), [in_metres; 2]));
            }
            let (fast, axes) = state.as_mut().unwrap();
            let a = fast.filter_period(raw);
            let b = reference(Domain::Metres, cfg, cal, axes, raw);
            assert_eq!(counts(&a), counts(&b), "{averaging:?}, period {period}");
            let n = raw.len().min(SAMPLES_MAX) as f32;
            for (axis, worst) in worst.iter_mut().enumerate() {
                let (pa, pb) = (a.position[axis], b.position[axis]);
                assert_eq!(pa.is_some(), pb.is_some());
                let (Some(pa), Some(pb)) = (pa, pb) else {
                    continue;
                };
                if averaging == Averaging::Median {
                    assert_eq!(pa.to_bits(), pb.to_bits(), "period {period}");
                    continue;
                }
                let scale = (cal.full_scale_counts + cal.count_at_centre[axis].abs())
                    * cal.metres_per_count[axis].abs();
                let bound = (2.0 * n + 6.0) * u * scale;
                let diff = (pa - pb).abs();
                assert!(
                    diff <= bound,
                    "{pa} vs {pb}: {diff} > {bound}, period {period}"
                );
                *worst = worst.max(diff / bound);
            }
        });
        // Whole counts sum exactly, so the difference is far inside the bound.
        assert!(worst[0] < 0.5 && worst[1] < 0.5, "{worst:?}");
    }

    /// Filters a first period that holds the ball at the centre, so that `period` runs in the
    /// steady loop; returns the filter's counts of it and the x value it holds after it.
    fn steady_period(reacquire_after: u16, period: &[[f32; 2]]) -> (FilteredPosition, f32) {
        let cal = PanelCalibration::paper();
        let mut f = PanelFilter::new(config(Averaging::Median, reacquire_after), cal);
        f.filter_period(&[CENTRE; 5]);
        let out = f.filter_period(period);
        (out, f.filter_period(&[DROPOUT]).position[0].unwrap())
    }

    const CENTRE: [f32; 2] = [2048.0; 2];
    const FAR: [f32; 2] = [3500.0, 2048.0];
    const DROPOUT: [f32; 2] = [0.0; 2];

    #[test]
    fn a_common_sample_between_jumps_ends_their_streak() {
        // Three far readings in a row are re-acquired; a good one between breaks the row.
        let (out, held) = steady_period(3, &[FAR, FAR, CENTRE, FAR]);
        assert_eq!((out.rejected, held), (3, 0.0));
        let (out, held) = steady_period(3, &[FAR, FAR, FAR, FAR]);
        assert_eq!(out.rejected, 2);
        assert!(held > 0.1, "{held}");
    }

    #[test]
    fn a_dropout_between_jumps_does_not_end_their_streak() {
        // Re-acquired at the third far reading: the dropout is no reading at all.
        let (out, held) = steady_period(3, &[FAR, FAR, DROPOUT, FAR]);
        assert_eq!((out.rejected, out.no_touch), (2, 1));
        assert!(held > 0.1, "{held}");
        // A far reading while the other axis reads nothing continues the row as well.
        let (out, held) = steady_period(3, &[FAR, FAR, [3500.0, 0.0], [2048.0, 0.0]]);
        assert_eq!((out.rejected, out.no_touch), (3, 2));
        assert!(held > 0.1, "{held}");
    }

    #[test]
    fn the_streak_carries_over_into_the_next_period() {
        let cal = PanelCalibration::paper();
        let mut f = PanelFilter::new(config(Averaging::Mean, 3), cal);
        f.filter_period(&[CENTRE; 5]);
        assert_eq!(f.filter_period(&[CENTRE, FAR, FAR]).rejected, 2);
        assert_eq!(f.filter_period(&[FAR, FAR]).rejected, 0);
    }

    #[test]
    fn the_threshold_in_counts() {
        assert_eq!(threshold_in_counts(0.02, 0.02 / 250.0), 250.0);
        assert_eq!(threshold_in_counts(0.02, -0.02 / 250.0), 250.0);
        // A zero scale puts every reading at 0 m: within any threshold but a negative one.
        assert_eq!(threshold_in_counts(0.02, 0.0), f32::INFINITY);
        assert!(threshold_in_counts(-0.02, 0.0).is_nan());
        assert!(threshold_in_counts(f32::NAN, 1.0).is_nan());
    }
}
