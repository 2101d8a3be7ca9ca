//! The ledger's signal claims on the nine figure runs: what the paper says of the arms at the
//! set-point, of overshoot, and of the readings (§4.1, §5). A plant model must never break
//! these, whatever it does to the tables.

use super::DesignFacts;
use super::entry::Entry;

use super::table::{NO_OVERSHOOT_PCT, max_overshoot};
use crate::metrics::{Metrics, READING_ERROR_M, Xy};
use Entry as E;

/// The servo's dead band in arm degrees: 5 µs (the HS-5485HB family's data sheet value) at
/// 10 µs per degree (Listing 1's 10·180/π ticks per rad of 1 µs). A command that changes by
/// less leaves the arm where it is: an arm shaking by less is not seen to move.
pub const DEAD_BAND_DEG: f64 = 0.5;

/// RMS speed of a settled ball that does not oscillate, mm/s: half of what a swing filling
/// the ±3 mm band at MPC3's own time scale (a 2 s period, Table 4's 2 s) has, 2π/2 s · 3 mm /
/// √2 ≈ 6.7 mm/s.
pub const SETTLED_SPEED_MM_S: f64 = 3.0;

/// MPC2's moves against MPC3's (RMS Δu): at most half. λ = 500 weighs a move 100-600 times
/// more than MPC3's (0.8, 5); "very small" is at least a factor two.
pub const MPC2_MOVES_RATIO: f64 = 0.5;

/// MPC1's moves against MPC3's (RMS Δu): at least 1.5 times. Its λ = (0.35, 1.1) is 2.3-4.5
/// times smaller than MPC3's; "very rapidly" is more than half as much again.
pub const MPC1_MOVES_RATIO: f64 = 1.5;

/// Largest share of periods with a measurement error that still has "all" of them
/// eliminated (§4.1): one period in a thousand, once in 50 s at 20 Hz.
pub const NO_ERRORS_SHARE: f64 = 0.001;

/// The larger axis of a pair, `None` when either axis has none.
pub fn larger(v: Xy<Option<f64>>) -> Option<f64> {
    Some(v.x?.max(v.y?))
}

/// The mean of the two axes.
pub fn mean(v: Xy<f64>) -> f64 {
    0.5 * (v.x + v.y)
}

/// `x / y unit`, `–` for an axis without a value.
pub fn pair(v: Xy<Option<f64>>, prec: usize, unit: &str) -> String {
    let one = |a: Option<f64>| a.map_or("–".into(), |a| format!("{a:.prec$}"));
    format!("{} / {}{unit}", one(v.x), one(v.y))
}

/// `a° vs MPC3 b° (× a/b)`, without the ratio when MPC3 did not move.
fn moves(a: f64, b: f64) -> String {
    let ratio = if b > 0.0 {
        format!(" (× {:.2})", a / b)
    } else {
        String::new()
    };
    format!("{a:.2}° vs MPC3 {b:.2}°{ratio}")
}

/// The arms of `controller` at the set-point, within the dead band (§5).
pub fn arms_still(
    section: &'static str,
    controller: &str,
    claim: &'static str,
    m: &Metrics,
) -> Entry {
    let d = larger(m.settled_rms_du_deg);
    let mut measured = pair(m.settled_rms_du_deg, 2, "°");
    if d.is_none() {
        measured.push_str(" (the ball never inside the band on an axis: nothing to judge)");
    }
    E::judged(
        section,
        &controller.to_uppercase(),
        claim,
        "settled RMS Δu: RMS per-period change of the commanded arm angle while the true ball is inside the band, per axis",
        "≤ 0.5° on each axis: the servo's 5 µs dead band at 10 µs/° (Listing 1), a change the arm does not follow",
        measured,
        d.is_some_and(|d| d <= DEAD_BAND_DEG),
    )
}

/// A claim on a controller's moves against MPC3's: its run, name, section, claim, threshold
/// and test of (its RMS Δu, MPC3's).
type MovesClaim<'a> = (
    Option<&'a Metrics>,
    &'static str,
    &'static str,
    &'static str,
    &'static str,
    fn(f64, f64) -> bool,
);

/// The signal claims judged on the figure runs (controller name, metrics); a claim whose
/// controller is missing is left out.
pub fn entries(runs: &[(String, Metrics)]) -> Vec<Entry> {
    entries_with(runs, &DesignFacts::default())
}

/// [`entries`], with what the design says printed beside what was measured.
pub fn entries_with(runs: &[(String, Metrics)], design: &DesignFacts) -> Vec<Entry> {
    let get = |name: &str| runs.iter().find(|(c, _)| c == name).map(|(_, m)| m);
    let mut out = Vec::new();
    let (mpc1, mpc2, mpc3) = (get("mpc1"), get("mpc2"), get("mpc3"));
    if let Some(m3) = mpc3 {
        let b = mean(m3.rms_du_deg);
        let moves_of: [MovesClaim<'_>; 2] = [
            (
                mpc2,
                "MPC2",
                "§5, Fig. 4",
                "\"changes of the manipulated variables are very small\"",
                "≤ 0.5 × MPC3's: λ = 500 weighs a move 100-600× more than MPC3's (0.8, 5)",
                |a, b| a <= MPC2_MOVES_RATIO * b,
            ),
            (
                mpc1,
                "MPC1",
                "§5, Fig. 3",
                "\"the manipulated variables change very rapidly\"",
                "≥ 1.5 × MPC3's: λ = (0.35, 1.1) is 2.3-4.5× smaller than MPC3's (0.8, 5)",
                |a, b| a >= MPC1_MOVES_RATIO * b,
            ),
        ];
        for (m, name, section, claim, threshold, holds) in moves_of {
            let Some(m) = m else { continue };
            let a = mean(m.rms_du_deg);
            out.push(E::judged(
                section,
                name,
                claim,
                "RMS Δu over the run (mean of x, y) against MPC3's",
                threshold,
                moves(a, b),
                holds(a, b),
            ));
        }
    }
    if let Some(m) = mpc3 {
        out.push(arms_still(
            "§5, Fig. 5",
            "mpc3",
            "\"there are no oscillations\": the arms are still once the ball has settled",
            m,
        ));
        let v = larger(m.settled_rms_speed_mm_s);
        out.push(E::judged(
            "§5, Fig. 5",
            "MPC3",
            "\"there are no oscillations\": the ball is still once settled",
            "RMS speed of the true ball while inside the band, per axis",
            "≤ 3 mm/s on each axis: half of a swing filling the ±3 mm band with a 2 s period (Table 4's 2 s)",
            pair(m.settled_rms_speed_mm_s, 1, " mm/s"),
            v.is_some_and(|v| v <= SETTLED_SPEED_MM_S),
        ));
        out.push(E::judged(
            "§5, Fig. 5",
            "MPC3",
            "\"no overshoot\"",
            "overshoot past each new set-point, larger axis",
            "< 5 %: 2 mm past a 40 mm step, inside the ±3 mm band (the same bound as LQR2/3's \"no overshoot\")",
            format!(
                "{:.1} / {:.1} %{}",
                m.overshoot_pct.x,
                m.overshoot_pct.y,
                design.mpc3_step_overshoot_pct.map_or(String::new(), |[x, y]| format!(
                    " (its design model, state exact: {x:.1} / {y:.1} %)"
                ))
            ),
            max_overshoot(m) < NO_OVERSHOOT_PCT,
        ));
    }
    for (name, fig) in [("pid", "§5, Fig. 9"), ("pd", "§5, Fig. 8")] {
        if let Some(m) = get(name) {
            out.push(arms_still(
                fig,
                name,
                "with the derivative on the Kalman estimate the plate does not vibrate at the set-point (\"this problem is eliminated\")",
                m,
            ));
        }
    }
    if !runs.is_empty() {
        out.push(resting_panel(runs));
        out.push(no_reading_errors(runs));
        out.push(kalman_smoother(runs));
    }
    out
}

/// §4.1: a resting ball is read almost without error.
fn resting_panel(runs: &[(String, Metrics)]) -> Entry {
    let worst = runs
        .iter()
        .filter_map(|(c, m)| larger(m.resting_reading_error_mm).map(|e| (c, e)))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    E::judged(
        "§4.1",
        "all",
        "\"if the ball is lying on the plane without motion, both effects occur very rarely\"",
        "RMS of filtered − true position while the ball rests (< 2 mm/s), worst figure run, larger axis",
        "≤ 0.5 mm: no measurement error (the reading-error bound: one false reading moves a mean of 50 by 0.4 mm)",
        worst.map_or("the ball never rests".into(), |(c, e)| {
            format!("{e:.2} mm ({})", c.to_uppercase())
        }),
        worst.is_some_and(|(_, e)| e <= READING_ERROR_M * 1e3),
    )
}

/// §4.1: n = 50 eliminates all measurement errors.
fn no_reading_errors(runs: &[(String, Metrics)]) -> Entry {
    // A run that lost the ball ends with it bouncing off the panel's edge, where no filter
    // can read it: the claim is about the loop at work.
    let worst = runs
        .iter()
        .filter(|(_, m)| m.completed)
        .map(|(c, m)| (c, m.reading_error_share))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    E::judged(
        "§4.1",
        "all",
        "n = 50 is \"the smallest one that is able to eliminate all measurement errors\"",
        "share of periods whose filtered position is > 0.5 mm off the true mean of its samples, worst completed figure run (n = 50)",
        "≤ 0.1 %: \"all\" eliminated, one period in 1000 (once in 50 s) allowed",
        worst.map_or("no run completed".into(), |(c, s)| {
            format!("{:.2} % ({})", 100.0 * s, c.to_uppercase())
        }),
        worst.is_some_and(|(_, s)| s <= NO_ERRORS_SHARE),
    )
}

/// §4.1: the Kalman position is smoother than the measured one.
fn kalman_smoother(runs: &[(String, Metrics)]) -> Entry {
    let smoother = |m: &Metrics| {
        m.kalman_roughness_mm.x < m.filtered_roughness_mm.x
            && m.kalman_roughness_mm.y < m.filtered_roughness_mm.y
    };
    let n = runs.iter().filter(|(_, m)| smoother(m)).count();
    let rough = runs
        .iter()
        .find(|(c, _)| c == "mpc3")
        .map_or(String::new(), |(_, m)| {
            format!(
                "; MPC3 Kalman {:.3} / {:.3} mm vs measured {:.3} / {:.3} mm",
                m.kalman_roughness_mm.x,
                m.kalman_roughness_mm.y,
                m.filtered_roughness_mm.x,
                m.filtered_roughness_mm.y
            )
        });
    E::judged(
        "§4.1",
        "all",
        "\"the estimated position signal is slightly smoother than the measured signal\"",
        "roughness (RMS second difference per period) of the Kalman and of the filtered position, per axis",
        "Kalman's below the measured one's on both axes in every figure run: \"smoother\", by any margin (\"slightly\")",
        format!("{n} of {} runs{rough}", runs.len()),
        n == runs.len(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ledger::blank;
    use crate::ledger::entry::FIGURES;

    /// The claims the bounds below are set about.
    const BOUNDED: [&str; 5] = [
        "no overshoot",
        "ball is still",
        "very rarely",
        "eliminate",
        "smoother",
    ];

    fn holds(entries: &[Entry], claim_part: &str) -> bool {
        entries
            .iter()
            .find(|e| e.claim.contains(claim_part))
            .unwrap_or_else(|| panic!("no claim with {claim_part}"))
            .holds
    }

    #[test]
    fn arms_inside_the_dead_band_are_still_and_outside_it_shake() {
        let mut m = blank();
        m.settled_rms_du_deg = Xy {
            x: Some(0.4),
            y: Some(0.1),
        };
        assert!(arms_still("§5", "mpc3", "c", &m).holds);
        m.settled_rms_du_deg.x = Some(0.6);
        assert!(!arms_still("§5", "mpc3", "c", &m).holds);
        // A ball never inside the band tells nothing about the arms there: not borne out.
        m.settled_rms_du_deg.x = None;
        assert!(!arms_still("§5", "mpc3", "c", &m).holds);
    }

    #[test]
    fn mpc_moves_are_judged_against_mpc3s() {
        let (mut m1, mut m2, mut m3) = (blank(), blank(), blank());
        m3.rms_du_deg = Xy { x: 1.0, y: 1.0 };
        m2.rms_du_deg = Xy { x: 0.4, y: 0.5 };
        m1.rms_du_deg = Xy { x: 1.6, y: 1.5 };
        let runs = |m1: &Metrics, m2: &Metrics| {
            vec![
                ("mpc1".to_string(), m1.clone()),
                ("mpc2".to_string(), m2.clone()),
                ("mpc3".to_string(), m3.clone()),
            ]
        };
        let e = entries(&runs(&m1, &m2));
        assert!(holds(&e, "very small") && holds(&e, "very rapidly"));
        m2.rms_du_deg.y = 0.7; // mean 0.55 > 0.5 × MPC3's
        m1.rms_du_deg.x = 1.4; // mean 1.45 < 1.5 × MPC3's
        let e = entries(&runs(&m1, &m2));
        assert!(!holds(&e, "very small") && !holds(&e, "very rapidly"));
    }

    #[test]
    fn what_the_design_says_is_printed_beside_the_overshoot_and_judges_nothing() {
        let mut m = blank();
        m.overshoot_pct = Xy { x: 4.0, y: 1.0 };
        let runs = vec![("mpc3".to_string(), m)];
        let design = DesignFacts {
            mpc3_step_overshoot_pct: Some([6.4, 8.6]),
        };
        let plain = entries(&runs);
        let with = entries_with(&runs, &design);
        let find = |e: &[Entry]| {
            e.iter()
                .find(|e| e.claim.contains("no overshoot"))
                .cloned()
                .unwrap()
        };
        let (a, b) = (find(&plain), find(&with));
        assert_eq!(a.holds, b.holds);
        assert!(a.holds);
        assert!(!a.measured.contains("design"), "{}", a.measured);
        assert!(
            b.measured
                .contains("its design model, state exact: 6.4 / 8.6 %"),
            "{}",
            b.measured
        );
    }

    #[test]
    fn overshoot_settled_ball_and_readings_have_their_bounds() {
        let mut m = blank();
        m.overshoot_pct = Xy { x: 4.9, y: 1.0 };
        m.settled_rms_speed_mm_s = Xy {
            x: Some(2.9),
            y: Some(0.5),
        };
        m.resting_reading_error_mm = Xy {
            x: Some(0.3),
            y: Some(0.1),
        };
        m.reading_error_share = 0.0005;
        m.kalman_roughness_mm = Xy { x: 0.1, y: 0.1 };
        m.filtered_roughness_mm = Xy { x: 0.2, y: 0.2 };
        let runs = vec![("mpc3".to_string(), m.clone())];
        let e = entries(&runs);
        for c in BOUNDED {
            assert!(holds(&e, c), "{c}: {e:?}");
        }
        // Every bound crossed.
        m.overshoot_pct.x = 5.1;
        m.settled_rms_speed_mm_s.y = Some(3.1);
        m.reading_error_share = 0.002;
        m.kalman_roughness_mm.y = 0.2;
        m.resting_reading_error_mm.y = Some(0.6);
        let e = entries(&[("mpc3".to_string(), m.clone())]);
        for c in BOUNDED {
            assert!(!holds(&e, c), "{c}: {e:?}");
        }
        // A run that lost the ball is not judged for its readings.
        m.reading_error_share = 0.0005;
        let mut lost = m.clone();
        lost.completed = false;
        lost.reading_error_share = 0.5;
        let e = entries(&[("mpc3".to_string(), m.clone()), ("pi".to_string(), lost)]);
        assert!(holds(&e, "eliminate"), "{e:?}");
        // A ball that never rests is not read at rest: the claim is not borne out.
        m.resting_reading_error_mm = Xy { x: None, y: None };
        assert!(!holds(&entries(&[("mpc3".to_string(), m)]), "very rarely"));
    }

    #[test]
    fn every_signal_entry_is_a_signal_claim_on_the_figures() {
        let names = ["mpc1", "mpc2", "mpc3", "pd", "pid"];
        let runs: Vec<(String, Metrics)> = names.iter().map(|n| (n.to_string(), blank())).collect();
        let e = entries(&runs);
        assert_eq!(e.len(), 10);
        assert!(e.iter().all(|e| e.signal && e.runs == FIGURES));
        // No division by a controller that never moved: no NaN in what is printed.
        assert!(e.iter().all(|e| !e.measured.contains("NaN")), "{e:?}");
    }
}
