//! The next experiment (`ballplate calibrate FILE --suggest`): which of the file's candidate
//! experiments (`[[candidate]]`, scenes not yet run on the rig) would shrink the widest
//! interval most.
//!
//! For the parameter with the widest interval, each candidate scene runs on the plausible
//! values of that parameter (its accepted profile values, the others at the fit) and on the
//! fit, each on the intervals' K seeds. The fit's run on seed p stands in for the rig's run of
//! the candidate (a pseudo-rig, as for the intervals): scored against the other seeds' runs of
//! every plausible value (the objective's trajectory cost), a value stays plausible when its
//! rise stays within the threshold that noise gives at the truth. The width those values span,
//! as a share of the bounds and averaged over the pseudo-rigs, is what the interval would
//! shrink to with that run's data alone; the smaller, the better the experiment.

use super::file::{Calibration, SceneSource, fit_overrides};
use super::interval::{self, Interval};
use super::trajectory::Recorded;
use ballplate_lab::overrides;
use ballplate_lab::runner;
use ballplate_lab::trace::TraceRow;
use rayon::prelude::*;
use serde::Serialize;

/// One candidate experiment, judged.
#[derive(Clone, Debug, Serialize)]
pub struct Suggestion {
    /// The candidate's scene (path as the file gives it, resolved).
    pub scene: String,
    /// The parameter whose interval it would shrink (the widest).
    pub parameter: String,
    /// The interval's width today, as a share of the bounds.
    pub width_now: f64,
    /// The width the candidate's run alone would leave, averaged over the pseudo-rigs.
    pub width_after: f64,
}

/// The candidates of `cal`, best first, for the widest of `intervals` around `values`.
pub fn suggest(
    cal: &Calibration,
    values: &[f64],
    intervals: &[Interval],
) -> Result<Vec<Suggestion>, String> {
    let Some((i, widest)) = intervals
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.width.total_cmp(&b.1.width))
    else {
        return Ok(Vec::new());
    };
    let f = &cal.fit[i];
    let plausible: Vec<f64> = widest
        .profile
        .iter()
        .filter(|(_, rise)| *rise <= widest.threshold)
        .map(|(v, _)| *v)
        .collect();
    let k = interval::seeds(cal);
    let mut out = cal
        .candidates
        .par_iter()
        .map(|c| {
            let runs = |v: f64| -> Result<Vec<Vec<TraceRow>>, String> {
                let mut x = values.to_vec();
                x[i] = v;
                candidate_runs(cal, c, &x, k)
            };
            let at_fit = runs(values[i])?;
            let others: Vec<(f64, Vec<Vec<TraceRow>>)> = plausible
                .iter()
                .map(|&v| runs(v).map(|r| (v, r)))
                .collect::<Result<_, _>>()?;
            let scene = &c.scene;
            let half = [
                0.5 * scene.plant.plate.width_m,
                0.5 * scene.plant.plate.height_m,
            ];
            let periods = at_fit[0].len();
            // Per pseudo-rig p: the cost of each plausible value and of the fit.
            let costs: Vec<(Vec<f64>, f64)> = (0..k)
                .map(|p| {
                    let rig = Recorded::of_trace(&at_fit[p], periods);
                    let cost = |traces: &[Vec<TraceRow>]| {
                        let among: Vec<&[TraceRow]> = (0..k)
                            .filter(|&q| q != p)
                            .map(|q| traces[q].as_slice())
                            .collect();
                        (0..among.len())
                            .map(|q| rig.cost(&among, q, half).1)
                            .sum::<f64>()
                            / among.len().max(1) as f64
                    };
                    (others.iter().map(|(_, t)| cost(t)).collect(), cost(&at_fit))
                })
                .collect();
            let min_of = |c: &(Vec<f64>, f64)| c.0.iter().copied().fold(c.1, f64::min);
            let rises_at_truth: Vec<f64> = costs.iter().map(|c| c.1 - min_of(c)).collect();
            let threshold = interval::quantile(&rises_at_truth, interval::LEVEL);
            let width_after = costs
                .iter()
                .map(|c| {
                    let min = min_of(c);
                    let kept: Vec<f64> = others
                        .iter()
                        .zip(&c.0)
                        .filter(|(_, j)| **j - min <= threshold)
                        .map(|((v, _), _)| *v)
                        .chain(std::iter::once(values[i]))
                        .collect();
                    let lo = kept.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = kept.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    (hi - lo) / f.range()
                })
                .sum::<f64>()
                / k as f64;
            Ok(Suggestion {
                scene: c.path.display().to_string(),
                parameter: widest.key.clone(),
                width_now: widest.width,
                width_after,
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    out.sort_by(|a, b| a.width_after.total_cmp(&b.width_after));
    Ok(out)
}

/// The candidate's runs on the plant `x`, on `k` seeds (its own seed + k).
fn candidate_runs(
    cal: &Calibration,
    c: &SceneSource,
    x: &[f64],
    k: usize,
) -> Result<Vec<Vec<TraceRow>>, String> {
    let mut o = cal.base.clone();
    o.extend(fit_overrides(&cal.fit, x));
    let scene = overrides::parse_scene(&c.text, &c.path, &o).map_err(|e| e.0)?;
    (0..k)
        .map(|q| {
            runner::run(&scene, Some(scene.seed.wrapping_add(q as u64)))
                .map(|r| r.trace)
                .map_err(|e| format!("{}: {e}", scene.name))
        })
        .collect()
}
