//! 90 % intervals of the fitted parameters: a profile of the noise-aware objective across
//! each parameter's bounds, judged against what the rig's own noise does at the truth.
//!
//! For parameter i, J(v) is measured across its bounds on a grid of [`GRID`] values and at the
//! fit (the other parameters at the fit), each on the same K seeds ([`seeds`]). The grid is
//! run coarse first, in [`LEVELS`]: values a third of the bounds apart (both bounds among
//! them), then a sixth, then a twelfth, each finer level only between two neighbours of the
//! profile that the threshold judges differently, one accepted and one rejected, since only
//! there can a finer step move an end of the interval. A profile that is flat across the
//! bounds (a parameter the data leaves open) so costs 4 values, not 13. Where the rise
//! J(v) − min J stays within what noise alone gives, v is as plausible as the fit. The minimum
//! is over every candidate evaluated (every parameter's grid and the fit), as the fit is the
//! best plant in all the parameters at once.
//!
//! What noise alone gives comes from pseudo-rigs: the fit's own run on seed p stands in for a
//! rig whose truth is the fit, and every candidate is scored against it on the other seeds'
//! runs. Its rise at its own truth, r_p = J_p(fit) − min J_p over the same candidates, is what
//! a rig of this noise shows at its true value. The threshold is the 90 % quantile of r_p over
//! the seeds — with fewer than ten seeds the largest of them, which errs wide. This is a
//! likelihood-ratio style confidence set whose statistic's null distribution is estimated by a
//! parametric bootstrap at the fit. Taking the minimum over all the parameters' candidates,
//! not over one parameter's, is the joint statistic (as a χ² with d degrees of freedom against
//! one): more candidates find more of the noise to fit, so the threshold, and the interval,
//! grow with the number of parameters fitted together. In the coverage study
//! (`bench/README.md`, two parameters) 26 of 40 intervals held the truth with one parameter's
//! minimum and the trajectory cost of before (which favoured plants whose runs vary less), 39
//! of 40 with the new cost alone, and 40 of 40 with the joint minimum too, at a third more
//! width: kept, since the slice's minimum understates a fit's freedom more the more
//! parameters it has.
//!
//! When the twin cannot reproduce the observations (the objective at the fit is well above
//! what noise alone leaves at the truth, the pseudo-rigs' J_p(fit)), the misfit, not the
//! noise, sets how fast J rises: the threshold is scaled by J(fit) / mean_p J_p(fit) when
//! that exceeds 1 — as a least-squares profile interval takes its variance from the residuals
//! of the fit rather than from an assumed noise level.
//! Holding the others at the fit (a slice, not a re-fit) makes it narrower where parameters
//! trade off against each other; the coverage study under `bench/` measures how often the
//! intervals hold the truth.
//!
//! The interval spans the accepted grid values and reaches out to the first rejected value on
//! each side (or the bound). The profile is known only at the grid: where between an accepted
//! and a rejected value it crosses the threshold is not, and interpolating it linearly put the
//! end too close to the fit for a convex rise — the coverage study (`bench/README.md`) found
//! such intervals, often of zero width, holding the truth for only 3 of 10 parameters. So an
//! interval is at least one grid step (1/12 of the bounds) wide on each side that is not a
//! bound, and *pinned* (narrower than [`PINNED_WIDTH`]) means that the profile rejects the
//! grid values next to the accepted ones.
//!
//! The accepted values of every parameter (with the fit), each on its K seeds, are the
//! *plausible runs*; what they measure for each target is the prediction ([`Prediction`]): the
//! range of a number, the share of runs on which a flag holds. For a held-out target that is
//! what the calibration predicts, with its spread.

use super::file::{Calibration, Observed};
use super::journal::{IntervalScores, Journal};
use super::metric::Measured;
use super::objective::{self, Rig, Sims};
use rayon::prelude::*;
use serde::Serialize;

/// Confidence level of the intervals.
pub const LEVEL: f64 = 0.9;

/// Values of each parameter at which the objective is profiled (evenly over its bounds): 13,
/// so that an interval of the fit and its two rejected neighbours (2/12 of the bounds) is
/// narrower than [`PINNED_WIDTH`].
pub const GRID: usize = 13;

/// The profile's levels, as steps on the grid: values a third of the bounds apart first (both
/// bounds among them), then a sixth and a twelfth apart, each only where the level before
/// changes its verdict.
pub const LEVELS: [usize; 3] = [4, 2, 1];

/// Fewest panel-noise seeds the intervals use: pseudo-rigs need other seeds to be scored on.
pub const MIN_SEEDS: usize = 4;

/// An interval narrower than this share of a parameter's bounds counts as pinned.
pub const PINNED_WIDTH: f64 = 0.2;

/// The seeds the intervals run on: the objective's, at least [`MIN_SEEDS`].
pub fn seeds(cal: &Calibration) -> usize {
    cal.seeds.max(MIN_SEEDS)
}

/// Candidate plants the intervals evaluate at most (each on [`seeds`] seeds): the grid of
/// every parameter and the fit. The coarsest level is always run; the finer ones only where
/// the profile changes its verdict.
pub fn planned_evaluations(cal: &Calibration) -> usize {
    GRID * cal.fit.len() + 1
}

/// One parameter's interval.
#[derive(Clone, Debug, Serialize)]
pub struct Interval {
    /// The parameter's name in the report.
    pub key: String,
    /// Lower end of the 90 % interval, in the parameter's unit.
    pub lo: f64,
    /// Upper end of the 90 % interval.
    pub hi: f64,
    /// Its width as a share of the parameter's bounds.
    pub width: f64,
    /// The rise of the objective accepted: what noise alone gives at the truth, times
    /// [`Interval::misfit`].
    pub threshold: f64,
    /// J at the fit over what noise alone leaves at the truth, at least 1: how far the twin
    /// is from reproducing the observations.
    pub misfit: f64,
    /// Narrower than [`PINNED_WIDTH`] of the bounds.
    pub pinned: bool,
    /// The profile: (value, rise of the objective over its minimum over every candidate
    /// evaluated, all parameters' grids and the fit).
    pub profile: Vec<(f64, f64)>,
}

/// What the plausible runs predict for one target.
#[derive(Clone, Debug, Serialize)]
pub struct Prediction {
    /// A number: its smallest and largest value over the plausible runs that give it.
    pub range: Option<[f64; 2]>,
    /// A number: the share of plausible runs that cannot give it (a settling time of a run
    /// that never settles).
    pub undefined: f64,
    /// A flag: the share of plausible runs on which it holds.
    pub share_true: Option<f64>,
    /// The observation is among what the plausible runs predict: a number within the range
    /// of the runs that give it; a flag whose observed value at least 1 − [`LEVEL`] of the
    /// runs show. `None` for a scene
    /// not run on the rig (`[[prediction]]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub holds_observed: Option<bool>,
    /// Plausible runs behind the prediction (plants × seeds).
    pub runs: usize,
}

impl Prediction {
    /// What `measured` (one metric over the plausible runs) predicts, and whether `observed`,
    /// when there is an observation, is inside.
    pub fn of(measured: &[Measured], observed: Option<Observed>) -> Prediction {
        let n = measured.len().max(1) as f64;
        let tail = 1.0 - LEVEL;
        let numbers: Vec<f64> = measured
            .iter()
            .filter_map(|m| match m {
                Measured::Number(v) => *v,
                Measured::Flag(_) => None,
            })
            .collect();
        let flags: Vec<bool> = measured
            .iter()
            .filter_map(|m| match m {
                Measured::Flag(b) => Some(*b),
                Measured::Number(_) => None,
            })
            .collect();
        let undefined = measured
            .iter()
            .filter(|m| matches!(m, Measured::Number(None)))
            .count() as f64
            / n;
        let range = (!numbers.is_empty()).then(|| {
            [
                numbers.iter().copied().fold(f64::INFINITY, f64::min),
                numbers.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            ]
        });
        let share_true = (!flags.is_empty())
            .then(|| flags.iter().filter(|b| **b).count() as f64 / flags.len() as f64);
        let holds_observed = observed.map(|o| match (o, range, share_true) {
            (Observed::Flag(b), _, Some(s)) => (if b { s } else { 1.0 - s }) >= tail - 1e-12,
            (Observed::Number(o), Some([lo, hi]), _) => lo <= o && o <= hi,
            _ => false,
        });
        Prediction {
            range,
            undefined,
            share_true,
            holds_observed,
            runs: measured.len(),
        }
    }
}

/// What the intervals found around the fitted `values`.
pub struct Assessment {
    /// One per fitted parameter, in the file's order.
    pub intervals: Vec<Interval>,
    /// What the plausible runs predict for every target, in the file's order.
    pub predictions: Vec<Prediction>,
    /// The plausible plants (the fitted values, then every accepted profile value with the
    /// others at the fit), each as the values of the file's `[[fit]]`.
    pub plausible: Vec<Vec<f64>>,
    /// Candidate plants evaluated (each on [`seeds`] seeds): the fit and the profiles' values.
    pub evaluations: usize,
    /// The objective at the fit on the intervals' seeds.
    pub objective_at_fit: f64,
}

/// The intervals of every fitted parameter around the fitted `values`, whose runs on the
/// intervals' [`seeds`] are `fit` (they stand in for the pseudo-rigs), what the plausible runs
/// predict for every target, and the plausible plants. What each plant's runs score is read
/// from `journal` when it holds it, and kept there when it is computed.
pub fn intervals(
    cal: &Calibration,
    values: &[f64],
    fit: &Sims,
    names: &[String],
    tick: &super::Tick<'_>,
    journal: &Journal,
) -> Result<Assessment, String> {
    let k = seeds(cal);
    let grid_value = |i: usize, g: usize| cal.fit[i].at_fraction(g as f64 / (GRID - 1) as f64);
    let scored = |x: &[f64]| -> Result<IntervalScores, String> {
        tick()?;
        if let Some(s) = journal.interval_scores(x) {
            return Ok(s);
        }
        let s = if x == values {
            scores(cal, fit, fit, k)
        } else {
            scores(cal, &objective::simulate(cal, x, k)?, fit, k)
        };
        journal.keep_interval_scores(x, &s)?;
        Ok(s)
    };
    let at_fit_scores = scored(values)?;
    let profile_runs = |points: &[(usize, usize)]| -> Result<Vec<IntervalScores>, String> {
        points
            .par_iter()
            .map(|&(i, g)| {
                let mut x = values.to_vec();
                x[i] = grid_value(i, g);
                scored(&x)
            })
            .collect()
    };
    // The coarsest level first (a third of the bounds apart), then at each finer level the grid
    // values between neighbours of the profile that the threshold judges differently (one
    // accepted, one rejected): only there does a finer step move an end.
    let mut points: Vec<(usize, usize)> = (0..cal.fit.len())
        .flat_map(|i| (0..GRID).step_by(LEVELS[0]).map(move |g| (i, g)))
        .collect();
    let mut grid = profile_runs(&points)?;
    for &step in &LEVELS[1..] {
        let now = judge(&grid, &at_fit_scores, k);
        let accepted = |c: usize| now.rig[c] - now.min <= now.threshold;
        let refine: Vec<(usize, usize)> = (0..cal.fit.len())
            .flat_map(|i| {
                let profile = profile_of(i, &points, values[i], grid_value, grid.len());
                let done = &points;
                profile
                    .windows(2)
                    .filter(|w| accepted(w[0].1) != accepted(w[1].1))
                    .flat_map(|w| {
                        (0..GRID)
                            .step_by(step)
                            .filter(move |&g| {
                                let v = grid_value(i, g);
                                w[0].0 < v && v < w[1].0 && !done.contains(&(i, g))
                            })
                            .map(move |g| (i, g))
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        grid.extend(profile_runs(&refine)?);
        points.extend(refine);
    }
    let Judged {
        rig,
        min,
        threshold,
        misfit,
    } = judge(&grid, &at_fit_scores, k);
    let fit_index = grid.len();
    let candidates: Vec<&IntervalScores> =
        grid.iter().chain(std::iter::once(&at_fit_scores)).collect();
    // Indices into `candidates`, the fit first.
    let mut plausible: Vec<usize> = vec![fit_index];
    let intervals = cal
        .fit
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let profile = profile_of(i, &points, values[i], grid_value, fit_index);
            let rise: Vec<f64> = profile.iter().map(|(_, c)| rig[*c] - min).collect();
            let values: Vec<f64> = profile.iter().map(|(v, _)| *v).collect();
            let (lo, hi) = accepted_span(&values, &rise, threshold);
            let width = (hi - lo) / f.range();
            plausible.extend(
                profile
                    .iter()
                    .zip(&rise)
                    .filter(|((_, c), r)| **r <= threshold && *c != fit_index)
                    .map(|((_, c), _)| *c),
            );
            Interval {
                key: names[i].clone(),
                lo,
                hi,
                width,
                threshold,
                misfit,
                pinned: width < PINNED_WIDTH,
                profile: values.into_iter().zip(rise).collect(),
            }
        })
        .collect();
    let predictions = cal
        .targets
        .iter()
        .enumerate()
        .map(|(t, target)| {
            let measured: Vec<Measured> = plausible
                .iter()
                .flat_map(|&c| candidates[c].measured[t].iter().copied())
                .collect();
            Prediction::of(&measured, Some(target.observed))
        })
        .collect();
    let plausible = plausible
        .iter()
        .map(|&c| {
            let mut x = values.to_vec();
            if c != fit_index {
                let (i, g) = points[c];
                x[i] = grid_value(i, g);
            }
            x
        })
        .collect();
    Ok(Assessment {
        intervals,
        predictions,
        plausible,
        evaluations: candidates.len(),
        objective_at_fit: at_fit_scores.rig,
    })
}

/// What the intervals read off a plant's runs `s` on the `k` seeds: its objective against the
/// rig, against each pseudo-rig (the fit's runs `fit` on seed p, scored on the other seeds),
/// and every target as measured on every seed.
fn scores(cal: &Calibration, s: &Sims, fit: &Sims, k: usize) -> IntervalScores {
    IntervalScores {
        rig: objective::objective_over(cal, s, 0..k, Rig::File),
        pseudo: (0..k)
            .into_par_iter()
            .map(|p| {
                objective::objective_over(cal, s, (0..k).filter(|&q| q != p), Rig::Pseudo(fit, p))
            })
            .collect(),
        measured: (0..cal.targets.len())
            .map(|t| s.measured(cal, t).collect())
            .collect(),
    }
}

/// Parameter `i`'s profile: (value, index of its runs) for every evaluated grid value of `i`
/// and the fit (index `fit_index`), in order of value.
fn profile_of(
    i: usize,
    points: &[(usize, usize)],
    fitted: f64,
    grid_value: impl Fn(usize, usize) -> f64,
    fit_index: usize,
) -> Vec<(f64, usize)> {
    let mut profile: Vec<(f64, usize)> = points
        .iter()
        .enumerate()
        .filter(|(_, (j, _))| *j == i)
        .map(|(c, &(j, g))| (grid_value(j, g), c))
        .collect();
    profile.push((fitted, fit_index));
    profile.sort_by(|a, b| a.0.total_cmp(&b.0));
    profile
}

/// The rig's objective for every candidate (the profile's runs, then the fit), its minimum,
/// and the threshold of the rise that noise alone gives at the truth.
struct Judged {
    rig: Vec<f64>,
    min: f64,
    threshold: f64,
    misfit: f64,
}

fn judge(grid: &[IntervalScores], at_fit: &IntervalScores, k: usize) -> Judged {
    let candidates: Vec<&IntervalScores> = grid.iter().chain(std::iter::once(at_fit)).collect();
    let fit_index = candidates.len() - 1;
    let rig: Vec<f64> = candidates.iter().map(|s| s.rig).collect();
    let min = rig.iter().copied().fold(f64::INFINITY, f64::min);
    // Pseudo-rig p: the fit's run on seed p, every candidate scored on the other seeds. Its
    // rise at its own truth is over the best of all candidates, as the rig's is over the best
    // plant the fit found in all the parameters at once.
    let pseudo: Vec<(f64, f64)> = (0..k)
        .map(|p| {
            let at_truth = candidates[fit_index].pseudo[p];
            let best = candidates
                .iter()
                .map(|s| s.pseudo[p])
                .fold(f64::INFINITY, f64::min);
            (at_truth, at_truth - best)
        })
        .collect();
    let noise_floor = pseudo.iter().map(|(j, _)| j).sum::<f64>() / k as f64;
    let rise_at_truth: Vec<f64> = pseudo.iter().map(|(_, r)| *r).collect();
    let misfit = if noise_floor > 0.0 {
        (rig[fit_index] / noise_floor).max(1.0)
    } else {
        1.0
    };
    Judged {
        threshold: quantile(&rise_at_truth, LEVEL) * misfit,
        rig,
        min,
        misfit,
    }
}

/// The `level` quantile of `v` by the nearest-rank rule (the largest value when there are too
/// few to tell the quantile from it).
pub(super) fn quantile(v: &[f64], level: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let rank = ((level * s.len() as f64).ceil() as usize).clamp(1, s.len());
    s[rank - 1]
}

/// From the last rejected value below the lowest value whose rise is within `threshold` to
/// the first rejected value above the highest (the bounds where nothing is rejected beyond).
fn accepted_span(values: &[f64], rise: &[f64], threshold: f64) -> (f64, f64) {
    let inside: Vec<usize> = (0..values.len())
        .filter(|&g| rise[g] <= threshold)
        .collect();
    let (Some(&first), Some(&last)) = (inside.first(), inside.last()) else {
        return (values[0], values[values.len() - 1]);
    };
    (
        values[first.saturating_sub(1)],
        values[(last + 1).min(values.len() - 1)],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_profile_grid_stays_within_the_bounds() {
        // 0 + 0.05 · 12/12 is 0.05000000000000001 in f64: one ulp past a bound the scene
        // refuses (`plant.servo.dead_time_s` at most 0.05).
        let f = crate::file::FitParam {
            key: "plant.servo.dead_time_s".into(),
            min: 0.0,
            max: 0.05,
            source: String::new(),
        };
        assert!(f.min + f.range() * 12.0 / 12.0 > f.max);
        for g in 0..GRID {
            let v = f.at_fraction(g as f64 / (GRID - 1) as f64);
            assert!((f.min..=f.max).contains(&v), "grid point {g}: {v}");
        }
        assert_eq!(f.at_fraction(1.0), f.max);
        assert_eq!(f.at_fraction(0.0), f.min);
    }

    #[test]
    fn the_span_reaches_to_the_rejected_neighbours() {
        let v = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let rise = [4.0, 3.0, 0.0, 0.5, 2.5, 6.0];
        // Inside: 2, 3; the rejected neighbours 1 and 4 end the interval.
        assert_eq!(accepted_span(&v, &rise, 2.0), (1.0, 4.0));
        // Only the minimum inside (a threshold of 0): still one step each side.
        assert_eq!(accepted_span(&v, &rise, 0.0), (1.0, 3.0));
        // Inside up to a bound: the bound.
        assert_eq!(
            accepted_span(&v, &[0.0, 1.0, 3.0, 4.0, 5.0, 6.0], 1.5),
            (0.0, 2.0)
        );
        // Everything inside: the bounds.
        assert_eq!(accepted_span(&v, &rise, 10.0), (0.0, 5.0));
    }

    #[test]
    fn a_prediction_is_the_range_or_the_share_of_the_plausible_runs() {
        let n = |v: f64| Measured::Number(Some(v));
        let p = Prediction::of(
            &[n(3.0), n(1.0), Measured::Number(None), n(2.0)],
            Some(Observed::Number(2.5)),
        );
        assert_eq!(p.range, Some([1.0, 3.0]));
        assert_eq!(p.undefined, 0.25);
        assert_eq!(p.holds_observed, Some(true));
        assert_eq!(
            Prediction::of(&[n(3.0), n(1.0)], Some(Observed::Number(3.5))).holds_observed,
            Some(false)
        );
        // A flag: inside when at least 10 % of the runs show the observed value.
        let flags = |t: usize, of: usize| -> Vec<Measured> {
            (0..of).map(|i| Measured::Flag(i < t)).collect()
        };
        let p = Prediction::of(&flags(1, 10), Some(Observed::Flag(true)));
        assert_eq!(p.share_true, Some(0.1));
        assert_eq!(p.holds_observed, Some(true));
        assert_eq!(
            Prediction::of(&flags(0, 10), Some(Observed::Flag(true))).holds_observed,
            Some(false)
        );
        assert_eq!(Prediction::of(&flags(0, 10), None).holds_observed, None);
        assert_eq!(
            Prediction::of(&flags(10, 10), Some(Observed::Flag(false))).holds_observed,
            Some(false)
        );
    }

    #[test]
    fn few_seeds_take_the_largest_rise() {
        assert_eq!(quantile(&[0.3, 0.1, 0.2, 0.05], 0.9), 0.3);
        let many: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(quantile(&many, 0.9), 18.0);
    }
}
