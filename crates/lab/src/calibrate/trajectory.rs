//! Recorded trajectories: a run CSV in ballplate's own schema ([`crate::trace::CSV_HEADER`]),
//! as `ballplate run --csv` writes it and a rig's logger would, compared sample by sample
//! with the twin's run of the same scene.
//!
//! The comparison uses the filtered panel position (what the rig's board measures), per axis
//! as a normalised mean squared error: Σ (twin − rig)² / Σ (rig − mean(rig))², so 0 is a
//! perfect match and 1 is no better than the recording's own mean. The objective takes the
//! mean of the two axes. A period the twin does not reach (its ball left the plate) counts
//! with an error of half the plate's width, squared.

use crate::scene::Scene;
use crate::trace::{CSV_HEADER, FAULT_COLUMN, TraceRow};
use std::path::Path;

/// The columns a recorded trajectory needs, read off one CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct Recorded {
    /// Time of each row, s.
    pub t: Vec<f64>,
    /// Set-point [x, y], m (NaN where the log leaves it empty).
    pub setpoint: Vec<[f64; 2]>,
    /// Filtered panel position [x, y], m (NaN where empty).
    pub filtered: Vec<[f64; 2]>,
}

fn column(name: &str) -> usize {
    CSV_HEADER
        .split(',')
        .position(|c| c == name)
        .unwrap_or(usize::MAX)
}

/// Reads a run CSV. The header must be the run schema's, every line must have its number of
/// fields, and every field must be empty or a number.
pub fn read_csv(path: &Path) -> Result<Recorded, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read the CSV: {e}"))?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("");
    // Logs written before the fault and flag columns existed end at `ball_world_z_m`; their
    // columns are the same, so they read as they are.
    let header = header.trim_end();
    let before_faults = CSV_HEADER
        .split_once(",fault,")
        .map_or(CSV_HEADER, |(head, _)| head);
    if header != CSV_HEADER && header != before_faults {
        return Err(format!(
            "the header is not ballplate's run CSV schema (expected {} columns starting t_s,x_sp_mm,…; got {:?})",
            CSV_HEADER.split(',').count(),
            header.chars().take(60).collect::<String>()
        ));
    }
    let n = header.split(',').count();
    let (ct, cx, cy) = (column("t_s"), column("x_sp_mm"), column("y_sp_mm"));
    let (fx, fy) = (column("x_filtered_mm"), column("y_filtered_mm"));
    let mut rec = Recorded {
        t: Vec::new(),
        setpoint: Vec::new(),
        filtered: Vec::new(),
    };
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != n {
            return Err(format!(
                "line {}: {} fields, the schema has {n}",
                i + 2,
                fields.len()
            ));
        }
        let num = |c: usize| -> Result<f64, String> {
            let f = fields[c].trim();
            if f.is_empty() {
                return Ok(f64::NAN);
            }
            f.parse::<f64>()
                .map_err(|_| format!("line {}: field {c} is not a number: {f:?}", i + 2))
        };
        let text_column = column(FAULT_COLUMN);
        for c in (0..n).filter(|&c| c != text_column) {
            num(c)?;
        }
        let t = num(ct)?;
        if !t.is_finite() {
            return Err(format!("line {}: t_s must be a number", i + 2));
        }
        rec.t.push(t);
        rec.setpoint.push([num(cx)? * 1e-3, num(cy)? * 1e-3]);
        rec.filtered.push([num(fx)? * 1e-3, num(fy)? * 1e-3]);
    }
    if rec.t.len() < 2 {
        return Err("holds fewer than two samples".into());
    }
    Ok(rec)
}

impl Recorded {
    /// Checks that the recording is a run of `scene`: one sample per control period `ts`
    /// from 0, no longer than the scene, and the scene's set-points where the log has them.
    pub fn check_against(&self, scene: &Scene, ts: f64) -> Result<(), String> {
        for (k, (&t, sp)) in self.t.iter().zip(&self.setpoint).enumerate() {
            if (t - k as f64 * ts).abs() > 1e-6 {
                return Err(format!(
                    "sample {k} is at t = {t} s; a run of this scene has one sample every {ts} s from 0"
                ));
            }
            let want = scene.setpoints.at(t);
            for n in 0..2 {
                if sp[n].is_finite() && (sp[n] - want[n]).abs() > 1e-6 {
                    return Err(format!(
                        "at t = {t} s the recorded set-point is {} mm; the scene says {} mm",
                        sp[n] * 1e3,
                        want[n] * 1e3
                    ));
                }
            }
        }
        let periods = (scene.duration_s / ts).round() as usize;
        if self.t.len() > periods {
            return Err(format!(
                "{} samples, more than the scene's {periods} periods",
                self.t.len()
            ));
        }
        Ok(())
    }

    /// The first `len` periods of a twin's run, as the rig would have logged them (the
    /// filtered positions; NaN where the panel saw nothing).
    pub fn of_trace(trace: &[TraceRow], len: usize) -> Recorded {
        let rows = &trace[..len.min(trace.len())];
        Recorded {
            t: rows.iter().map(|r| r.t).collect(),
            setpoint: rows.iter().map(|r| r.setpoint).collect(),
            filtered: rows.iter().map(|r| r.filtered_pos).collect(),
        }
    }

    /// Normalised mean squared error of the twin's filtered positions against the recording,
    /// per axis (see the module text); `half_plate` (m) is the error of a period the twin did
    /// not reach.
    pub fn nmse(&self, trace: &[TraceRow], half_plate: [f64; 2]) -> [f64; 2] {
        let mut out = [0.0; 2];
        for n in 0..2 {
            let obs: Vec<(usize, f64)> = self
                .filtered
                .iter()
                .enumerate()
                .map(|(k, p)| (k, p[n]))
                .filter(|(_, v)| v.is_finite())
                .collect();
            if obs.is_empty() {
                continue;
            }
            let mean = obs.iter().map(|(_, v)| v).sum::<f64>() / obs.len() as f64;
            let spread: f64 = obs.iter().map(|(_, v)| (v - mean).powi(2)).sum();
            let err: f64 = obs
                .iter()
                .map(|&(k, v)| match trace.get(k).map(|r| r.filtered_pos[n]) {
                    Some(s) if s.is_finite() => (s - v).powi(2),
                    _ => half_plate[n].powi(2),
                })
                .sum();
            // A recording that never moves still pins the twin to it (1 mm² of spread).
            out[n] = err / spread.max(obs.len() as f64 * 1e-6);
        }
        out
    }
}
