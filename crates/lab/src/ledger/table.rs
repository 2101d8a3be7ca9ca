//! The ledger's nine table-level claims: does the twin show the behaviour the paper describes
//! for each figure (§5, Tables 3 and 4)? One short verdict per controller, from the metrics of
//! all the paper runs together (several claims compare controllers), and each verdict as a
//! ledger entry with its section, metric and threshold.

use super::entry::Entry;
use crate::metrics::Metrics;

/// Overshoot below which a step has "no overshoot" (§5: LQR2/3, MPC3), %: 2 mm past a 40 mm
/// step, inside the ±3 mm band a figure shows as on target.
pub const NO_OVERSHOOT_PCT: f64 = 5.0;

/// One figure's verdict.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Verdict {
    /// The figure's controller.
    pub controller: String,
    /// What the paper says.
    pub claim: &'static str,
    /// Whether the twin's run bears the claim out.
    pub holds: bool,
    /// What the twin measured.
    pub measured: String,
}

pub(crate) fn total_ise(m: &Metrics) -> f64 {
    m.ise.x + m.ise.y
}

pub(crate) fn settles(m: &Metrics) -> bool {
    m.settling_s.x.is_some() && m.settling_s.y.is_some()
}

pub(crate) fn max_overshoot(m: &Metrics) -> f64 {
    m.overshoot_pct.x.max(m.overshoot_pct.y)
}

fn avg_settling(m: &Metrics) -> Option<f64> {
    Some(0.5 * (m.settling_s.x?.avg + m.settling_s.y?.avg))
}

/// Verdicts for the controllers present in `runs` (controller name, metrics).
pub fn verdicts(runs: &[(String, Metrics)]) -> Vec<Verdict> {
    let get = |name: &str| runs.iter().find(|(c, _)| c == name).map(|(_, m)| m);
    let best_other = |name: &str| {
        runs.iter()
            .filter(|(c, _)| c != name && c != "p")
            .map(|(_, m)| total_ise(m))
            .fold(f64::INFINITY, f64::min)
    };
    let settle_text = |m: &Metrics| match avg_settling(m) {
        Some(t) => format!("settles in {t:.2} s on average"),
        None => "never settles".to_string(),
    };
    let mut out = Vec::new();
    let mut push = |controller: &str, claim: &'static str, holds: bool, measured: String| {
        out.push(Verdict {
            controller: controller.into(),
            claim,
            holds,
            measured,
        })
    };
    let mpc3 = get("mpc3");
    if let Some(m) = get("mpc1") {
        let violent = mpc3.is_some_and(|m3| {
            m.control_effort_deg.x + m.control_effort_deg.y
                > m3.control_effort_deg.x + m3.control_effort_deg.y
        });
        push(
            "mpc1",
            "fast, small oscillations, violent control moves (more than MPC3)",
            violent,
            format!(
                "{}, control effort {:.0}° vs MPC3 {:.0}°",
                settle_text(m),
                m.control_effort_deg.x + m.control_effort_deg.y,
                mpc3.map_or(f64::NAN, |m3| m3.control_effort_deg.x
                    + m3.control_effort_deg.y)
            ),
        );
    }
    if let Some(m) = get("mpc2") {
        push(
            "mpc2",
            "gentle moves; the ball stalls short of or past the set-point and never settles",
            m.stalls > 0 && !settles(m),
            format!(
                "{} stalls ({:.1} s), {}",
                m.stalls,
                m.stalled_s,
                settle_text(m)
            ),
        );
    }
    if let Some(m) = mpc3 {
        let best = total_ise(m) < best_other("mpc3");
        push(
            "mpc3",
            "the best: lowest ISE of all, fast, no overshoot",
            best && settles(m),
            format!(
                "ISE {:.1} (best of the others {:.1}), {}, overshoot {:.1} %",
                total_ise(m),
                best_other("mpc3"),
                settle_text(m),
                max_overshoot(m)
            ),
        );
    }
    if let (Some(m), Some(pid)) = (get("pi"), get("pid")) {
        // "Slowly fading": the run completes (the ball stays on the plate) and within the
        // holds the oscillation's envelope shrinks, while it never settles.
        // The larger of the axes that oscillate; no oscillation to measure does not fade.
        let env = [m.envelope_ratio.x, m.envelope_ratio.y];
        let fading = env.iter().any(Option::is_some) && env.iter().flatten().all(|r| *r < 1.0);
        let text = |r: Option<f64>| r.map_or("–".into(), |r| format!("{r:.2}"));
        push(
            "pi",
            "huge slowly fading oscillations, never settles, worse than PID",
            m.completed && fading && !settles(m) && total_ise(m) > total_ise(pid),
            format!(
                "{}, envelope ratio x {} y {} (< 1 fades), ISE {:.1} vs PID {:.1}, {}",
                if m.completed {
                    "completed"
                } else {
                    "the ball left the plate"
                },
                text(m.envelope_ratio.x),
                text(m.envelope_ratio.y),
                total_ise(m),
                total_ise(pid),
                settle_text(m)
            ),
        );
    }
    if let (Some(m), Some(pid)) = (get("pd"), get("pid")) {
        let e_pd = m.steady_error_mm.x.max(m.steady_error_mm.y);
        let e_pid = pid.steady_error_mm.x.max(pid.steady_error_mm.y);
        push(
            "pd",
            "a steady-state error that PID removes",
            e_pd > e_pid && !settles(m),
            format!(
                "steady-state error {e_pd:.1} mm vs PID {e_pid:.1} mm, {}",
                settle_text(m)
            ),
        );
    }
    if let Some(m) = get("pid") {
        push(
            "pid",
            "removes the steady-state error but overshoots",
            settles(m) && max_overshoot(m) > NO_OVERSHOOT_PCT,
            format!("{}, overshoot {:.1} %", settle_text(m), max_overshoot(m)),
        );
    }
    for name in ["lqr2", "lqr3"] {
        if let Some(m) = get(name) {
            let slower = match (avg_settling(m), mpc3.and_then(avg_settling)) {
                (Some(a), Some(b)) => a > b,
                _ => false,
            };
            push(
                name,
                "no overshoot, settles more slowly than MPC3",
                settles(m) && max_overshoot(m) < NO_OVERSHOOT_PCT && slower,
                format!(
                    "{}, overshoot {:.1} %, MPC3 {}",
                    settle_text(m),
                    max_overshoot(m),
                    mpc3.and_then(avg_settling)
                        .map_or("-".into(), |t| format!("{t:.2} s"))
                ),
            );
        }
    }
    if let (Some(m), Some(l2)) = (get("lqr1"), get("lqr2")) {
        push(
            "lqr1",
            "faster than LQR2/3 but with overshoot",
            max_overshoot(m) > max_overshoot(l2),
            format!(
                "overshoot {:.1} % vs LQR2 {:.1} %, {}",
                max_overshoot(m),
                max_overshoot(l2),
                settle_text(m)
            ),
        );
    }
    if let Some(m) = get("p") {
        push(
            "p",
            "cannot stabilise the ball: endless oscillation",
            !settles(m),
            settle_text(m),
        );
    }
    out
}

/// Where each verdict's claim is, what it measures and its threshold, argued from the text.
fn source(controller: &str) -> Option<(&'static str, &'static str, &'static str)> {
    Some(match controller {
        "mpc1" => (
            "§5, Fig. 3",
            "control effort Σ|Δu| (x + y) against MPC3's",
            "above MPC3's: λ = (0.35, 1.1) is smaller than MPC3's (0.8, 5), so its moves are larger",
        ),
        "mpc2" => (
            "§5, Fig. 4; Table 4",
            "stalls (≥ 1 s at rest outside the band), settling",
            "≥ 1 stall and no settling: the ball stops short or past \"for a few seconds\", \"the set position is never reached\"",
        ),
        "mpc3" => (
            "§5, Fig. 5; Tables 3, 4",
            "ISE sum against every other figure's, settling",
            "lowest ISE and settles on both axes: \"the MPC3 algorithm is the best one\"",
        ),
        "pi" => (
            "§5, Fig. 7; Tables 3, 4",
            "envelope ratio (last third / middle third of a hold), settling, ISE against PID's",
            "envelope < 1 on each oscillating axis, no settling, ISE above PID's: \"slowly fading huge oscillations\"",
        ),
        "pd" => (
            "§5, Fig. 8; Table 4",
            "steady-state error (mean |e|, last 2 s of each hold) against PID's, settling",
            "above PID's and no settling: \"the steady-state error is inevitable\"",
        ),
        "pid" => (
            "§5, Fig. 9; Table 4",
            "settling, overshoot (larger axis)",
            "settles on both axes, overshoot > 5 %: \"significant overshoot is present\"",
        ),
        "lqr2" | "lqr3" => (
            "§5, Figs. 11-12; Table 4",
            "settling, overshoot (larger axis), average settling against MPC3's",
            "settles, overshoot < 5 %, slower than MPC3: \"no overshoot\", \"approximately two times longer\"",
        ),
        "lqr1" => (
            "§5, Fig. 10",
            "overshoot (larger axis) against LQR2's",
            "above LQR2's: \"the LQR1 controller allows a shortening of that time, but overshoot appears\"",
        ),
        "p" => (
            "§5",
            "settling",
            "no axis settles: \"the ball oscillates endlessly\"",
        ),
        _ => return None,
    })
}

/// The verdicts as ledger entries: table-level claims, not signal claims.
pub fn entries(runs: &[(String, Metrics)]) -> Vec<Entry> {
    verdicts(runs)
        .into_iter()
        .filter_map(|v| {
            let (section, metric, threshold) = source(&v.controller)?;
            Some(Entry {
                section,
                controller: v.controller.to_uppercase(),
                claim: v.claim,
                metric,
                threshold,
                measured: v.measured,
                holds: v.holds,
                signal: false,
                runs: super::entry::FIGURES,
            })
        })
        .collect()
}
