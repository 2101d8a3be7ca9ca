//! One run of a comparison: which law on which rig with which seed, how it ended and the
//! metrics a verdict weighs (`crate::metrics`, as `run --json` prints them), as a CSV row and
//! as the JSON line its journal keeps.

use crate::run_result::{End, RunResult};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// One run's row.
#[derive(Clone, Debug, PartialEq, Serialize)]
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
    /// ISE of x and y, cm²·sample (as `run --json`'s `ise`).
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

/// A row as the journal keeps it ([`Row::to_journal`]).
#[derive(Deserialize, Serialize)]
struct Journaled {
    index: usize,
    law: usize,
    rig: usize,
    model: String,
    draw: usize,
    seed: u64,
    end: String,
    numbers: Vec<Option<String>>,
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

    /// The row as its journal line keeps it: the numbers as text, which reads back to the
    /// same bits (serde_json's own reading of a float may miss by an ulp, and a resumed
    /// comparison must write the files an uninterrupted one does).
    pub fn to_journal(&self) -> String {
        let numbers: Vec<Option<String>> = self
            .numbers()
            .iter()
            .map(|v| v.map(|v| v.to_string()))
            .collect();
        let j = Journaled {
            index: self.index,
            law: self.law,
            rig: self.rig,
            model: self.model.clone(),
            draw: self.draw,
            seed: self.seed,
            end: self.end.clone(),
            numbers,
        };
        serde_json::to_string(&j).unwrap_or_default()
    }

    /// The row of a journal line ([`Row::to_journal`]); `None` for a line of another shape.
    pub fn from_journal(text: &str) -> Option<Row> {
        let j: Journaled = serde_json::from_str(text).ok()?;
        let n: Vec<Option<f64>> = j
            .numbers
            .iter()
            .map(|v| v.as_ref().map(|v| v.parse::<f64>()).transpose())
            .collect::<Result<_, _>>()
            .ok()?;
        let [a, b, c, d, e, f, g, h, i, k] = n[..] else {
            return None;
        };
        let num = |v: Option<f64>| v.unwrap_or(0.0);
        Some(Row {
            index: j.index,
            law: j.law,
            rig: j.rig,
            model: j.model,
            draw: j.draw,
            seed: j.seed,
            end: j.end,
            ise: [num(a), num(b)],
            settling_s: [c, d],
            overshoot_pct: [num(e), num(f)],
            settled_rms_du_deg: [g, h],
            effort_deg: [num(i), num(k)],
        })
    }

    fn numbers(&self) -> [Option<f64>; 10] {
        [
            Some(self.ise[0]),
            Some(self.ise[1]),
            self.settling_s[0],
            self.settling_s[1],
            Some(self.overshoot_pct[0]),
            Some(self.overshoot_pct[1]),
            self.settled_rms_du_deg[0],
            self.settled_rms_du_deg[1],
            Some(self.effort_deg[0]),
            Some(self.effort_deg[1]),
        ]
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
        let _ = write!(s, ",{}", self.ise[0] + self.ise[1]);
        for v in self.numbers() {
            let _ = write!(s, ",{}", v.map_or(String::new(), |v| v.to_string()));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_journal_line_reads_back_to_the_same_bits() {
        let row = Row {
            index: 3,
            law: 1,
            rig: 2,
            model: "m".into(),
            draw: 0,
            seed: 7,
            end: "completed".into(),
            // 94.48841070463189 is one that serde_json reads an ulp off.
            ise: [94.48841070463189, 0.1 + 0.2],
            settling_s: [Some(2.150000032037497), None],
            overshoot_pct: [1e-300, 5.0],
            settled_rms_du_deg: [None, Some(1.2233724199348925)],
            effort_deg: [f64::MIN_POSITIVE, 3.0],
        };
        assert_eq!(Row::from_journal(&row.to_journal()), Some(row));
        assert_eq!(Row::from_journal("{}"), None);
    }
}
