//! Recorded trajectories: a run CSV in ballplate's own schema ([`ballplate_lab::trace::CSV_HEADER`]),
//! as `ballplate run --csv` writes it and a rig's logger would, compared sample by sample
//! with the twin's run of the same scene.
//!
//! The comparison uses the filtered panel position (what the rig's board measures), per axis
//! as a normalised mean squared error: Σ (twin − rig)² / Σ (rig − mean(rig))², so 0 is a
//! perfect match and 1 is no better than the recording's own mean. A period the twin does not
//! reach (its ball left the plate) counts with an error of half the plate's width, squared.
//! The objective's cost of a trajectory is not one run's NMSE but the NMSE of the plant's mean
//! run over the panel-noise seeds, estimated without bias ([`Recorded::cost`]).

use ballplate_lab::scene::Scene;
use ballplate_lab::trace::{CSV_HEADER, FAULT_COLUMN, TraceRow};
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

    /// The recording's finite samples of axis `n`, as (period, value).
    fn samples(&self, n: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.filtered
            .iter()
            .enumerate()
            .map(move |(k, p)| (k, p[n]))
            .filter(|(_, v)| v.is_finite())
    }

    /// Per axis, the recording's sum of squares about its mean: the NMSE's denominator. A
    /// recording that never moves still pins the twin to it (1 mm² of spread a sample).
    fn spread(&self) -> [f64; 2] {
        let mut out = [f64::INFINITY; 2];
        for (n, o) in out.iter_mut().enumerate() {
            let (count, sum) = self
                .samples(n)
                .fold((0usize, 0.0), |(c, s), (_, v)| (c + 1, s + v));
            if count == 0 {
                continue;
            }
            let mean = sum / count as f64;
            let ss: f64 = self.samples(n).map(|(_, v)| (v - mean).powi(2)).sum();
            *o = ss.max(count as f64 * 1e-6);
        }
        out
    }

    /// Normalised mean squared error of the twin's filtered positions against the recording,
    /// per axis (see the module text); `half_plate` (m) is the error of a period the twin did
    /// not reach.
    pub fn nmse(&self, trace: &[TraceRow], half_plate: [f64; 2]) -> [f64; 2] {
        let spread = self.spread();
        std::array::from_fn(|n| {
            let err: f64 = self
                .samples(n)
                .map(|(k, v)| match position(trace, k, n) {
                    Some(s) => (s - v).powi(2),
                    None => half_plate[n].powi(2),
                })
                .sum();
            err / spread[n]
        })
    }

    /// The squared difference of two twin runs over the recording's samples, normalised as
    /// [`Recorded::nmse`] is (by the recording's spread), per axis. A period that one run
    /// reached and the other did not counts half the plate's width.
    pub fn nmse_between(&self, a: &[TraceRow], b: &[TraceRow], half_plate: [f64; 2]) -> [f64; 2] {
        let spread = self.spread();
        std::array::from_fn(|n| {
            let err: f64 = self
                .samples(n)
                .map(|(k, _)| match (position(a, k, n), position(b, k, n)) {
                    (Some(p), Some(q)) => (p - q).powi(2),
                    (None, None) => 0.0,
                    _ => half_plate[n].powi(2),
                })
                .sum();
            err / spread[n]
        })
    }

    /// The cost of run `k` of `runs` (one plant, each on its own panel-noise seed) against the
    /// recording, and its NMSE: the mean over the axes of its NMSE less half the mean NMSE
    /// between it and the other runs.
    ///
    /// Why: the expected NMSE of one run is the squared distance of the plant's mean run from
    /// the recording plus the run's own spread across seeds, so a fit to it prefers plants
    /// whose runs vary less with the panel noise. Less half the mean squared distance between
    /// two runs (which is twice that spread), its expectation is the squared distance of the
    /// mean run alone: the energy score with squared distances. The mean over k of these
    /// costs estimates it without bias from K runs; with one run there is no other to take
    /// the spread from, and the cost is the NMSE.
    pub fn cost(&self, runs: &[&[TraceRow]], k: usize, half_plate: [f64; 2]) -> ([f64; 2], f64) {
        let err = self.nmse(runs[k], half_plate);
        let between: Vec<f64> = (0..runs.len())
            .filter(|&j| j != k)
            .map(|j| {
                let d = self.nmse_between(runs[k], runs[j], half_plate);
                0.5 * (d[0] + d[1])
            })
            .collect();
        let mean_between = if between.is_empty() {
            0.0
        } else {
            between.iter().sum::<f64>() / between.len() as f64
        };
        (err, 0.5 * (err[0] + err[1]) - 0.5 * mean_between)
    }
}

/// The filtered position of period `k` on axis `n`, when the run reached it and the panel saw
/// the ball.
fn position(trace: &[TraceRow], k: usize, n: usize) -> Option<f64> {
    trace
        .get(k)
        .map(|r| r.filtered_pos[n])
        .filter(|s| s.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_xoshiro::Xoshiro256PlusPlus;
    use rand_xoshiro::rand_core::{RngCore, SeedableRng};

    const PERIODS: usize = 400;
    const HALF: [f64; 2] = [0.1, 0.1];

    /// A run that follows 50 mm · sin t on both axes, shifted by `offset`, with uniform noise
    /// of standard deviation `sigma` from `rng` (m).
    fn run(offset: f64, sigma: f64, rng: &mut Xoshiro256PlusPlus) -> Vec<TraceRow> {
        (0..PERIODS)
            .map(|k| {
                let t = k as f64 * 0.05;
                let mut noise = || {
                    let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
                    (u - 0.5) * 12f64.sqrt() * sigma
                };
                let p = 0.05 * t.sin() + offset;
                TraceRow {
                    t,
                    filtered_pos: [p + noise(), p + noise()],
                    ..TraceRow::default()
                }
            })
            .collect()
    }

    fn mean_cost(rig: &Recorded, runs: &[Vec<TraceRow>]) -> (f64, f64) {
        let refs: Vec<&[TraceRow]> = runs.iter().map(Vec::as_slice).collect();
        let (mut nmse, mut cost) = (0.0, 0.0);
        for k in 0..refs.len() {
            let (e, c) = rig.cost(&refs, k, HALF);
            nmse += 0.5 * (e[0] + e[1]) / refs.len() as f64;
            cost += c / refs.len() as f64;
        }
        (nmse, cost)
    }

    #[test]
    fn the_cost_does_not_prefer_a_plant_whose_runs_vary_less() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        // The rig: the true plant's mean run with 5 mm of noise.
        let rig = Recorded::of_trace(&run(0.0, 0.005, &mut rng), PERIODS);
        // The true plant: the same mean run, its runs 8 mm apart from seed to seed. A wrong
        // plant: 6 mm off, with runs that never vary.
        let truth: Vec<Vec<TraceRow>> = (0..16).map(|_| run(0.0, 0.008, &mut rng)).collect();
        let wrong: Vec<Vec<TraceRow>> = (0..16).map(|_| run(0.006, 0.0, &mut rng)).collect();
        let (nmse_truth, cost_truth) = mean_cost(&rig, &truth);
        let (nmse_wrong, cost_wrong) = mean_cost(&rig, &wrong);
        // One run's NMSE adds the run's own spread (8² mm² against 6² mm² of bias): it prefers
        // the wrong plant. The cost does not.
        assert!(nmse_wrong < nmse_truth, "{nmse_wrong} vs {nmse_truth}");
        assert!(cost_truth < cost_wrong, "{cost_truth} vs {cost_wrong}");
        // What is left at the truth is the rig's own noise, (5 mm)² a sample over the
        // recording's spread. 16 × 400 samples of runs 8 mm apart estimate it within a
        // standard error of about 1 mm² a sample: a fifth (5 mm²) is five of them.
        let spread = rig.spread();
        let expected =
            0.5 * (PERIODS as f64 * 0.005f64.powi(2)) * (1.0 / spread[0] + 1.0 / spread[1]);
        assert!(
            (cost_truth - expected).abs() < 0.2 * expected,
            "{cost_truth} vs {expected}"
        );
    }

    #[test]
    fn with_one_run_the_cost_is_its_nmse() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let rig = Recorded::of_trace(&run(0.0, 0.002, &mut rng), PERIODS);
        let one = run(0.003, 0.004, &mut rng);
        let (e, c) = rig.cost(&[one.as_slice()], 0, HALF);
        assert_eq!(e, rig.nmse(&one, HALF));
        assert_eq!(c, 0.5 * (e[0] + e[1]));
        // A run that stops early pays half the plate a missing period.
        let short = &one[..PERIODS / 2];
        let e_short = rig.nmse(short, HALF);
        assert!(e_short[0] > 10.0 * e[0]);
    }
}
