//! Calibration: fit one plant to what a rig showed. A calibration file ([`mod@file`]) names plant
//! keys with physical bounds and the observations — metric targets ([`metric`]) and recorded
//! trajectories ([`trajectory`]); the objective ([`objective`]) runs every scene on the same
//! plant; a particle swarm or CMA-ES (`optimise`) searches the bounds, on a cheaper twin when the
//! file names one ([`SearchTwin`]); a profile around the best point, on the scenes' own twin,
//! shows which parameters the data pins down ([`Sensitivity`]); [`interval`] gives each
//! a 90 % interval and the plausible plants, on which [`predict`] runs the scenes not yet run
//! on the rig; [`report`] writes the fitted plant as a scene fragment and the report. [`schema`]
//! lists every kind of file ballplate reads, with its JSON Schema.
//!
//! The calibration drives the lab (`ballplate_lab::run` for every candidate plant) and the lab
//! knows nothing of it: a calibration is a search over scenes run on the twin, not a part of
//! running one.

// Every public item says what it is (CI's clippy turns the warning into an error).
#![warn(missing_docs)]
// Loops over the two axes [x, y] index several arrays at once; indices read best there.
#![allow(clippy::needless_range_loop)]

pub mod file;
pub mod generation;
pub mod interval;
pub mod journal;
pub mod metric;
pub mod objective;
mod optimise;
pub mod predict;
pub mod report;
pub mod schema;
pub mod suggest;
pub mod trajectory;

pub use file::{Calibration, FitParam, Method, Observed, SearchTwin, Target, Trajectory, Weights};
pub use interval::Interval;
pub use journal::Journal;
pub use objective::Evaluation;
pub use optimise::{Progress, STOPPED};

use optimise::Problem;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// How the objective changes when one parameter leaves the best point for its nearest values
/// on either side in the intervals' profile ([`interval`]; one side only at a bound), the
/// others at the fit, on the intervals' seeds.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Sensitivity {
    /// The plant key profiled.
    pub key: String,
    /// Objective at the profile's nearest value below the fit and above it (`None` where the
    /// fit is at a bound).
    pub minus: Option<f64>,
    /// See `minus`.
    pub plus: Option<f64>,
    /// How far below and above the fit those values lie, as shares of the bounds.
    pub steps: [Option<f64>; 2],
    /// The smaller rise of the objective over the sides profiled.
    pub rise: f64,
    /// Second difference of the objective per (fraction of range)² over the two sides (steps
    /// h₋, h₊: 2·(Δ₋/h₋ + Δ₊/h₊)/(h₋ + h₊)); a one-sided profile gives 2·rise/h² (a parabola
    /// through the best point).
    pub curvature: f64,
    /// The parameter's 90 % interval is narrower than [`interval::PINNED_WIDTH`] of its
    /// bounds: the data decides its value.
    pub pinned: bool,
}

impl Sensitivity {
    /// Parameter `key`'s sensitivity read off its interval: the profile's nearest values
    /// either side of `fitted`, whose objective there is `at_fit` (a profile's rise is over a
    /// minimum common to its points, so differences of rises are differences of objectives).
    fn of(key: &str, f: &FitParam, fitted: f64, at_fit: f64, iv: &Interval) -> Sensitivity {
        let rise_at_fit = iv
            .profile
            .iter()
            .filter(|(v, _)| *v == fitted)
            .map(|(_, r)| *r)
            .fold(f64::INFINITY, f64::min);
        let below = iv.profile.iter().rfind(|(v, _)| *v < fitted);
        let above = iv.profile.iter().find(|(v, _)| *v > fitted);
        let side = |p: Option<&(f64, f64)>| {
            p.map(|(v, r)| ((v - fitted).abs() / f.range(), r - rise_at_fit))
        };
        let (m, p) = (side(below), side(above));
        let rise = [m, p]
            .iter()
            .flatten()
            .map(|(_, d)| *d)
            .fold(f64::INFINITY, f64::min);
        let curvature = match (m, p) {
            (Some((hm, dm)), Some((hp, dp))) => 2.0 * (dm / hm + dp / hp) / (hm + hp),
            (Some((h, _)), None) | (None, Some((h, _))) => 2.0 * rise / (h * h),
            (None, None) => 0.0,
        };
        Sensitivity {
            key: key.to_string(),
            minus: m.map(|(_, d)| at_fit + d),
            plus: p.map(|(_, d)| at_fit + d),
            steps: [m.map(|(h, _)| h), p.map(|(h, _)| h)],
            rise,
            curvature,
            pinned: iv.pinned,
        }
    }
}

/// The outcome of a calibration.
#[derive(Clone, Debug)]
pub struct Fit {
    /// Fitted values, in the order of the file's `[[fit]]`.
    pub values: Vec<f64>,
    /// The objective there.
    pub objective: f64,
    /// Objective evaluations of the search and the profile.
    pub evaluations: usize,
    /// Search evaluations decided before their last run ([`generation`]).
    pub pruned: usize,
    /// Runs those skipped.
    pub skipped_runs: usize,
    /// The evaluation at the fitted values.
    pub best: Evaluation,
    /// How the objective changes around the fit, per parameter.
    pub sensitivity: Vec<Sensitivity>,
    /// The 90 % interval of each fitted parameter ([`interval`]).
    pub intervals: Vec<Interval>,
    /// What the plausible plants predict for each target, in the file's order.
    pub predictions: Vec<interval::Prediction>,
    /// What they predict for the metrics of every `[[prediction]]` scene.
    pub scene_predictions: Vec<predict::ScenePrediction>,
    /// The ledger's variant runs on the fitted plant (name, metrics), when all nine of the
    /// paper's figures are observed ([`report::paper_figure_scenes`]).
    pub variant_runs: Vec<(String, ballplate_lab::metrics::Metrics)>,
    /// The seed of the search.
    pub seed: u64,
    /// The values came from a search (false: given, [`assess`]).
    pub searched: bool,
}

/// Objective evaluations a calibration makes at most: the search's (CMA-ES may end sooner), the
/// re-run of the best point and the intervals' grid.
pub fn planned_evaluations(cal: &Calibration) -> usize {
    search_evaluations(cal) + assessment_evaluations(cal)
}

/// Objective evaluations the search makes at most: every generation's candidates, and for
/// CMA-ES its first mean.
pub fn search_evaluations(cal: &Calibration) -> usize {
    cal.particles * (cal.iterations as usize + 1) + usize::from(cal.method == Method::Cmaes)
}

/// What one evaluation of the search costs beside one of the assessment, for a time to
/// finish: 1 on the scenes' own twin; on `[optimiser.search_twin]`, the ratio of their physics
/// steps (a run's cost is its steps).
pub fn search_cost_share(cal: &Calibration) -> f64 {
    match (cal.search_twin, cal.scenes.first()) {
        (Some(t), Some(s)) => (s.scene.plant.physics.dt_s / t.dt_s).min(1.0),
        _ => 1.0,
    }
}

/// Steps of the assessment at given values (`--at`): the point, the intervals' grid, and the
/// `[[prediction]]` scenes' runs (one step for all of them).
pub fn assessment_evaluations(cal: &Calibration) -> usize {
    1 + interval::planned_evaluations(cal) + usize::from(!cal.predictions.is_empty())
}

/// Fits `cal` with its search seeded by `seed`, on `jobs` threads (default: one per core);
/// `progress` hears of every generation.
pub fn calibrate(
    cal: &Calibration,
    seed: u64,
    jobs: Option<usize>,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Fit, String> {
    calibrate_until(cal, seed, jobs, progress, None, &Journal::in_memory())
}

/// [`calibrate`] that ends early, with the error [`STOPPED`], once `stop` is raised (Ctrl-C):
/// the runs in flight finish, no new one starts, and nothing is returned to write. Every
/// value computed is kept in `journal`, and every value it already holds is read from it, so
/// a calibration stopped (or killed) with a journal file goes on where it was, to the same fit.
pub fn calibrate_until(
    cal: &Calibration,
    seed: u64,
    jobs: Option<usize>,
    progress: &(dyn Fn(Progress) + Sync),
    stop: Option<&AtomicBool>,
    journal: &Journal,
) -> Result<Fit, String> {
    let pool = worker_pool(jobs)?;
    let planned = planned_evaluations(cal);
    let search_cal = cal.for_search();
    let problem = Problem::new(&search_cal, journal, planned, progress, stop);
    pool.install(|| {
        let (values, best, problem) = optimise::search(problem, seed)?;
        let searched = problem.evaluations.load(Ordering::Relaxed);
        let pruned = problem.pruned.load(Ordering::Relaxed);
        let skipped_runs = problem.skipped_runs.load(Ordering::Relaxed);
        let after = Progress {
            generation: 0,
            evaluations: searched,
            pruned,
            skipped_runs,
            planned,
            resumed: problem.resumed.load(Ordering::Relaxed),
            best,
        };
        let tick = ticker(after, progress, stop);
        let mut fit = assess_values(cal, values, Some(searched), seed, &tick, journal)?;
        fit.pruned = pruned;
        fit.skipped_runs = skipped_runs;
        Ok(fit)
    })
}

/// The search alone, no assessment: the best plant values the file's search finds from
/// `seed`, the objective there and the evaluations made. For comparing searches
/// (`bench/examples/search_compare.rs`); [`calibrate`] is the search and its assessment.
pub fn search(
    cal: &Calibration,
    seed: u64,
    jobs: Option<usize>,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<(Vec<f64>, f64, usize), String> {
    let pool = worker_pool(jobs)?;
    let journal = Journal::in_memory();
    let search_cal = cal.for_search();
    let problem = Problem::new(
        &search_cal,
        &journal,
        search_evaluations(cal),
        progress,
        None,
    );
    pool.install(|| {
        let (values, best, problem) = optimise::search(problem, seed)?;
        Ok((values, best, problem.evaluations.load(Ordering::Relaxed)))
    })
}

/// The assessment's [`Tick`]: counts each evaluation on the progress bar after where the
/// search left it (`after`: its evaluations, decided ones and best; `generation` 0 in the
/// profile), and refuses to start one once `stop` is raised.
fn ticker<'a>(
    after: Progress,
    progress: &'a (dyn Fn(Progress) + Sync),
    stop: Option<&'a AtomicBool>,
) -> impl Fn() -> Result<(), String> + Sync + 'a {
    let done = AtomicUsize::new(after.evaluations);
    move || {
        if stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
            return Err(STOPPED.to_string());
        }
        progress(Progress {
            generation: 0,
            evaluations: done.fetch_add(1, Ordering::Relaxed) + 1,
            ..after
        });
        Ok(())
    }
}

/// The report of `cal` at given plant `values` (in the order of the file's `[[fit]]`), with no
/// search: the evaluation there and the profile around it. Re-measures a committed calibration
/// on today's physics.
pub fn assess(cal: &Calibration, values: Vec<f64>, jobs: Option<usize>) -> Result<Fit, String> {
    assess_until(cal, values, jobs, &|_| {}, None, &Journal::in_memory())
}

/// [`assess`] with `progress` hearing of every evaluation, ending early with the error
/// [`STOPPED`] once `stop` is raised (Ctrl-C), and keeping its values in `journal`, as
/// [`calibrate_until`] does.
pub fn assess_until(
    cal: &Calibration,
    values: Vec<f64>,
    jobs: Option<usize>,
    progress: &(dyn Fn(Progress) + Sync),
    stop: Option<&AtomicBool>,
    journal: &Journal,
) -> Result<Fit, String> {
    if values.len() != cal.fit.len() {
        return Err(format!(
            "{} values for {} fitted keys",
            values.len(),
            cal.fit.len()
        ));
    }
    let pool = worker_pool(jobs)?;
    let after = Progress {
        generation: 0,
        evaluations: 0,
        pruned: 0,
        skipped_runs: 0,
        planned: assessment_evaluations(cal),
        resumed: 0,
        best: f64::NAN,
    };
    let tick = ticker(after, progress, stop);
    pool.install(|| assess_values(cal, values, None, 0, &tick, journal))
}

/// The evaluations' pool: `jobs` threads, default one per core.
fn worker_pool(jobs: Option<usize>) -> Result<rayon::ThreadPool, String> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(j) = jobs {
        pool = pool.num_threads(j.max(1));
    }
    pool.build()
        .map_err(|e| format!("cannot start the worker threads: {e}"))
}

/// The values a plant file (`overrides`) gives the fitted keys of `cal`: `KEY` or, for
/// `KEY[i]`, component i of `KEY`'s array (a single number stands for both axes).
pub fn values_in(
    cal: &Calibration,
    overrides: &[ballplate_lab::overrides::Override],
) -> Result<Vec<f64>, String> {
    let value_of = |key: &str| -> Option<Result<f64, String>> {
        let (base, index) = match key.split_once('[') {
            Some((b, i)) => (b, i.trim_end_matches(']').parse::<usize>().ok()),
            None => (key, None),
        };
        let value = overrides
            .iter()
            .rev()
            .find(|o| o.key == key || o.key == base)
            .map(|o| match (&o.value, index) {
                (toml::Value::Array(a), Some(i)) if o.key == base => a.get(i).cloned(),
                (v, _) => Some(v.clone()),
            })?;
        Some(
            value
                .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
                .ok_or_else(|| format!("{key}: not a number in the plant file")),
        )
    };
    cal.fit
        .iter()
        .map(|f| {
            value_of(&f.key)
                .unwrap_or_else(|| Err(format!("the plant file gives no value for {}", f.key)))
        })
        .collect()
}

/// The values a plant file (as `calibrate` writes one, `--at`) gives the fitted keys of
/// `cal`, or a one-line error naming the file.
pub fn values_in_plant_file(
    cal: &Calibration,
    plant: &std::path::Path,
) -> Result<Vec<f64>, String> {
    let overrides = ballplate_lab::overrides::load_plant_file(plant).map_err(|e| e.0)?;
    values_in(cal, &overrides).map_err(|e| format!("{}: {e}", plant.display()))
}

/// The ledger's variant runs (`ballplate_lab::ledger::variants`) on the plant `values`, when
/// `cal` observes all nine of the paper's figures; none otherwise.
fn variant_runs(
    cal: &Calibration,
    values: &[f64],
) -> Result<Vec<(String, ballplate_lab::metrics::Metrics)>, String> {
    let figures = report::paper_figure_scenes(cal);
    if figures.len() != ballplate_lab::paper::SCENES.len() {
        return Ok(Vec::new());
    }
    let scenes = figures
        .iter()
        .map(|(stem, i)| Ok((stem.clone(), cal.scene_with(*i, values).map_err(|e| e.0)?)))
        .collect::<Result<Vec<_>, String>>()?;
    ballplate_lab::ledger::variants::scenes(&scenes)
        .par_iter()
        .map(|(name, scene)| {
            ballplate_lab::runner::run(scene, None)
                .map(|r| (name.clone(), r.metrics))
                .map_err(|e| format!("{}: {e}", scene.name))
        })
        .collect()
}

/// Called before each evaluation of the assessment: counts it, or refuses it (a stop).
pub type Tick<'a> = dyn Fn() -> Result<(), String> + Sync + 'a;

/// The evaluation at `values` and the profile around it. The evaluation at the fit is run
/// anew (the report reads its runs); every other value comes from `journal` when it has it.
fn assess_values(
    cal: &Calibration,
    values: Vec<f64>,
    searched: Option<usize>,
    seed: u64,
    tick: &Tick<'_>,
    journal: &Journal,
) -> Result<Fit, String> {
    tick()?;
    // The fit's runs on the intervals' seeds, whose first are the objective's.
    let fit_runs = objective::simulate(cal, &values, interval::seeds(cal))?;
    let best = objective::evaluation_of(cal, fit_runs.first_seeds(cal.seeds));
    let names = file::fit_names(&cal.fit);
    let interval::Assessment {
        intervals,
        predictions,
        plausible,
        evaluations: interval_evaluations,
        objective_at_fit,
    } = interval::intervals(cal, &values, &fit_runs, &names, tick, journal)?;
    if !cal.predictions.is_empty() {
        tick()?;
    }
    let scene_predictions = predict::predict(cal, &plausible)?;
    let variant_runs = variant_runs(cal, &values)?;
    let sensitivity = cal
        .fit
        .iter()
        .enumerate()
        .map(|(i, f)| Sensitivity::of(&names[i], f, values[i], objective_at_fit, &intervals[i]))
        .collect();
    Ok(Fit {
        objective: best.objective,
        values,
        evaluations: searched.unwrap_or(0) + 1 + interval_evaluations,
        pruned: 0,
        skipped_runs: 0,
        variant_runs,
        best,
        sensitivity,
        intervals,
        predictions,
        scene_predictions,
        seed,
        searched: searched.is_some(),
    })
}
