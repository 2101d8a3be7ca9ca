//! How a run came through its faults, from its trace: the peak error after the first fault
//! starts, the time from the last fault's end until the ball is back near its set-point for
//! good, whether the ball stayed on the plate, and when the controller first flagged a dead
//! axis or a lost ball.

use crate::faults::spec::Fault;
use crate::trace::TraceRow;

/// Errors up to this size count as "back" (mm), or twice the error of the 2 s before the
/// first fault, if larger: a controller that hunts or stalls (§5) is back when it is as far off
/// as it was. Chosen: above the filtered panel noise, below the 10-30 mm set-point steps.
pub const RECOVERY_BAND_MM: f64 = 5.0;
/// The time before the first fault whose error sets the band.
const BASELINE_S: f64 = 2.0;

/// The measured outcome.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultOutcome {
    /// Largest distance of the ball from its set-point from the first fault's start on, mm.
    pub peak_error_mm: f64,
    /// The band the recovery is judged in, mm.
    pub band_mm: f64,
    /// Time from the last fault's end until the ball enters the band and stays in it to the
    /// end of the run, s; `None` when it is not back at the end (or left the plate).
    pub recovery_s: Option<f64>,
    /// The ball stayed on the plate to the end of the run.
    pub ball_kept: bool,
    /// Time from the first fault's start until the tick first flagged a dead axis, s.
    pub dead_axis_flagged_s: Option<f64>,
    /// Time from the first fault's start until the tick first reported the ball lost, s.
    pub ball_lost_flagged_s: Option<f64>,
}

/// The span of `faults`, from the first one's start to the last one's end (an instant fault
/// ends where it starts), s; `None` without faults.
pub fn fault_span(faults: &[Fault]) -> Option<(f64, f64)> {
    let start = faults.iter().map(|f| f.t_s).reduce(f64::min)?;
    let end = faults
        .iter()
        .map(|f| f.t_s + f.duration_s)
        .reduce(f64::max)?;
    Some((start, end))
}

/// The outcome of a run whose faults span [`first_start`, `last_end`] seconds; `completed`:
/// the run reached its end with the ball on the plate.
pub fn fault_outcome(
    trace: &[TraceRow],
    first_start: f64,
    last_end: f64,
    completed: bool,
) -> FaultOutcome {
    let error_mm =
        |r: &TraceRow| (r.true_pos[0] - r.setpoint[0]).hypot(r.true_pos[1] - r.setpoint[1]) * 1e3;
    let baseline = trace
        .iter()
        .filter(|r| r.t >= first_start - BASELINE_S && r.t < first_start)
        .map(error_mm)
        .fold(0.0, f64::max);
    let band_mm = RECOVERY_BAND_MM.max(2.0 * baseline);
    let after: Vec<&TraceRow> = trace.iter().filter(|r| r.t >= first_start).collect();
    let peak_error_mm = after.iter().map(|r| error_mm(r)).fold(0.0, f64::max);
    // The last row outside the band; back from the row after it.
    let recovery_s = if completed {
        let last_out = after
            .iter()
            .rposition(|r| r.t < last_end || error_mm(r) > band_mm);
        match last_out {
            Some(i) if i + 1 < after.len() => Some((after[i + 1].t - last_end).max(0.0)),
            Some(_) => None,
            None => Some(0.0),
        }
    } else {
        None
    };
    let first =
        |flag: fn(&TraceRow) -> bool| after.iter().find(|r| flag(r)).map(|r| r.t - first_start);
    FaultOutcome {
        peak_error_mm,
        band_mm,
        recovery_s,
        ball_kept: completed,
        dead_axis_flagged_s: first(|r| r.flags.dead_axis[0] || r.flags.dead_axis[1]),
        ball_lost_flagged_s: first(|r| r.flags.ball_lost),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f64, err_mm: f64) -> TraceRow {
        TraceRow {
            t,
            true_pos: [err_mm * 1e-3, 0.0],
            ..TraceRow::default()
        }
    }

    #[test]
    fn recovery_counts_from_the_fault_end_to_the_last_exit_from_the_band() {
        // Quiet (1 mm), a fault at 2-3 s throws the ball 20 mm off, it is back at 4.5 s,
        // out once more at 5 s, back at 5.5 s for good.
        let trace: Vec<TraceRow> = (0..100)
            .map(|k| {
                let t = k as f64 * 0.1;
                let e = match t {
                    t if t < 2.0 => 1.0,
                    t if t < 4.45 => 20.0,
                    t if (4.95..5.45).contains(&t) => 6.0,
                    _ => 2.0,
                };
                row(t, e)
            })
            .collect();
        let o = fault_outcome(&trace, 2.0, 3.0, true);
        assert_eq!(o.peak_error_mm, 20.0);
        assert_eq!(o.band_mm, 5.0);
        assert!((o.recovery_s.unwrap() - 2.5).abs() < 1e-9, "{o:?}");
        let lost = fault_outcome(&trace, 2.0, 3.0, false);
        assert_eq!((lost.recovery_s, lost.ball_kept), (None, false));
    }

    #[test]
    fn a_hunting_controller_is_back_when_as_far_off_as_before() {
        let trace: Vec<TraceRow> = (0..100).map(|k| row(k as f64 * 0.1, 4.0)).collect();
        let o = fault_outcome(&trace, 5.0, 6.0, true);
        assert_eq!(o.band_mm, 8.0);
        assert_eq!(o.recovery_s, Some(0.0));
    }
}
