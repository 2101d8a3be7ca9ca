//! 90 % intervals of the fitted parameters: a profile of the noise-aware objective across
//! each parameter's bounds, judged against what the rig's own noise does at the truth.
//!
//! For parameter i, J(v) is measured at [`GRID`] values across its bounds and at the fit (the
//! other parameters at the fit), each on the same K seeds ([`seeds`]). Where the rise
//! J(v) − minᵥ J stays within what noise alone gives, v is as plausible as the fit.
//!
//! What noise alone gives comes from pseudo-rigs: the fit's own run on seed p stands in for a
//! rig whose truth is the fit, and is scored against the other seeds' runs of each v. Its
//! rise at its own truth, r_p = J_p(fit) − minᵥ J_p(v), is what a rig of this noise shows at
//! its true value. The threshold is the 90 % quantile of r_p over the seeds — with fewer than
//! ten seeds the largest of them, which errs wide. This is a likelihood-ratio style confidence
//! set whose statistic's null distribution is estimated by a parametric bootstrap at the fit.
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

/// Fewest panel-noise seeds the intervals use: pseudo-rigs need other seeds to be scored on.
pub const MIN_SEEDS: usize = 4;

/// An interval narrower than this share of a parameter's bounds counts as pinned.
pub const PINNED_WIDTH: f64 = 0.2;

/// The seeds the intervals run on: the objective's, at least [`MIN_SEEDS`].
pub fn seeds(cal: &Calibration) -> usize {
    cal.seeds.max(MIN_SEEDS)
}

/// Candidate plants the intervals evaluate (each on [`seeds`] seeds): the grid of every
/// parameter and the fit.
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
    /// The profile: (value, rise of the objective over its minimum on the grid).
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
    /// (or, never given, when at least 1 − [`LEVEL`] of the runs cannot give it either); a
    /// flag whose observed value at least 1 − [`LEVEL`] of the runs show.
    pub holds_observed: bool,
    /// Plausible runs behind the prediction (plants × seeds).
    pub runs: usize,
}

impl Prediction {
    fn of(measured: &[Measured], observed: Observed) -> Prediction {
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
        let holds_observed = match (observed, range, share_true) {
            (Observed::Flag(b), _, Some(s)) => (if b { s } else { 1.0 - s }) >= tail - 1e-12,
            (Observed::Number(o), Some([lo, hi]), _) => lo <= o && o <= hi,
            (Observed::Number(_), None, _) => false,
            _ => false,
        };
        Prediction {
            range,
            undefined,
            share_true,
            holds_observed,
            runs: measured.len(),
        }
    }
}

/// The intervals of every fitted parameter around the fitted `values`, and what the plausible
/// runs predict for every target.
pub fn intervals(
    cal: &Calibration,
    values: &[f64],
    names: &[String],
    tick: &super::Tick<'_>,
) -> Result<(Vec<Interval>, Vec<Prediction>), String> {
    let k = seeds(cal);
    tick()?;
    let at_fit = objective::simulate(cal, values, k)?;
    let points: Vec<(usize, f64)> = cal
        .fit
        .iter()
        .enumerate()
        .flat_map(|(i, f)| {
            (0..GRID).map(move |g| (i, f.min + f.range() * g as f64 / (GRID - 1) as f64))
        })
        .collect();
    let grid: Vec<Sims> = points
        .par_iter()
        .map(|&(i, v)| {
            let mut x = values.to_vec();
            x[i] = v;
            tick()?;
            objective::simulate(cal, &x, k)
        })
        .collect::<Result<_, _>>()?;
    let mut plausible: Vec<&Sims> = vec![&at_fit];
    let intervals = cal
        .fit
        .iter()
        .enumerate()
        .map(|(i, f)| {
            // The profile's points in order of value, the fit among them.
            let mut profile: Vec<(f64, &Sims)> = points
                .iter()
                .zip(&grid)
                .filter(|((j, _), _)| *j == i)
                .map(|((_, v), s)| (*v, s))
                .collect();
            profile.push((values[i], &at_fit));
            profile.sort_by(|a, b| a.0.total_cmp(&b.0));
            let rig: Vec<f64> = profile
                .iter()
                .map(|(_, s)| objective::objective_over(cal, s, 0..k, Rig::File))
                .collect();
            let mut noise_floor = 0.0;
            let rise_at_truth: Vec<f64> = (0..k)
                .map(|p| {
                    let pseudo = Rig::Pseudo(&at_fit, p);
                    let j: Vec<f64> = profile
                        .iter()
                        .map(|(_, s)| {
                            objective::objective_over(cal, s, (0..k).filter(|&q| q != p), pseudo)
                        })
                        .collect();
                    let at_truth =
                        objective::objective_over(cal, &at_fit, (0..k).filter(|&q| q != p), pseudo);
                    noise_floor += at_truth / k as f64;
                    at_truth - j.iter().copied().fold(f64::INFINITY, f64::min)
                })
                .collect();
            let at_fit_rig = objective::objective_over(cal, &at_fit, 0..k, Rig::File);
            let misfit = if noise_floor > 0.0 {
                (at_fit_rig / noise_floor).max(1.0)
            } else {
                1.0
            };
            let threshold = quantile(&rise_at_truth, LEVEL) * misfit;
            let min = rig.iter().copied().fold(f64::INFINITY, f64::min);
            let rise: Vec<f64> = rig.iter().map(|j| j - min).collect();
            let values: Vec<f64> = profile.iter().map(|(v, _)| *v).collect();
            let (lo, hi) = accepted_span(&values, &rise, threshold);
            let width = (hi - lo) / f.range();
            plausible.extend(
                profile
                    .iter()
                    .zip(&rise)
                    .filter(|((_, s), r)| **r <= threshold && !std::ptr::eq(*s, &at_fit))
                    .map(|((_, s), _)| *s),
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
            let measured: Vec<Measured> =
                plausible.iter().flat_map(|s| s.measured(cal, t)).collect();
            Prediction::of(&measured, target.observed)
        })
        .collect();
    Ok((intervals, predictions))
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
            Observed::Number(2.5),
        );
        assert_eq!(p.range, Some([1.0, 3.0]));
        assert_eq!(p.undefined, 0.25);
        assert!(p.holds_observed);
        assert!(!Prediction::of(&[n(3.0), n(1.0)], Observed::Number(3.5)).holds_observed);
        // A flag: inside when at least 10 % of the runs show the observed value.
        let flags = |t: usize, of: usize| -> Vec<Measured> {
            (0..of).map(|i| Measured::Flag(i < t)).collect()
        };
        let p = Prediction::of(&flags(1, 10), Observed::Flag(true));
        assert_eq!(p.share_true, Some(0.1));
        assert!(p.holds_observed);
        assert!(!Prediction::of(&flags(0, 10), Observed::Flag(true)).holds_observed);
        assert!(!Prediction::of(&flags(10, 10), Observed::Flag(false)).holds_observed);
    }

    #[test]
    fn few_seeds_take_the_largest_rise() {
        assert_eq!(quantile(&[0.3, 0.1, 0.2, 0.05], 0.9), 0.3);
        let many: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(quantile(&many, 0.9), 18.0);
    }
}
