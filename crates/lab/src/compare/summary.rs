//! Each law's numbers over the whole set: the weighted share of runs that complete and that
//! settle, and the weighted means over the completed runs of ISE, settling, overshoot, the
//! settled moves and the effort.

use super::rig_set::Rig;
use super::row::Row;
use serde::Serialize;

/// One law over the set.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LawSummary {
    /// The law's position.
    pub law: usize,
    /// The law as written.
    pub spec: String,
    /// Weighted share of its runs that complete.
    pub completed: f64,
    /// Weighted share of its runs that settle on both axes.
    pub settled: f64,
    /// Weighted mean ISE (x + y) of the completed runs, cm²·sample.
    pub ise: Option<f64>,
    /// Weighted mean settling time (mean of the axes) of the runs that settle on both, s.
    pub settling_s: Option<f64>,
    /// Weighted mean overshoot (mean of the axes), %.
    pub overshoot_pct: Option<f64>,
    /// Weighted mean settled RMS move (mean of the axes) where both settle, °.
    pub settled_rms_du_deg: Option<f64>,
    /// Weighted mean control effort (x + y), °.
    pub effort_deg: Option<f64>,
}

fn mean(pairs: impl Iterator<Item = (Option<f64>, f64)>) -> Option<f64> {
    let (mut sum, mut total) = (0.0, 0.0);
    for (v, w) in pairs {
        if let Some(v) = v {
            sum += v * w;
            total += w;
        }
    }
    (total > 0.0).then(|| sum / total)
}

fn both(v: [Option<f64>; 2]) -> Option<f64> {
    Some(0.5 * (v[0]? + v[1]?))
}

/// Law `law`'s summary; `runs` are its rows with their rigs' weights over the seeds.
pub fn summary(law: usize, spec: &str, runs: &[(&Row, &Rig)], seeds: usize) -> LawSummary {
    let w = |rig: &Rig| rig.weight / seeds as f64;
    let done = || runs.iter().filter(|(r, _)| r.completed());
    let total: f64 = runs.iter().map(|(_, g)| w(g)).sum();
    let share = |f: &dyn Fn(&Row) -> bool| {
        // From +0: an empty sum of floats is -0.
        let won: f64 = 0.0
            + runs
                .iter()
                .filter(|(r, _)| f(r))
                .map(|(_, g)| w(g))
                .sum::<f64>();
        if total > 0.0 { won / total } else { 0.0 }
    };
    LawSummary {
        law,
        spec: spec.to_string(),
        completed: share(&|r| r.completed()),
        settled: share(&|r| r.completed() && both(r.settling_s).is_some()),
        ise: mean(done().map(|(r, g)| (r.ise_sum(), w(g)))),
        settling_s: mean(done().map(|(r, g)| (both(r.settling_s), w(g)))),
        overshoot_pct: mean(
            done().map(|(r, g)| (Some(0.5 * (r.overshoot_pct[0] + r.overshoot_pct[1])), w(g))),
        ),
        settled_rms_du_deg: mean(done().map(|(r, g)| (both(r.settled_rms_du_deg), w(g)))),
        effort_deg: mean(done().map(|(r, g)| (Some(r.effort_deg[0] + r.effort_deg[1]), w(g)))),
    }
}
