//! One run of a comparison: which law on which rig with which seed, how it ended and the
//! metrics a verdict weighs (`crate::metrics`, as `run --json` prints them), as a CSV row and
//! as the JSON line its journal keeps.

use crate::run_result::{End, RunResult};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// One run's row.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
pub struct Row {
    /// The run's position among all runs of the comparison.
    pub index: usize,
    /// The law's position among the laws.
    pub law: usize,
    /// The rig's position in the set's rigs.
    pub rig: usize,
    /// The rig's model.
    pub model: String,
    /// The rig's draw within its model.
    pub draw: usize,
    /// The panel-noise seed.
    pub seed: u64,
    /// How the run ended (`completed`, a plant end, or `error`).
    pub end: String,
    /// ISE of x and y, mm²·s (as `run --json`'s `ise`).
    pub ise: [f64; 2],
    /// Mean settling time of x and y, s (`None`: does not settle).
    pub settling_s: [Option<f64>; 2],
    /// Overshoot of x and y, %.
    pub overshoot_pct: [f64; 2],
    /// RMS move once settled of x and y, °.
    pub settled_rms_du_deg: [Option<f64>; 2],
    /// Control effort of x and y, °.
    pub effort_deg: [f64; 2],
}

/// The CSV header of [`Row::csv`].
pub const HEADER: &str = "index,law,spec,rig,model,draw,seed,end,ise,ise_x,ise_y,settling_x_avg_s,settling_y_avg_s,overshoot_x_pct,overshoot_y_pct,settled_rms_du_x_deg,settled_rms_du_y_deg,effort_x_deg,effort_y_deg";

impl Row {
    /// The row of a finished run (`Err`: it could not run; its metrics are empty).
    pub fn new(
        index: usize,
        (law, rig, model, draw, seed): (usize, usize, &str, usize, u64),
        r: &Result<RunResult, String>,
    ) -> Row {
        let mut row = Row {
            index,
            law,
            rig,
            model: model.to_string(),
            draw,
            seed,
            end: "error".into(),
            ise: [0.0; 2],
            settling_s: [None; 2],
            overshoot_pct: [0.0; 2],
            settled_rms_du_deg: [None; 2],
            effort_deg: [0.0; 2],
        };
        if let Ok(r) = r {
            let m = &r.metrics;
            row.end = r.end.as_str().to_string();
            row.ise = [m.ise.x, m.ise.y];
            row.settling_s = [m.settling_s.x.map(|s| s.avg), m.settling_s.y.map(|s| s.avg)];
            row.overshoot_pct = [m.overshoot_pct.x, m.overshoot_pct.y];
            row.settled_rms_du_deg = [m.settled_rms_du_deg.x, m.settled_rms_du_deg.y];
            row.effort_deg = [m.control_effort_deg.x, m.control_effort_deg.y];
        }
        row
    }

    /// The run reached the scene's duration: only then do its numbers compare with others'.
    pub fn completed(&self) -> bool {
        self.end == End::Completed.as_str()
    }

    /// ISE of both axes, the number a verdict compares (`None` for a run that did not
    /// complete).
    pub fn ise_sum(&self) -> Option<f64> {
        self.completed().then(|| self.ise[0] + self.ise[1])
    }

    /// The CSV row (no newline); `spec` is the law's text. Metrics of a run that did not
    /// complete are left empty.
    pub fn csv(&self, spec: &str) -> String {
        let mut s = format!(
            "{},{},\"{}\",{},{},{},{},{}",
            self.index,
            self.law,
            spec.replace('"', "\"\""),
            self.rig,
            self.model,
            self.draw,
            self.seed,
            self.end
        );
        if !self.completed() {
            s.push_str(&",".repeat(11));
            return s;
        }
        let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
        let _ = write!(
            s,
            ",{},{},{},{},{},{},{},{},{},{},{}",
            self.ise[0] + self.ise[1],
            self.ise[0],
            self.ise[1],
            opt(self.settling_s[0]),
            opt(self.settling_s[1]),
            self.overshoot_pct[0],
            self.overshoot_pct[1],
            opt(self.settled_rms_du_deg[0]),
            opt(self.settled_rms_du_deg[1]),
            self.effort_deg[0],
            self.effort_deg[1]
        );
        s
    }
}
