//! What the loop does when the panel stops seeing the ball, or one of its axes stops reading.
//! The paper's filters (§4.1) hold the last meaningful value through short dropouts; held for
//! long, that value is a stale position the controller keeps acting on. Two rules bound that:
//!
//! - **Ball lost.** A ball not seen on either axis for more than
//!   [`Supervision::level_after_unseen_periods`] periods (lifted off, or the panel silent)
//!   restarts the loop's state — filters, Kalman filter, PID integral — so the tick levels the
//!   plate (within the Δu limits, as before the ball was first seen) instead of holding the
//!   last tilt. The ball is re-acquired afresh at its first complete reading.
//! - **Dead axis.** An axis with no touch in a whole period while the other axis read the ball,
//!   for [`Supervision::dead_axis_after_periods`] periods in a row (a broken panel wire reads
//!   0), is flagged. While flagged, that axis' held value is not fed to the Kalman filter (it
//!   predicts only) and that axis' servo is levelled; the other axis is controlled as before
//!   (the model's axes are decoupled, eq. 19). The flag clears at the first period in which
//!   the axis reads a touch again.
//!
//! Both are counted in control periods, so the rules cost a few integer operations per tick.
//! A limit of 0 turns its rule off.

use crate::config::Supervision;
use crate::filters::FilteredPosition;

/// What the supervision rules decided this period.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoopFlags {
    /// The ball was unseen for longer than the stated time: the loop restarted and levels the
    /// plate until it sees the ball again.
    pub ball_lost: bool,
    /// Per axis [x, y]: the axis read no touch for the stated time while the other read the
    /// ball; it is levelled and its held value ignored.
    pub dead_axis: [bool; 2],
}

impl LoopFlags {
    /// The flags as bits: 0 ball lost, 1 dead x, 2 dead y (for the wire and telemetry).
    pub fn bits(&self) -> u8 {
        u8::from(self.ball_lost)
            | u8::from(self.dead_axis[0]) << 1
            | u8::from(self.dead_axis[1]) << 2
    }

    /// Reads [`LoopFlags::bits`]; other bits are ignored.
    pub fn from_bits(b: u8) -> LoopFlags {
        LoopFlags {
            ball_lost: b & 1 != 0,
            dead_axis: [b & 2 != 0, b & 4 != 0],
        }
    }
}

/// The counters behind the rules.
#[derive(Clone, Copy, Debug, Default)]
pub struct Supervisor {
    /// Periods in a row without a touch on either axis.
    unseen: u16,
    /// Per axis, periods in a row without a touch on it while the other axis had one.
    silent: [u16; 2],
}

impl Supervisor {
    /// Counts one period, given how many samples it had and what the filters made of them.
    pub fn observe(
        &mut self,
        rules: &Supervision,
        samples: usize,
        filtered: &FilteredPosition,
    ) -> LoopFlags {
        let n = samples.min(u16::MAX as usize) as u16;
        let read = filtered.no_touch_axis.map(|missing| missing < n);
        self.unseen = if read[0] || read[1] {
            0
        } else {
            self.unseen.saturating_add(1)
        };
        for axis in 0..2 {
            self.silent[axis] = if !read[axis] && read[1 - axis] {
                self.silent[axis].saturating_add(1)
            } else if read[axis] {
                0
            } else {
                // A period with nothing on either axis is a dropout, not evidence either way.
                self.silent[axis]
            };
        }
        let over = |count: u16, limit: u16| limit > 0 && count >= limit;
        LoopFlags {
            ball_lost: rules.level_after_unseen_periods > 0
                && self.unseen > rules.level_after_unseen_periods,
            dead_axis: [
                over(self.silent[0], rules.dead_axis_after_periods),
                over(self.silent[1], rules.dead_axis_after_periods),
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn period(missing: [u16; 2]) -> FilteredPosition {
        FilteredPosition {
            no_touch_axis: missing,
            no_touch: missing[0].max(missing[1]),
            ..FilteredPosition::default()
        }
    }

    const RULES: Supervision = Supervision {
        level_after_unseen_periods: 3,
        dead_axis_after_periods: 2,
    };

    #[test]
    fn the_ball_is_lost_after_the_stated_periods_and_found_at_once() {
        let mut s = Supervisor::default();
        let lost: std::vec::Vec<bool> = (0..5)
            .map(|_| s.observe(&RULES, 50, &period([50, 50])).ball_lost)
            .collect();
        assert_eq!(lost, [false, false, false, true, true]);
        assert!(!s.observe(&RULES, 50, &period([49, 50])).ball_lost);
        // An empty period sees nothing either.
        for _ in 0..3 {
            assert!(!s.observe(&RULES, 0, &period([0, 0])).ball_lost);
        }
        assert!(s.observe(&RULES, 0, &period([0, 0])).ball_lost);
    }

    #[test]
    fn a_silent_axis_is_flagged_only_while_the_other_reads() {
        let mut s = Supervisor::default();
        assert_eq!(
            s.observe(&RULES, 50, &period([0, 50])).dead_axis,
            [false; 2]
        );
        assert_eq!(
            s.observe(&RULES, 50, &period([0, 50])).dead_axis,
            [false, true]
        );
        // A full dropout keeps the count, a touch on the axis clears it.
        assert_eq!(
            s.observe(&RULES, 50, &period([50, 50])).dead_axis,
            [false, true]
        );
        assert_eq!(
            s.observe(&RULES, 50, &period([3, 49])).dead_axis,
            [false; 2]
        );
        assert_eq!(
            s.observe(&RULES, 50, &period([50, 0])).dead_axis,
            [false; 2]
        );
        assert_eq!(
            s.observe(&RULES, 50, &period([50, 0])).dead_axis,
            [true, false]
        );
    }

    #[test]
    fn a_zero_limit_turns_a_rule_off() {
        let off = Supervision {
            level_after_unseen_periods: 0,
            dead_axis_after_periods: 0,
        };
        let mut s = Supervisor::default();
        for _ in 0..100 {
            let f = s.observe(&off, 50, &period([50, 0]));
            assert_eq!(f, LoopFlags::default());
        }
        for _ in 0..100 {
            assert!(!s.observe(&off, 50, &period([50, 50])).ball_lost);
        }
    }

    #[test]
    fn flags_survive_their_bits() {
        for b in 0..8u8 {
            assert_eq!(LoopFlags::from_bits(b).bits(), b);
        }
    }
}
