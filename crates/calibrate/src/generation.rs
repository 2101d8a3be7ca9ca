//! A generation of candidate plants evaluated together, and the runs that cannot change the
//! search left unrun.
//!
//! The objective of a file without recorded trajectories is J = (1/K) Σₖ Jₖ, each Jₖ ≥ 0 the
//! weighted cost of the metric targets on seed k alone ([`crate::objective`]). Its prefix
//! sums bound J from below, in floating point too: the sum is taken left to right, and adding a
//! non-negative number never rounds a sum down. A search needs some candidates' values only
//! against a bound, so a candidate whose prefix already exceeds its bound is *decided* and its
//! remaining seeds are skipped; the search is handed the prefix, which lies on the same side of
//! the bound as J:
//!
//! - the swarm compares a particle's value with that particle's best only (a better one also
//!   becomes the global best), so its bound is the particle's best ([`Bound::OwnBest`]);
//! - standard CMA-ES (positive weights) ranks the generation and uses only its best μ, so once
//!   μ candidates are complete, a candidate whose prefix passes the μ-th best of them is out
//!   ([`Bound::BestOf`]). Which μ to complete first: those whose first seed cost least.
//!
//! Active CMA-ES weighs every rank and the intervals' profile reads every value, so they get
//! [`Bound::None`]. A file with trajectories is evaluated whole: a trajectory's cost on one
//! seed is its error less half its distance to the other seeds' runs, so a prefix of seeds
//! bounds nothing.
//!
//! The work is done in waves, every wave's runs in parallel, and every decision is taken
//! between waves from values alone, in the candidates' order: the same points give the same
//! values, decisions and skipped runs on any number of threads, and a journal ([`Journal`])
//! that already holds some of the values changes only what is recomputed, never what is
//! decided (a plant visited twice is decided each time as if it were new).

use crate::Calibration;
use crate::journal::Journal;
use crate::objective;
use rayon::prelude::*;

/// What a candidate's value is compared with by the search that asked for it.
#[derive(Clone, Copy, Debug)]
pub enum Bound<'a> {
    /// Every candidate's value counts: evaluate them all to the end.
    None,
    /// Candidate i's value counts only if it is below `bounds[i]`.
    OwnBest(&'a [f64]),
    /// Only the best `mu` values count.
    BestOf(usize),
}

/// A candidate's value as the search sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// J, or for a decided candidate the lower bound that decided it.
    pub value: f64,
    /// Its remaining runs were skipped.
    pub pruned: bool,
    /// Runs skipped (seeds left × the scenes a seed runs).
    pub skipped_runs: usize,
}

/// Evaluates the candidate plants `points` (plant values, in the file's `[[fit]]` order) for a
/// search whose use of their values is `bound`, reading and keeping every value in `journal`;
/// `before_run` is called before every seed or evaluation that runs (a stop refuses it).
pub fn evaluate(
    cal: &Calibration,
    points: &[Vec<f64>],
    bound: Bound<'_>,
    journal: &Journal,
    before_run: &(dyn Fn() -> Result<(), String> + Sync),
) -> Result<Vec<Outcome>, String> {
    if !cal.trajectories.is_empty() {
        let values: Vec<f64> = points
            .par_iter()
            .map(|x| whole_objective(cal, x, journal, before_run))
            .collect::<Result<_, String>>()?;
        return Ok(values
            .into_iter()
            .map(|value| Outcome {
                value,
                pruned: false,
                skipped_runs: 0,
            })
            .collect());
    }
    let k_seeds = cal.seeds;
    let n = points.len();
    // The seeds the schedule has taken up. The journal only spares their runs: a value it
    // holds from later in an interrupted calibration (the same plant visited again, or the
    // profile's) must not change what is decided here.
    let mut j: Vec<Vec<Option<f64>>> = vec![vec![None; k_seeds]; n];
    let wave = |tasks: Vec<(usize, usize)>, j: &mut Vec<Vec<Option<f64>>>| {
        let todo: Vec<(usize, usize)> = tasks
            .into_iter()
            .filter(|&(c, k)| j[c][k].is_none())
            .collect();
        let done: Vec<f64> = todo
            .par_iter()
            .map(|&(c, k)| seed_objective(cal, &points[c], k, journal, before_run))
            .collect::<Result<_, String>>()?;
        for (&(c, k), v) in todo.iter().zip(done) {
            j[c][k] = Some(v);
        }
        Ok::<(), String>(())
    };
    let complete = |j: &[Option<f64>]| j.iter().all(Option::is_some);
    let mut pruned = vec![false; n];
    let all_seeds = |cs: &[usize]| -> Vec<(usize, usize)> {
        cs.iter()
            .flat_map(|&c| (0..k_seeds).map(move |k| (c, k)))
            .collect()
    };
    // The next seed of every candidate neither complete nor decided.
    let next_seeds = |j: &[Vec<Option<f64>>], pruned: &[bool]| -> Vec<(usize, usize)> {
        (0..n)
            .filter(|&c| !pruned[c])
            .filter_map(|c| j[c].iter().position(Option::is_none).map(|k| (c, k)))
            .collect()
    };
    match bound {
        Bound::OwnBest(bounds) => loop {
            let tasks = next_seeds(&j, &pruned);
            if tasks.is_empty() {
                break;
            }
            wave(tasks, &mut j)?;
            for c in 0..n {
                if !complete(&j[c]) && prefix(&j[c], k_seeds) > bounds[c] {
                    pruned[c] = true;
                }
            }
        },
        Bound::BestOf(mu) if mu < n => {
            wave((0..n).map(|c| (c, 0)).collect(), &mut j)?;
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| {
                prefix(&j[a], k_seeds)
                    .total_cmp(&prefix(&j[b], k_seeds))
                    .then(a.cmp(&b))
            });
            wave(all_seeds(&order[..mu]), &mut j)?;
            loop {
                let mut finals: Vec<f64> = (0..n)
                    .filter(|&c| complete(&j[c]))
                    .map(|c| prefix(&j[c], k_seeds))
                    .collect();
                finals.sort_by(f64::total_cmp);
                let mu_th = finals[mu - 1];
                for c in 0..n {
                    if !complete(&j[c]) && prefix(&j[c], k_seeds) > mu_th {
                        pruned[c] = true;
                    }
                }
                let tasks = next_seeds(&j, &pruned);
                if tasks.is_empty() {
                    break;
                }
                wave(tasks, &mut j)?;
            }
        }
        Bound::None | Bound::BestOf(_) => {
            wave(all_seeds(&(0..n).collect::<Vec<_>>()), &mut j)?;
        }
    }
    let runs_per_seed = objective::runs_per_seed(cal);
    Ok((0..n)
        .map(|c| Outcome {
            value: prefix(&j[c], k_seeds),
            pruned: pruned[c],
            skipped_runs: j[c].iter().filter(|v| v.is_none()).count() * runs_per_seed,
        })
        .collect())
}

/// (1/K) Σₖ Jₖ over the seeds known, in seed order: J once all are known, a lower bound
/// before. The same sum, in the same order, as [`objective::objective_over`].
fn prefix(j: &[Option<f64>], k_seeds: usize) -> f64 {
    j.iter().map_while(|v| *v).sum::<f64>() / k_seeds.max(1) as f64
}

/// Jₖ of plant `x` from the journal, or run and kept there.
fn seed_objective(
    cal: &Calibration,
    x: &[f64],
    k: usize,
    journal: &Journal,
    before_run: &(dyn Fn() -> Result<(), String> + Sync),
) -> Result<f64, String> {
    if let Some(v) = journal.seed_objective(x, Some(k), cal.on_search_twin) {
        return Ok(v);
    }
    before_run()?;
    let v = objective::seed_objective(cal, x, k)?;
    journal.keep_seed_objective(x, Some(k), cal.on_search_twin, v)?;
    Ok(v)
}

/// J of plant `x` over every seed at once (a file with trajectories), from the journal or run
/// and kept there.
fn whole_objective(
    cal: &Calibration,
    x: &[f64],
    journal: &Journal,
    before_run: &(dyn Fn() -> Result<(), String> + Sync),
) -> Result<f64, String> {
    if let Some(v) = journal.seed_objective(x, None, cal.on_search_twin) {
        return Ok(v);
    }
    before_run()?;
    let v = objective::evaluate(cal, x)?.objective;
    journal.keep_seed_objective(x, None, cal.on_search_twin, v)?;
    Ok(v)
}

/// J of one plant, every seed run (the profile's sides): [`evaluate`] of one candidate whose
/// value counts whatever it is.
pub fn objective(
    cal: &Calibration,
    x: &[f64],
    journal: &Journal,
    before_run: &(dyn Fn() -> Result<(), String> + Sync),
) -> Result<f64, String> {
    let outcome = evaluate(cal, &[x.to_vec()], Bound::None, journal, before_run)?;
    Ok(outcome[0].value)
}
