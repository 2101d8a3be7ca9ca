//! Performance measures of one run, defined so they compare with Tables 3 and 4.
//!
//! - **ISE** (Table 3): Σ_k e_k² over the control samples (20 Hz), e = set-point − measured
//!   position in **centimetres**, per axis. "Measured" is the filtered panel position the
//!   controller saw (what the lab's board could record); when a period had no good sample it
//!   is the held value. The paper does not print its units; squared centimetres per 50 ms
//!   sample give its magnitudes for steps of a few centimetres.
//! - **Settling time** (Table 4), per set-point change and axis — a change of more than the
//!   band; smaller ones are a trajectory's updates, not steps — time from the change until
//!   the true position enters the band |e| ≤ `band` and stays there up to the next change (or
//!   the end of the run). `None` ("impossible to determine") if it never stays. An axis's
//!   average and maximum are `None` when any of its changes never settles, as the paper marks
//!   whole rows. The band is a scene setting (default 3 mm: below the "few millimetres" by
//!   which MPC2's ball stalls, above the filtered panel noise).
//! - **Overshoot**, per change and axis: the largest excursion of the true position past the
//!   new set-point, in % of the step; the maximum over the changes is reported.
//! - **Stalls**: intervals of at least `stall_min_s` (1 s) during which the ball is at rest
//!   (true speed below `rest_speed`, 2 mm/s) outside the band while a set-point is held.
//! - **Dropouts / rejected**: panel samples that read no touch, and samples the jump filter
//!   dropped, summed over the run.
//! - **Control effort**: Σ |Δu| per axis in degrees (total variation of the servo-arm command).
//! - **Envelope ratio**, per axis: for each step, the largest |e| of the true position in the
//!   last third of its hold over the largest |e| in the middle third (steps whose middle third
//!   stays inside the band are left out: nothing oscillates there); the median over the
//!   steps. Below 1 an oscillation fades within a hold, above 1 it grows (the paper's PI:
//!   "slowly fading huge oscillations"). None when no step has an oscillation to measure.
//! - **Completed**: the run reached its planned end (the ball stayed on the plate).
//! - **RMS Δu**, per axis: the root mean square of the per-period change of the commanded
//!   arm angle, degrees, over the run (how rapidly the manipulated variables change, §5), and
//!   **settled** over the periods in which the true ball is inside the band on that axis
//!   (the arms' shaking at the set-point: Fig. 5's "no oscillations", §5). `None` when the
//!   ball never is.
//! - **Settled RMS speed**, per axis: the true ball's RMS speed over the same periods, mm/s
//!   (a ball that oscillates about the set-point moves; one that has settled creeps).
//! - **Roughness**, per axis: the RMS of the second difference of the filtered and of the
//!   Kalman position, mm (§4.1: "the estimated position signal is slightly smoother than the
//!   measured signal"); over the periods where three readings in a row exist.
//! - **Resting reading error**, per axis: the RMS of filtered − true position over the
//!   periods the ball is at rest (true speed below `rest_speed`), mm (§4.1: at rest the
//!   panel's errors "occur very rarely"). `None` when the ball never rests.
//! - **Reading errors**: the share of periods whose filtered position is further than
//!   [`READING_ERROR_M`] on either axis from the true ball's mean position over the samples
//!   it averaged (the true position at the tick, less the speed times half the samples'
//!   span: the mean of a ball moving steadily), §4.1's "measurement errors".

use crate::trace::TraceRow;
use serde::Serialize;

/// Tunables of the metric definitions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetricSettings {
    /// Half-width of the settling band around the set-point, m.
    pub band_m: f64,
    /// Shortest rest off the set-point that counts as a stall, s.
    pub stall_min_s: f64,
    /// Speed below which the ball is at rest, m/s.
    pub rest_speed_mps: f64,
    /// Time from the first to the last panel sample a period's filtered position averages,
    /// s ((n − 1) × the physics step).
    pub sample_span_s: f64,
}

/// A filtered position further than this from the true mean position of its samples is a
/// measurement error (0.5 mm): one false reading that slips under the 20 mm jump threshold
/// moves the mean of the paper's n = 50 samples by at most 0.4 mm (§4.1, eq. 37), so at
/// n = 50 only the panel's noise, not a false reading, is left.
pub const READING_ERROR_M: f64 = 0.5e-3;

impl Default for MetricSettings {
    fn default() -> Self {
        Self {
            band_m: 0.003,
            stall_min_s: 1.0,
            rest_speed_mps: 0.002,
            sample_span_s: 0.049,
        }
    }
}

/// A pair of per-axis values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Xy<T> {
    /// The x axis' value.
    pub x: T,
    /// The y axis' value.
    pub y: T,
}

/// Average and maximum settling time of one axis, s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Settling {
    /// Mean over the axis' set-point changes that settle, s.
    pub avg: f64,
    /// Longest of them, s.
    pub max: f64,
}

/// What a run is judged by (the definitions are at the top of this module).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Integral square error per axis (Table 3): Σ e² over the control samples, cm².
    pub ise: Xy<f64>,
    /// Settling time per axis, `None` when a change never settles or there is none.
    pub settling_s: Xy<Option<Settling>>,
    /// Settling time of each change, per axis (`None` = never settles).
    pub settling_each_s: Xy<Vec<Option<f64>>>,
    /// Largest excursion past a new set-point per axis, % of the step.
    pub overshoot_pct: Xy<f64>,
    /// Intervals of at least `stall_min_s` with the ball at rest outside the band.
    pub stalls: u32,
    /// Time spent stalled, s.
    pub stalled_s: f64,
    /// Panel samples that read no touch.
    pub panel_dropouts: u64,
    /// Panel samples the jump filter dropped.
    pub rejected_samples: u64,
    /// Control effort per axis: Σ |Δu| of the servo-arm command, degrees.
    pub control_effort_deg: Xy<f64>,
    /// Mean |e| over the last 2 s before each step (and the end), mm: the steady-state
    /// error a P or PD controller leaves. On an axis without steps (a hold), the last 2 s
    /// of the run.
    pub steady_error_mm: Xy<f64>,
    /// Median over the steps of (peak |e| in the last third of a hold) / (peak |e| in its
    /// middle third): < 1 fading, > 1 growing; None without an oscillation to measure.
    pub envelope_ratio: Xy<Option<f64>>,
    /// The run reached its planned end.
    pub completed: bool,
    /// RMS of the per-period change of the commanded arm angle over the run, degrees.
    pub rms_du_deg: Xy<f64>,
    /// The same over the periods with the true ball inside the band on the axis, degrees.
    pub settled_rms_du_deg: Xy<Option<f64>>,
    /// RMS of the true ball's speed over the periods inside the band, mm/s.
    pub settled_rms_speed_mm_s: Xy<Option<f64>>,
    /// RMS second difference of the filtered position, mm.
    pub filtered_roughness_mm: Xy<f64>,
    /// RMS second difference of the Kalman position estimate, mm.
    pub kalman_roughness_mm: Xy<f64>,
    /// RMS of filtered − true position while the ball is at rest, mm.
    pub resting_reading_error_mm: Xy<Option<f64>>,
    /// Share of periods whose filtered position is off by more than [`READING_ERROR_M`].
    pub reading_error_share: f64,
}

/// The root mean square of `v`, `None` for no values.
fn rms(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (n > 0).then(|| (sum / n as f64).sqrt())
}

/// The per-axis measures of the arms and the readings (the definitions are at the top).
struct Signals {
    rms_du: f64,
    settled_du: Option<f64>,
    settled_speed: Option<f64>,
    filtered_roughness: f64,
    kalman_roughness: f64,
    resting_error: Option<f64>,
}

fn signals(rows: &[TraceRow], n: usize, s: &MetricSettings) -> Signals {
    let inside = |r: &TraceRow| (r.true_pos[n] - r.setpoint[n]).abs() <= s.band_m;
    let du = |w: &[TraceRow]| (w[1].u_cmd[n] - w[0].u_cmd[n]).to_degrees();
    let roughness = |pos: &dyn Fn(&TraceRow) -> f64| {
        rms(rows
            .windows(3)
            .map(|w| (pos(&w[2]) - 2.0 * pos(&w[1]) + pos(&w[0])) * 1e3)
            .filter(|d| d.is_finite()))
        .unwrap_or(0.0)
    };
    let at_rest = |r: &TraceRow| r.true_vel[0].hypot(r.true_vel[1]) < s.rest_speed_mps;
    Signals {
        rms_du: rms(rows.windows(2).map(du)).unwrap_or(0.0),
        settled_du: rms(rows.windows(2).filter(|w| inside(&w[1])).map(du)),
        settled_speed: rms(rows
            .iter()
            .filter(|r| inside(r))
            .map(|r| r.true_vel[n] * 1e3)),
        filtered_roughness: roughness(&|r| r.filtered_pos[n]),
        kalman_roughness: roughness(&|r| r.kalman[2 * n]),
        resting_error: rms(rows
            .iter()
            .filter(|r| at_rest(r) && r.filtered_pos[n].is_finite())
            .map(|r| (r.filtered_pos[n] - r.true_pos[n]) * 1e3)),
    }
}

/// The share of periods with a measurement error (defined at the top).
fn reading_error_share(rows: &[TraceRow], s: &MetricSettings) -> f64 {
    let off = |r: &TraceRow| {
        (0..2).any(|n| {
            let mean = r.true_pos[n] - r.true_vel[n] * 0.5 * s.sample_span_s;
            (r.filtered_pos[n] - mean).abs() > READING_ERROR_M
        })
    };
    let read: Vec<&TraceRow> = rows
        .iter()
        .filter(|r| r.filtered_pos.iter().all(|p| p.is_finite()))
        .collect();
    if read.is_empty() {
        return 0.0;
    }
    read.iter().filter(|r| off(r)).count() as f64 / read.len() as f64
}

/// Computes the metrics of a run. `changes` are the set-point change times (s); `completed`
/// says whether the run reached its planned end.
pub fn compute(rows: &[TraceRow], changes: &[f64], s: &MetricSettings, completed: bool) -> Metrics {
    let axis = |n: usize| -> (f64, Vec<Option<f64>>, f64, f64, f64, Option<f64>) {
        let ise = rows
            .iter()
            .map(|r| {
                let meas = if r.filtered_pos[n].is_finite() {
                    r.filtered_pos[n]
                } else {
                    r.true_pos[n]
                };
                ((r.setpoint[n] - meas) * 100.0).powi(2)
            })
            .sum();
        let mut settling = Vec::new();
        let mut overshoot: f64 = 0.0;
        let mut steady = Vec::new();
        let mut envelope = Vec::new();
        let end_t = rows.last().map_or(0.0, |r| r.t + 1e-9);
        // This axis's steps: changes that move it by more than the band. Smaller ones (the
        // other axis's steps, a trajectory's updates such as a circle's) are nothing to settle
        // from; between steps the error is taken against each sample's own set-point.
        let mut steps: Vec<(f64, f64)> = Vec::new();
        for &t0 in changes {
            let before = rows
                .iter()
                .rev()
                .find(|r| r.t < t0)
                .map_or(0.0, |r| r.setpoint[n]);
            if let Some(first) = rows.iter().find(|r| r.t >= t0) {
                let step = first.setpoint[n] - before;
                if step.abs() > s.band_m {
                    steps.push((t0, step));
                }
            }
        }
        for (i, &(t0, step)) in steps.iter().enumerate() {
            let t1 = steps.get(i + 1).map_or(end_t, |s| s.0);
            let seg: Vec<&TraceRow> = rows.iter().filter(|r| r.t >= t0 && r.t < t1).collect();
            let err = |r: &TraceRow| r.true_pos[n] - r.setpoint[n];
            // Settled from the first sample after which every sample is inside the band.
            let last_out = seg.iter().rposition(|r| err(r).abs() > s.band_m);
            let settle = match last_out {
                None => Some(0.0),
                Some(j) if j + 1 < seg.len() => Some(seg[j + 1].t - t0),
                Some(_) => None,
            };
            settling.push(settle);
            let past = seg
                .iter()
                .map(|r| err(r) * step.signum())
                .fold(0.0, f64::max);
            overshoot = overshoot.max(100.0 * past / step.abs());
            steady.extend(steady_tail(&seg, n, t1));
            let third = (t1 - t0) / 3.0;
            let peak = |a: f64, b: f64| {
                seg.iter()
                    .filter(|r| r.t >= a && r.t < b)
                    .map(|r| err(r).abs())
                    .fold(0.0, f64::max)
            };
            let middle = peak(t0 + third, t0 + 2.0 * third);
            if middle > s.band_m {
                envelope.push(peak(t0 + 2.0 * third, t1) / middle);
            }
        }
        envelope.sort_by(f64::total_cmp);
        let envelope_median = match envelope.len() {
            0 => None,
            k if k % 2 == 1 => Some(envelope[k / 2]),
            k => Some(0.5 * (envelope[k / 2 - 1] + envelope[k / 2])),
        };
        let effort = rows
            .windows(2)
            .map(|w| (w[1].u_cmd[n] - w[0].u_cmd[n]).abs().to_degrees())
            .sum();
        // A run without steps on this axis (a hold, a regulation from an offset) is one hold
        // from start to end: its steady error is the end's.
        if steps.is_empty() {
            let all: Vec<&TraceRow> = rows.iter().collect();
            steady.extend(steady_tail(&all, n, end_t));
        }
        let steady_mean = if steady.is_empty() {
            0.0
        } else {
            steady.iter().sum::<f64>() / steady.len() as f64
        };
        (
            ise,
            settling,
            overshoot,
            effort,
            steady_mean,
            envelope_median,
        )
    };
    let (ise_x, set_x, os_x, eff_x, ss_x, env_x) = axis(0);
    let (ise_y, set_y, os_y, eff_y, ss_y, env_y) = axis(1);
    let (stalls, stalled_s) = count_stalls(rows, s);
    let (sx, sy) = (signals(rows, 0, s), signals(rows, 1, s));
    let xy = |f: &dyn Fn(&Signals) -> f64| Xy {
        x: f(&sx),
        y: f(&sy),
    };
    let xy_opt = |f: &dyn Fn(&Signals) -> Option<f64>| Xy {
        x: f(&sx),
        y: f(&sy),
    };
    Metrics {
        ise: Xy { x: ise_x, y: ise_y },
        settling_s: Xy {
            x: summarise(&set_x),
            y: summarise(&set_y),
        },
        settling_each_s: Xy { x: set_x, y: set_y },
        overshoot_pct: Xy { x: os_x, y: os_y },
        stalls,
        stalled_s,
        panel_dropouts: rows.iter().map(|r| u64::from(r.dropouts)).sum(),
        rejected_samples: rows.iter().map(|r| u64::from(r.rejected)).sum(),
        control_effort_deg: Xy { x: eff_x, y: eff_y },
        steady_error_mm: Xy { x: ss_x, y: ss_y },
        envelope_ratio: Xy { x: env_x, y: env_y },
        completed,
        rms_du_deg: xy(&|g| g.rms_du),
        settled_rms_du_deg: xy_opt(&|g| g.settled_du),
        settled_rms_speed_mm_s: xy_opt(&|g| g.settled_speed),
        filtered_roughness_mm: xy(&|g| g.filtered_roughness),
        kalman_roughness_mm: xy(&|g| g.kalman_roughness),
        resting_reading_error_mm: xy_opt(&|g| g.resting_error),
        reading_error_share: reading_error_share(rows, s),
    }
}

/// Mean |e| of axis `n` over the last 2 s of a hold that ends at `t1`, mm (`None` for a hold
/// without samples).
fn steady_tail(seg: &[&TraceRow], n: usize, t1: f64) -> Option<f64> {
    let tail: Vec<f64> = seg
        .iter()
        .filter(|r| r.t >= t1 - 2.0)
        .map(|r| (r.true_pos[n] - r.setpoint[n]).abs() * 1e3)
        .collect();
    (!tail.is_empty()).then(|| tail.iter().sum::<f64>() / tail.len() as f64)
}

fn summarise(each: &[Option<f64>]) -> Option<Settling> {
    if each.is_empty() {
        return None;
    }
    let all: Option<Vec<f64>> = each.iter().copied().collect();
    let all = all?;
    Some(Settling {
        avg: all.iter().sum::<f64>() / all.len() as f64,
        max: all.iter().copied().fold(0.0, f64::max),
    })
}

/// True for a row in which the ball is at rest outside the band.
pub fn at_rest_off_target(r: &TraceRow, s: &MetricSettings) -> bool {
    let speed = r.true_vel[0].hypot(r.true_vel[1]);
    let off = (r.true_pos[0] - r.setpoint[0]).abs() > s.band_m
        || (r.true_pos[1] - r.setpoint[1]).abs() > s.band_m;
    speed < s.rest_speed_mps && off
}

/// Marks each row that belongs to a stall (an at-rest-off-target interval of at least
/// `stall_min_s` with the set-point held) and returns the marks.
pub fn stall_flags(rows: &[TraceRow], s: &MetricSettings) -> Vec<bool> {
    let mut flags = vec![false; rows.len()];
    let mut start: Option<usize> = None;
    for i in 0..=rows.len() {
        let resting = i < rows.len()
            && at_rest_off_target(&rows[i], s)
            && start.is_none_or(|j| rows[j].setpoint == rows[i].setpoint);
        match (resting, start) {
            (true, None) => start = Some(i),
            (false, Some(j)) => {
                if rows[i - 1].t - rows[j].t >= s.stall_min_s - 1e-9 {
                    flags[j..i].iter_mut().for_each(|f| *f = true);
                }
                start = if i < rows.len() && at_rest_off_target(&rows[i], s) {
                    Some(i)
                } else {
                    None
                };
            }
            _ => {}
        }
    }
    flags
}

fn count_stalls(rows: &[TraceRow], s: &MetricSettings) -> (u32, f64) {
    let flags = stall_flags(rows, s);
    let mut count = 0;
    let mut secs = 0.0;
    for i in 0..rows.len() {
        if flags[i] {
            let new_stall = i == 0 || !flags[i - 1] || rows[i - 1].setpoint != rows[i].setpoint;
            count += u32::from(new_stall);
            if i + 1 < rows.len() {
                secs += rows[i + 1].t - rows[i].t;
            }
        }
    }
    (count, secs)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A first-order approach to each set-point with time constant tau.
    fn rows(tau: f64, sps: &[(f64, [f64; 2])], duration: f64) -> Vec<TraceRow> {
        let mut out = Vec::new();
        let mut pos = [0.0, 0.0];
        let ts = 0.05;
        for k in 0..(duration / ts) as usize {
            let t = k as f64 * ts;
            let sp = sps
                .iter()
                .rev()
                .find(|(t0, _)| *t0 <= t)
                .map_or([0.0; 2], |p| p.1);
            let mut vel = [0.0; 2];
            for n in 0..2 {
                vel[n] = (sp[n] - pos[n]) / tau;
            }
            out.push(TraceRow {
                t,
                setpoint: sp,
                true_pos: pos,
                true_vel: vel,
                filtered_pos: pos,
                ..Default::default()
            });
            for n in 0..2 {
                pos[n] += vel[n] * ts;
            }
        }
        out
    }

    #[test]
    fn first_order_settling_matches_closed_form() {
        // 40 mm step, 3 mm band: e(t) = 40 e^{−t/τ} ≤ 3 ⇒ t = τ ln(40/3) = 1.295 s for τ = 0.5,
        // discretised at 50 ms (so within one sample).
        let r = rows(0.5, &[(0.0, [0.04, 0.0]), (10.0, [0.0, 0.0])], 20.0);
        let m = compute(&r, &[0.0, 10.0], &MetricSettings::default(), true);
        let each = &m.settling_each_s.x;
        assert_eq!(each.len(), 2);
        for t in each {
            assert!(
                (t.unwrap() - 0.5 * (40.0f64 / 3.0).ln()).abs() <= 0.05 + 1e-9,
                "{t:?}"
            );
        }
        assert!(m.overshoot_pct.x < 1e-9);
        // y never moves: its changes are not counted and it has no settling time.
        assert!(m.settling_s.y.is_none());
    }

    #[test]
    fn ise_in_square_centimetres_per_sample() {
        // Constant 1 cm error for 20 samples → ISE = 20.
        let r: Vec<TraceRow> = (0..20)
            .map(|k| TraceRow {
                t: k as f64 * 0.05,
                setpoint: [0.01, 0.0],
                ..Default::default()
            })
            .collect();
        let m = compute(&r, &[0.0], &MetricSettings::default(), true);
        assert!((m.ise.x - 20.0).abs() < 1e-9);
        assert_eq!(m.ise.y, 0.0);
    }

    #[test]
    fn never_settling_is_none_and_a_resting_ball_off_target_stalls() {
        // Ball frozen 5 mm short of a 40 mm set-point for 10 s.
        let r: Vec<TraceRow> = (0..200)
            .map(|k| TraceRow {
                t: k as f64 * 0.05,
                setpoint: [0.04, 0.0],
                true_pos: [0.035, 0.0],
                filtered_pos: [0.035, 0.0],
                ..Default::default()
            })
            .collect();
        let m = compute(&r, &[0.0], &MetricSettings::default(), true);
        assert_eq!(m.settling_each_s.x, vec![None]);
        assert!(m.settling_s.x.is_none());
        assert_eq!(m.stalls, 1);
        assert!((m.stalled_s - 9.95).abs() < 1e-9);
        assert!((m.steady_error_mm.x - 5.0).abs() < 1e-9);
    }

    #[test]
    fn a_hold_without_steps_has_the_steady_error_of_its_end() {
        // Set-point at the centre throughout; the ball leaves it and rests 5.4 mm off on y
        // for the last 3 s of a 10 s run.
        let r: Vec<TraceRow> = (0..200)
            .map(|k| {
                let t = k as f64 * 0.05;
                let y = if t >= 7.0 { -0.0054 } else { 0.0 };
                TraceRow {
                    t,
                    true_pos: [0.0, y],
                    filtered_pos: [0.0, y],
                    ..Default::default()
                }
            })
            .collect();
        for changes in [&[][..], &[0.0][..]] {
            let m = compute(&r, changes, &MetricSettings::default(), true);
            assert!(
                (m.steady_error_mm.y - 5.4).abs() < 1e-9,
                "{:?}",
                m.steady_error_mm
            );
            assert_eq!(m.steady_error_mm.x, 0.0);
            assert!(m.settling_each_s.y.is_empty());
        }
    }

    #[test]
    fn short_rest_is_no_stall() {
        let mut r = rows(0.3, &[(0.0, [0.04, 0.0])], 6.0);
        // Freeze 0.5 s off target: shorter than the 1 s of a stall.
        for row in r.iter_mut().take(10) {
            row.true_vel = [0.0, 0.0];
        }
        let m = compute(&r, &[0.0], &MetricSettings::default(), true);
        assert_eq!(m.stalls, 0);
    }

    #[test]
    fn a_trajectory_has_no_steps_to_settle_from() {
        // A set-point moving 0.1 mm per sample (a circle's updates) is tracked, not settled.
        let r: Vec<TraceRow> = (0..200)
            .map(|k| TraceRow {
                t: k as f64 * 0.05,
                setpoint: [1e-4 * k as f64, 0.0],
                ..Default::default()
            })
            .collect();
        let changes: Vec<f64> = r.iter().skip(1).map(|row| row.t).collect();
        let m = compute(&r, &changes, &MetricSettings::default(), true);
        assert!(m.settling_each_s.x.is_empty());
        assert_eq!(m.overshoot_pct.x, 0.0);
        assert!(m.ise.x > 0.0);
    }

    /// A damped and a growing oscillation about a held set-point: e = A e^(σ t) cos(ω t). The
    /// ratio of the last third's peak to the middle third's is about e^(σ T/3).
    #[test]
    fn envelope_ratio_tells_fading_from_growing() {
        for sigma in [-0.1f64, 0.1] {
            let r: Vec<TraceRow> = (0..200)
                .map(|k| {
                    let t = k as f64 * 0.05;
                    let e = 0.03 * (sigma * t).exp() * (2.0 * t).cos();
                    TraceRow {
                        t,
                        setpoint: [0.02, 0.0],
                        true_pos: [0.02 + e, 0.0],
                        filtered_pos: [0.02 + e, 0.0],
                        ..Default::default()
                    }
                })
                .collect();
            let m = compute(&r, &[0.0], &MetricSettings::default(), true);
            let expected = (sigma * 10.0 / 3.0).exp();
            assert!(
                (m.envelope_ratio.x.unwrap() / expected - 1.0).abs() < 0.1,
                "σ = {sigma}: {:?} vs {expected}",
                m.envelope_ratio.x
            );
            assert_eq!(m.envelope_ratio.y, None);
        }
    }

    /// A ball held 1 mm off a set-point, then 5 mm off, with the arm command alternating
    /// ±0.5° throughout: the settled RMS Δu counts only the periods inside the band.
    #[test]
    fn settled_rms_du_counts_the_periods_inside_the_band() {
        let r: Vec<TraceRow> = (0..100)
            .map(|k| {
                let off = if k < 50 { 0.001 } else { 0.005 };
                let u = if k % 2 == 0 { 0.5f64 } else { -0.5 }.to_radians();
                TraceRow {
                    t: k as f64 * 0.05,
                    setpoint: [0.02, 0.0],
                    true_pos: [0.02 + off, 0.0],
                    filtered_pos: [0.02 + off, 0.0],
                    u_cmd: [u, 0.0],
                    ..Default::default()
                }
            })
            .collect();
        let m = compute(&r, &[0.0], &MetricSettings::default(), true);
        // Every change is 1°: inside (periods 1-49) and over the run alike.
        assert!((m.settled_rms_du_deg.x.unwrap() - 1.0).abs() < 1e-9);
        assert!((m.rms_du_deg.x - 1.0).abs() < 1e-9);
        assert_eq!(m.settled_rms_du_deg.y, Some(0.0));
        // Now the arm rests while inside the band and shakes only outside it.
        let mut r = r;
        for row in r.iter_mut().take(50) {
            row.u_cmd = [0.0; 2];
        }
        let m = compute(&r, &[0.0], &MetricSettings::default(), true);
        assert!(m.settled_rms_du_deg.x.unwrap().abs() < 1e-9);
        assert!(m.rms_du_deg.x > 0.5);
        // The ball never inside the band on an axis: no settled value.
        for row in r.iter_mut() {
            row.true_pos[1] = 0.01;
        }
        let m = compute(&r, &[0.0], &MetricSettings::default(), true);
        assert_eq!(m.settled_rms_du_deg.y, None);
        assert_eq!(m.settled_rms_speed_mm_s.y, None);
    }

    /// A ball rolling at 0.1 m/s read by the mean of its last 50 samples: the mean lags the
    /// tick by half the samples' span times the speed (2.45 mm), and that is no error; one
    /// period read 1 mm off is one.
    #[test]
    fn a_reading_error_is_off_the_mean_of_the_samples_not_the_lag() {
        let s = MetricSettings::default();
        let mut r: Vec<TraceRow> = (0..100)
            .map(|k| {
                let t = k as f64 * 0.05;
                let x = 0.1 * t;
                TraceRow {
                    t,
                    true_pos: [x, 0.0],
                    true_vel: [0.1, 0.0],
                    filtered_pos: [x - 0.1 * 0.5 * s.sample_span_s, 0.0],
                    kalman: [x, 0.1, 0.0, 0.0],
                    ..Default::default()
                }
            })
            .collect();
        assert_eq!(compute(&r, &[], &s, true).reading_error_share, 0.0);
        r[10].filtered_pos[1] = 0.001;
        let m = compute(&r, &[], &s, true);
        assert!((m.reading_error_share - 0.01).abs() < 1e-12);
        // The Kalman position is a straight line (no second difference); the filtered one has
        // the false reading's.
        assert!(m.kalman_roughness_mm.y < 1e-12);
        assert!(m.filtered_roughness_mm.y > 0.1);
        // A rolling ball is never at rest: no resting error.
        assert_eq!(m.resting_reading_error_mm.x, None);
    }

    #[test]
    fn the_resting_reading_error_is_the_rms_of_filtered_minus_true() {
        let r: Vec<TraceRow> = (0..40)
            .map(|k| TraceRow {
                t: k as f64 * 0.05,
                true_pos: [0.01, 0.0],
                filtered_pos: [0.01 + if k % 2 == 0 { 3e-4 } else { -3e-4 }, 0.0],
                ..Default::default()
            })
            .collect();
        let m = compute(&r, &[], &MetricSettings::default(), true);
        assert!((m.resting_reading_error_mm.x.unwrap() - 0.3).abs() < 1e-9);
        assert_eq!(m.resting_reading_error_mm.y, Some(0.0));
    }

    #[test]
    fn overshoot_percent() {
        let mut r = rows(0.3, &[(0.0, [0.04, 0.0])], 6.0);
        r[30].true_pos[0] = 0.044; // 4 mm past a 40 mm step
        let m = compute(&r, &[0.0], &MetricSettings::default(), true);
        assert!((m.overshoot_pct.x - 10.0).abs() < 1e-9);
    }
}
