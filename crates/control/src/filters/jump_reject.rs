//! The false-reading filter of §4.1: a reading farther than a threshold from the last accepted
//! one is ignored. If the readings stay far away for many samples in a row, the ball really is
//! there (it moved during a long dropout) and the filter re-acquires it, so it cannot lock onto
//! a stale position forever.
//!
//! The filter is unit-agnostic: the panel filter runs it on ADC counts, with the threshold
//! converted from metres once per axis (`super::threshold_in_counts`).

/// Outcome of offering one reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The reading is kept.
    Accepted,
    /// The reading is dropped as a false one.
    Rejected,
}

/// Jump rejection on one axis, holding the last accepted value.
#[derive(Clone, Copy, Debug)]
pub struct JumpReject {
    /// Largest accepted distance from the last accepted value, in the readings' unit.
    threshold: f32,
    reacquire_after: u16,
    /// The last accepted value, meaningful once `seen`.
    last: f32,
    seen: bool,
    consecutive: u16,
}

impl JumpReject {
    /// Drops samples farther than `threshold` from the last accepted one; accepts the
    /// reading after `reacquire_after` drops in a row (0: never).
    pub fn new(threshold: f32, reacquire_after: u16) -> Self {
        Self {
            threshold,
            reacquire_after,
            last: 0.0,
            seen: false,
            consecutive: 0,
        }
    }

    /// The last accepted value, if any reading was ever accepted.
    #[inline(always)]
    pub fn held(&self) -> Option<f32> {
        self.seen.then_some(self.last)
    }

    /// Offers one reading (already known to be a touch).
    #[inline(always)]
    pub fn offer(&mut self, value: f32) -> Verdict {
        if self.seen {
            self.offer_after_first(value)
        } else {
            self.seen = true;
            self.accept(value)
        }
    }

    /// [`Self::offer`] once some reading was accepted (`held()` is `Some`), which is every
    /// sample after the first period that saw the ball; the filter's loop hoists the test.
    #[inline(always)]
    pub fn offer_after_first(&mut self, value: f32) -> Verdict {
        // A broken config (NaN threshold) cannot let spikes in: see `is_near`.
        if self.is_near(value) {
            return self.accept(value);
        }
        let (consecutive, reacquire) = count_jump(self.consecutive, self.reacquire_after);
        self.consecutive = consecutive;
        if reacquire {
            self.accept(value)
        } else {
            Verdict::Rejected
        }
    }

    /// Within the jump threshold of the last accepted value. A NaN threshold fails the test
    /// for every reading.
    #[inline(always)]
    pub fn is_near(&self, value: f32) -> bool {
        self.near().contains(self.last, value)
    }

    /// The value held from now on.
    #[inline(always)]
    pub fn last(&self) -> f32 {
        self.last
    }

    /// The jump test against a held value kept elsewhere (see [`Near`]).
    #[inline(always)]
    pub fn near(&self) -> Near {
        Near {
            threshold: self.threshold,
        }
    }

    /// Sets the held value (once some reading was accepted) without touching the streak of
    /// rejections: what a loop that accepted readings through [`Near`] writes back.
    #[inline(always)]
    pub fn set_last(&mut self, value: f32) {
        self.last = value;
    }

    /// Ends the streak of rejections, as an accepted reading does.
    #[inline(always)]
    pub fn end_streak(&mut self) {
        self.consecutive = 0;
    }

    /// Takes `value` as the held one (what `offer` does with a reading it accepts).
    #[inline(always)]
    pub fn accept(&mut self, value: f32) -> Verdict {
        self.consecutive = 0;
        self.last = value;
        Verdict::Accepted
    }
}

/// The jump test on its own, for a loop that keeps the held value in a register.
#[derive(Clone, Copy, Debug)]
pub struct Near {
    threshold: f32,
}

impl Near {
    /// `value` is within the threshold of `held` ([`JumpReject::is_near`]).
    #[inline(always)]
    pub fn contains(&self, held: f32, value: f32) -> bool {
        (value - held).abs() <= self.threshold
    }
}

/// One more reading too far from the last accepted one: the new count of them in a row, and
/// whether that many means the ball really is there. Rare (false readings): the panel
/// filter's sample loop reaches it only through its out-of-line path for rare samples.
#[inline(always)]
fn count_jump(consecutive: u16, reacquire_after: u16) -> (u16, bool) {
    let consecutive = consecutive.saturating_add(1);
    (
        consecutive,
        reacquire_after != 0 && consecutive >= reacquire_after,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spike_is_rejected_and_value_held() {
        let mut f = JumpReject::new(0.02, 5);
        assert_eq!(f.offer(0.010), Verdict::Accepted);
        assert_eq!(f.offer(0.011), Verdict::Accepted);
        assert_eq!(f.offer(0.150), Verdict::Rejected);
        assert_eq!(f.held(), Some(0.011));
        assert_eq!(f.offer(0.012), Verdict::Accepted);
    }

    #[test]
    fn persistent_jump_is_reacquired() {
        let mut f = JumpReject::new(0.02, 3);
        f.offer(0.0);
        assert_eq!(f.offer(0.1), Verdict::Rejected);
        assert_eq!(f.offer(0.1), Verdict::Rejected);
        assert_eq!(f.offer(0.1), Verdict::Accepted);
        assert_eq!(f.held(), Some(0.1));
    }

    #[test]
    fn zero_reacquire_never_reacquires() {
        let mut f = JumpReject::new(0.02, 0);
        f.offer(0.0);
        for _ in 0..1000 {
            assert_eq!(f.offer(0.1), Verdict::Rejected);
        }
    }
}
