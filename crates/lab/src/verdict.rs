//! Does the twin show the behaviour the paper describes for each figure (§5)? One short
//! verdict per controller, from the metrics of all the paper runs together (several claims
//! compare controllers).

use crate::metrics::Metrics;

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

fn total_ise(m: &Metrics) -> f64 {
    m.ise.x + m.ise.y
}

fn settles(m: &Metrics) -> bool {
    m.settling_s.x.is_some() && m.settling_s.y.is_some()
}

fn max_overshoot(m: &Metrics) -> f64 {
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
            settles(m) && max_overshoot(m) > 5.0,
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
                settles(m) && max_overshoot(m) < 5.0 && slower,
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
