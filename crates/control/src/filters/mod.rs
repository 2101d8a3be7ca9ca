//! The panel sample filters of §4.1, chained over one control period:
//! no-touch hold → jump rejection → mean (eq. 37) or median of the n samples.
//! Each axis is filtered on its own: the panel reads x and y in separate pin
//! configurations (Table 1), so one can fail while the other does not.
//!
//! The chain runs in one pass over the samples, with everything that does not change within a
//! period (calibration, the touch window, the jump threshold) read once before the loop, and
//! the average accumulated as the samples arrive. On the Cortex-M4F the sample loop is the
//! bulk of a tick (50 sample pairs against one Kalman step and one control law).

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
/// Samples beyond this are ignored, which keeps the median's buffer on the stack.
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

/// The closing average of the chain, fed one held value per sample.
pub trait Averager {
    fn new() -> Self;
    fn push(&mut self, value: f32);
    /// The average of what was pushed, `None` if nothing was.
    fn finish(&mut self) -> Option<f32>;
}

/// State of the sample filters across periods.
#[derive(Clone, Copy, Debug)]
pub struct PanelFilter {
    config: FilterConfig,
    calibration: PanelCalibration,
    axes: [JumpReject; 2],
}

impl PanelFilter {
    pub fn new(config: FilterConfig, calibration: PanelCalibration) -> Self {
        let jr = JumpReject::new(config.jump_threshold_m, config.reacquire_after);
        Self {
            config,
            calibration,
            axes: [jr, jr],
        }
    }

    /// Filters one period of raw readings in ADC counts.
    pub fn filter_period(&mut self, raw: &[[f32; 2]]) -> FilteredPosition {
        match self.config.averaging {
            Averaging::Mean => self.one_pass::<Mean>(raw),
            Averaging::Median => self.one_pass::<Median>(raw),
        }
    }

    fn one_pass<A: Averager>(&mut self, raw: &[[f32; 2]]) -> FilteredPosition {
        let raw = &raw[..raw.len().min(SAMPLES_MAX)];
        let period = Period {
            touch: TouchWindow::new(self.calibration.full_scale_counts),
            centre: self.calibration.count_at_centre,
            scale: self.calibration.metres_per_count,
        };
        // Local copies, so the filter state lives in registers through the loop.
        let [mut x, mut y] = self.axes;
        let mut average = [A::new(), A::new()];
        let (mut no_touch, mut rejected) = (0u16, 0u16);
        let mut no_touch_axis = [0u16; 2];
        // Until both axes have held a value, each sample asks whether there is one to average.
        let mut rest = raw;
        while let [sample, tail @ ..] = rest {
            if x.held().is_some() && y.held().is_some() {
                break;
            }
            let mut touched = true;
            let mut jumped = false;
            for (axis, filter) in [&mut x, &mut y].into_iter().enumerate() {
                match period.metres(axis, sample[axis]) {
                    Some(m) => jumped |= filter.offer(m) == Verdict::Rejected,
                    None => {
                        touched = false;
                        no_touch_axis[axis] += 1;
                    }
                }
                // A bad sample counts as the last meaningful value (§4.1).
                if let Some(held) = filter.held() {
                    average[axis].push(held);
                }
            }
            no_touch += u16::from(!touched);
            rejected += u16::from(jumped);
            rest = tail;
        }
        // The rest of the period (all of it after the first one): the same chain, with the
        // `held` tests known true.
        let counts = steady(&period, rest, [&mut x, &mut y], &mut average);
        no_touch += counts.no_touch;
        rejected += counts.rejected;
        for (total, n) in no_touch_axis.iter_mut().zip(counts.no_touch_axis) {
            *total += n;
        }
        self.axes = [x, y];
        let mut out = FilteredPosition {
            no_touch,
            no_touch_axis,
            rejected,
            ..FilteredPosition::default()
        };
        for (axis, average) in average.iter_mut().enumerate() {
            // Before the first good sample ever, the last good value is all there is.
            out.position[axis] = average.finish().or(self.axes[axis].held());
        }
        out
    }
}

/// What [`steady`] counted.
struct SteadyCounts {
    no_touch: u16,
    no_touch_axis: [u16; 2],
    rejected: u16,
}

/// The chain over `samples` once both axes hold a value: the period's no-touch and rejected
/// counts. Kept out of line so that its few values stay in registers.
#[inline(never)]
fn steady<A: Averager>(
    period: &Period,
    samples: &[[f32; 2]],
    [x, y]: [&mut JumpReject; 2],
    [ax, ay]: &mut [A; 2],
) -> SteadyCounts {
    let mut axes = [*x, *y];
    // Dropouts on both axes, counted apart from the rare one-axis cases so that the common
    // dropout costs one increment.
    let mut dropouts = 0u16;
    let (mut one_axis_no_touch, mut rejected) = (0u16, 0u16);
    let mut rare_no_touch = [0u16; 2];
    for &sample in samples {
        let touched = [
            period.touch.contains(sample[0]),
            period.touch.contains(sample[1]),
        ];
        match touched {
            // The common sample: a touch on both axes, and no jump.
            [true, true]
                if axes[0].is_near(period.metres_of_touch(0, sample[0]))
                    && axes[1].is_near(period.metres_of_touch(1, sample[1])) =>
            {
                axes[0].accept(period.metres_of_touch(0, sample[0]));
                axes[1].accept(period.metres_of_touch(1, sample[1]));
            }
            // A dropout (the films do not touch): both axes hold.
            [false, false] => dropouts += 1,
            _ => {
                let (next, touched, jumped) = rare_sample(period, sample, axes);
                axes = next;
                one_axis_no_touch += u16::from(!(touched[0] && touched[1]));
                rare_no_touch[0] += u16::from(!touched[0]);
                rare_no_touch[1] += u16::from(!touched[1]);
                rejected += u16::from(jumped);
            }
        }
        // A bad sample counts as the last meaningful value (§4.1).
        ax.push(axes[0].last());
        ay.push(axes[1].last());
    }
    [*x, *y] = axes;
    SteadyCounts {
        no_touch: dropouts + one_axis_no_touch,
        no_touch_axis: rare_no_touch.map(|n| n + dropouts),
        rejected,
    }
}

/// A sample with a no-touch or a jump on some axis: rare, so out of the loop, and on values
/// so that the loop's state need not live in memory. Returns the filters, touch per axis,
/// jump on either.
#[cold]
#[inline(never)]
fn rare_sample(
    period: &Period,
    sample: [f32; 2],
    mut axes: [JumpReject; 2],
) -> ([JumpReject; 2], [bool; 2], bool) {
    let (mut touched, mut jumped) = ([true; 2], false);
    for (axis, filter) in axes.iter_mut().enumerate() {
        match period.metres(axis, sample[axis]) {
            Some(m) => jumped |= filter.offer_after_first(m) == Verdict::Rejected,
            None => touched[axis] = false,
        }
    }
    (axes, touched, jumped)
}

/// What stays fixed over one period: the touch window and the calibration.
struct Period {
    touch: TouchWindow,
    centre: [f32; 2],
    scale: [f32; 2],
}

impl Period {
    /// The reading in metres from the panel centre, `None` for no touch.
    #[inline(always)]
    fn metres(&self, axis: usize, count: f32) -> Option<f32> {
        self.touch
            .contains(count)
            .then(|| self.metres_of_touch(axis, count))
    }

    /// The metres of a reading known to be a touch.
    #[inline(always)]
    fn metres_of_touch(&self, axis: usize, count: f32) -> f32 {
        (count - self.centre[axis]) * self.scale[axis]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    /// The chain as first written (one sample at a time through `is_touch`, the calibration
    /// and `offer`, then a sorted median or an iterator sum): the one-pass filter must give
    /// the same bits.
    fn reference(
        cfg: FilterConfig,
        cal: PanelCalibration,
        axes: &mut [JumpReject; 2],
        raw: &[[f32; 2]],
    ) -> FilteredPosition {
        let raw = &raw[..raw.len().min(SAMPLES_MAX)];
        let mut out = FilteredPosition::default();
        let mut values = [Vec::new(), Vec::new()];
        for sample in raw {
            let (mut touched, mut jumped) = (true, false);
            for axis in 0..2 {
                if no_touch_hold::is_touch(sample[axis], cal.full_scale_counts) {
                    let m = cal.position(axis, sample[axis]);
                    jumped |= axes[axis].offer(m) == Verdict::Rejected;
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
            let v = &mut values[axis];
            let avg = match cfg.averaging {
                Averaging::Mean => (!v.is_empty()).then(|| v.iter().sum::<f32>() / v.len() as f32),
                Averaging::Median => {
                    v.sort_unstable_by(f32::total_cmp);
                    let mid = v.len() / 2;
                    match v.len() {
                        0 => None,
                        n if n % 2 == 1 => Some(v[mid]),
                        _ => Some(0.5 * (v[mid - 1] + v[mid])),
                    }
                }
            };
            out.position[axis] = avg.or(axes[axis].held());
        }
        out
    }

    fn bits(p: &FilteredPosition) -> ([Option<u32>; 2], u16, [u16; 2], u16) {
        (
            p.position.map(|v| v.map(f32::to_bits)),
            p.no_touch,
            p.no_touch_axis,
            p.rejected,
        )
    }

    #[test]
    fn one_pass_equals_the_sample_by_sample_chain_bit_for_bit() {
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
        let cal = PanelCalibration::paper();
        for (averaging, reacquire_after) in [
            (Averaging::Mean, 25),
            (Averaging::Median, 25),
            (Averaging::Mean, 0),
            (Averaging::Median, 3),
        ] {
            let cfg = FilterConfig {
                averaging,
                reacquire_after,
                ..FilterConfig::paper()
            };
            let mut fast = PanelFilter::new(cfg, cal);
            let mut axes = fast.axes;
            let mut ball = [2048.0f32, 2048.0];
            for period in 0..300 {
                // Periods of every length, some beyond SAMPLES_MAX, some with no touch at all.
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
                let a = fast.filter_period(&raw);
                let b = reference(cfg, cal, &mut axes, &raw);
                assert_eq!(bits(&a), bits(&b), "{averaging:?}, period {period}");
            }
        }
    }
}
