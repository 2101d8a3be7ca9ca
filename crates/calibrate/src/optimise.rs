//! The search over the fitted parameters scaled to [0, 1]: argmin's particle swarm
//! (Zambrano-Bigiarini et al., SPSO 2011) or CMA-ES (Hansen, "The CMA Evolution Strategy: A
//! Tutorial", 2016; the `cmaes` crate). Both hand over a whole generation at a time (the
//! swarm through argmin's `bulk_cost`, CMA-ES through [`Gather`]), which is evaluated together
//! on a rayon pool of `jobs` threads ([`crate::generation`]), with the runs that cannot change
//! the search skipped. Deterministic for a given seed: the search's random numbers come from
//! one seeded generator, every evaluation is a deterministic run whatever thread runs it, and
//! a generation is evaluated in an order fixed by its points alone.

use super::file::{Calibration, Method, Weights};
use super::generation::{self, Bound};
use super::journal::Journal;
use argmin::core::{CostFunction, Error, Executor, State, SyncAlias};
use argmin::solver::particleswarm::ParticleSwarm;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::SeedableRng;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex, mpsc};

/// How far the search has come.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Generations of the search evaluated (0 in the assessment).
    pub generation: usize,
    /// Objective evaluations done, the decided ones among them.
    pub evaluations: usize,
    /// Evaluations decided before their last run ([`crate::generation`]).
    pub pruned: usize,
    /// Runs those skipped.
    pub skipped_runs: usize,
    /// Evaluations the search plans in all.
    pub planned: usize,
    /// Of the evaluations done, those of whole generations read back from a journal (no run):
    /// a time to finish counts only the others.
    pub resumed: usize,
    /// The best objective so far (NaN when no search runs: an assessment at given values).
    pub best: f64,
}

/// The objective on the unit cube, counting evaluations and reporting progress.
pub(super) struct Problem<'a> {
    pub cal: &'a Calibration,
    pub journal: &'a Journal,
    pub evaluations: AtomicUsize,
    pub pruned: AtomicUsize,
    pub skipped_runs: AtomicUsize,
    pub generations: AtomicUsize,
    /// Seeds (or whole evaluations) run, not read from the journal.
    runs_started: AtomicUsize,
    /// Evaluations of generations that needed no run.
    pub resumed: AtomicUsize,
    pub planned: usize,
    pub best: Mutex<f64>,
    pub progress: &'a (dyn Fn(Progress) + Sync),
    /// Raised from outside to stop (Ctrl-C): evaluations not yet begun fail with [`STOPPED`].
    pub stop: Option<&'a AtomicBool>,
    /// The swarm's particles' best values, in the order argmin keeps its particles.
    particle_best: Mutex<Vec<f64>>,
}

/// The error of an evaluation refused because a stop was asked for.
pub const STOPPED: &str = "stopped before the calibration finished";

impl<'a> Problem<'a> {
    pub fn new(
        cal: &'a Calibration,
        journal: &'a Journal,
        planned: usize,
        progress: &'a (dyn Fn(Progress) + Sync),
        stop: Option<&'a AtomicBool>,
    ) -> Self {
        Problem {
            cal,
            journal,
            evaluations: AtomicUsize::new(0),
            pruned: AtomicUsize::new(0),
            skipped_runs: AtomicUsize::new(0),
            generations: AtomicUsize::new(0),
            runs_started: AtomicUsize::new(0),
            resumed: AtomicUsize::new(0),
            planned,
            best: Mutex::new(f64::INFINITY),
            progress,
            stop,
            particle_best: Mutex::new(Vec::new()),
        }
    }

    /// The plant values of a point of the unit cube.
    pub fn values(&self, unit: &[f64]) -> Vec<f64> {
        self.cal
            .fit
            .iter()
            .zip(unit)
            .map(|(f, u)| f.at_fraction(*u))
            .collect()
    }

    fn before_run(&self) -> Result<(), String> {
        if self.stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
            return Err(STOPPED.into());
        }
        self.runs_started.fetch_add(1, Ordering::Relaxed);
        Ok(())
    }

    /// The values of one generation's points of the unit cube, for a search that uses them as
    /// `bound` says.
    pub fn generation(&self, units: &[Vec<f64>], bound: Bound<'_>) -> Result<Vec<f64>, String> {
        let points: Vec<Vec<f64>> = units.iter().map(|u| self.values(u)).collect();
        let bound = if self.cal.prune { bound } else { Bound::None };
        let runs_before = self.runs_started.load(Ordering::Relaxed);
        let outcomes = generation::evaluate(self.cal, &points, bound, self.journal, &|| {
            self.before_run()
        })?;
        let read_back = if self.runs_started.load(Ordering::Relaxed) == runs_before {
            units.len()
        } else {
            0
        };
        let mut best = self
            .best
            .lock()
            .map_err(|_| "the search's lock is poisoned")?;
        for o in &outcomes {
            if !o.pruned {
                *best = best.min(o.value);
            }
        }
        let pruned = outcomes.iter().filter(|o| o.pruned).count();
        let skipped: usize = outcomes.iter().map(|o| o.skipped_runs).sum();
        (self.progress)(Progress {
            generation: self.generations.fetch_add(1, Ordering::Relaxed) + 1,
            evaluations: self.evaluations.fetch_add(units.len(), Ordering::Relaxed) + units.len(),
            pruned: self.pruned.fetch_add(pruned, Ordering::Relaxed) + pruned,
            skipped_runs: self.skipped_runs.fetch_add(skipped, Ordering::Relaxed) + skipped,
            planned: self.planned,
            resumed: self.resumed.fetch_add(read_back, Ordering::Relaxed) + read_back,
            best: *best,
        });
        Ok(outcomes.iter().map(|o| o.value).collect())
    }
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, unit: &Vec<f64>) -> Result<f64, Error> {
        let v = self
            .generation(std::slice::from_ref(unit), Bound::None)
            .map_err(Error::msg)?;
        Ok(v[0])
    }

    /// A generation of the swarm at once: argmin's first call holds every particle's first
    /// value (argmin then sorts the particles by it, stably, as done here to its copy of
    /// their bests); each later call holds the particles in that order, and a particle's value
    /// only counts if it is below that particle's best.
    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, Error>
    where
        P: std::borrow::Borrow<Vec<f64>> + SyncAlias,
        f64: argmin::core::SendAlias,
        Self: SyncAlias,
    {
        let units: Vec<Vec<f64>> = params.iter().map(|p| p.borrow().clone()).collect();
        let mut bests = self
            .particle_best
            .lock()
            .map_err(|_| Error::msg("the swarm's lock is poisoned"))?;
        if bests.is_empty() {
            let values = self.generation(&units, Bound::None).map_err(Error::msg)?;
            let mut sorted = values.clone();
            sorted.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
            *bests = sorted;
            return Ok(values);
        }
        let values = self
            .generation(&units, Bound::OwnBest(&bests))
            .map_err(Error::msg)?;
        for (b, v) in bests.iter_mut().zip(&values) {
            if v < b {
                *b = *v;
            }
        }
        Ok(values)
    }
}

/// CMA-ES's first step, as a share of each parameter's bounds: the search starts at their
/// centre and its first generation reaches about ±0.3 of them, so most of its candidates
/// fall inside (the tutorial's advice: the optimum within mean ± 2σ per coordinate).
pub const CMAES_START_STEP: f64 = 0.3;

/// Runs the file's search; returns the best plant values found, its objective and the
/// evaluations made.
pub(super) fn search(
    problem: Problem<'_>,
    seed: u64,
) -> Result<(Vec<f64>, f64, Problem<'_>), String> {
    match problem.cal.method {
        Method::Swarm => swarm(problem, seed),
        Method::Cmaes => cmaes(problem, seed),
    }
}

/// A point of CMA-ES's unbounded space on the unit cube: reflected at its faces (a periodic
/// triangle wave), so that a step across a bound comes back inside as far as it went beyond.
/// Unlike clipping, no candidates pile up on a face, and unlike a penalty, none are wasted.
pub(super) fn reflect(x: f64) -> f64 {
    let t = x.rem_euclid(2.0);
    if t > 1.0 { 2.0 - t } else { t }
}

fn cmaes(problem: Problem<'_>, seed: u64) -> Result<(Vec<f64>, f64, Problem<'_>), String> {
    let cal = problem.cal;
    let mean: Vec<f64> = match &cal.start {
        Some(values) => cal
            .fit
            .iter()
            .zip(values)
            .map(|(f, v)| (v - f.min) / f.range())
            .collect(),
        None => vec![0.5; cal.fit.len()],
    };
    let (unit, cost) = minimise_on_unit_cube(
        &mean,
        cal.step,
        cal.particles,
        cal.iterations as usize + 1,
        seed,
        cal.weights,
        |units, bound| problem.generation(units, bound),
    )?;
    Ok((problem.values(&unit), cost, problem))
}

/// CMA-ES on the unit cube from `mean` with a first step of `step`: `population` candidates
/// a generation, at most `generations` generations, each generation's values from `evaluate`
/// (called on this thread, so on the current rayon pool), after `mean` itself. Returns the
/// best point evaluated and its value, so a search started at an earlier fit never ends worse
/// than it began (on this objective). An evaluation's error (a stop, a scene that fails) ends
/// the search and is returned.
pub(super) fn minimise_on_unit_cube(
    mean: &[f64],
    step: f64,
    population: usize,
    generations: usize,
    seed: u64,
    weights: Weights,
    evaluate: impl Fn(&[Vec<f64>], Bound<'_>) -> Result<Vec<f64>, String>,
) -> Result<(Vec<f64>, f64), String> {
    // The mean itself first: CMA-ES samples around it and need not evaluate it.
    let at_mean = evaluate(&[mean.to_vec()], Bound::None)?[0];
    let options = cmaes::CMAESOptions::new(mean.to_vec(), step)
        .population_size(population)
        .max_generations(generations)
        .seed(seed);
    let (options, bound) = match weights {
        Weights::Active => (options, Bound::None),
        // Only the best μ = λ/2 (the crate's) count, and no ending reads the others' values:
        // TolFun and TolFunRel read the generation's range, TolStagnation its median.
        Weights::Positive => (
            options
                .weights(cmaes::Weights::Positive)
                .tol_fun(0.0)
                .tol_fun_rel(0.0)
                .tol_stagnation(usize::MAX),
            Bound::BestOf(population / 2),
        ),
    };
    let (to_server, generations_in) = mpsc::channel::<Vec<Vec<f64>>>();
    let (values_out, from_server) = mpsc::channel::<Vec<f64>>();
    // The failure that ended the search (CMA-ES hears of it as an invalid value and stops).
    let failure: Mutex<Option<String>> = Mutex::new(None);
    let best = std::thread::scope(|scope| {
        let crate_side = scope.spawn(move || {
            let gather = Gather::new(population, to_server, from_server);
            let objective = |x: &cmaes::DVector<f64>| -> f64 {
                gather.value(x.iter().map(|&u| reflect(u)).collect())
            };
            // The crate evaluates a generation's λ points concurrently on its pool; each call
            // waits for the whole generation, so the pool needs a thread per point.
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(population)
                .build()
                .map_err(|e| format!("cannot start CMA-ES's threads: {e}"))?;
            let mut state = options
                .build(objective)
                .map_err(|e| format!("CMA-ES refused its options: {e:?}"))?;
            pool.install(|| {
                let _ = state.run_parallel();
            });
            Ok::<_, String>(state.overall_best_individual().map(|b| {
                (
                    b.point.iter().map(|&u| reflect(u)).collect::<Vec<f64>>(),
                    b.value,
                )
            }))
        });
        // This thread evaluates each generation the crate hands over, in an order fixed by
        // the points alone, until the crate is done and drops its end of the channel.
        for points in generations_in {
            let mut order: Vec<usize> = (0..points.len()).collect();
            let key = |i: usize| points[i].iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
            order.sort_by_key(|&i| key(i));
            let sorted: Vec<Vec<f64>> = order.iter().map(|&i| points[i].clone()).collect();
            let mut values = vec![f64::NAN; points.len()];
            match evaluate(&sorted, bound) {
                Ok(v) => {
                    for (&i, v) in order.iter().zip(v) {
                        values[i] = if v.is_finite() {
                            v
                        } else {
                            keep_first(
                                &failure,
                                format!("the objective was {v} at {:?}", points[i]),
                            );
                            f64::NAN
                        };
                    }
                }
                Err(e) => keep_first(&failure, e),
            }
            if values_out.send(values).is_err() {
                break;
            }
        }
        crate_side
            .join()
            .map_err(|_| "CMA-ES's thread panicked".to_string())?
    })?;
    if let Some(e) = failure.into_inner().map_err(|_| "an evaluation panicked")? {
        return Err(e);
    }
    match best {
        Some((point, value)) if value < at_mean => Ok((point, value)),
        _ if at_mean.is_finite() => Ok((mean.to_vec(), at_mean)),
        _ => Err(format!("the objective was {at_mean} at {mean:?}")),
    }
}

fn keep_first(failure: &Mutex<Option<String>>, e: String) {
    if let Ok(mut f) = failure.lock() {
        f.get_or_insert(e);
    }
}

/// Turns the `cmaes` crate's one call per point into one generation at a time: each call
/// leaves its point and waits; the generation's last call sends all λ points to be evaluated
/// together and hands every waiting call its value.
struct Gather {
    lambda: usize,
    round: Mutex<Round>,
    ready: Condvar,
    to_server: Mutex<mpsc::Sender<Vec<Vec<f64>>>>,
    from_server: Mutex<mpsc::Receiver<Vec<f64>>>,
}

#[derive(Default)]
struct Round {
    number: u64,
    points: Vec<Vec<f64>>,
    values: Option<Vec<f64>>,
    taken: usize,
}

impl Gather {
    fn new(
        lambda: usize,
        to_server: mpsc::Sender<Vec<Vec<f64>>>,
        from_server: mpsc::Receiver<Vec<f64>>,
    ) -> Gather {
        Gather {
            lambda,
            round: Mutex::new(Round::default()),
            ready: Condvar::new(),
            to_server: Mutex::new(to_server),
            from_server: Mutex::new(from_server),
        }
    }

    /// The value of `point`, once its whole generation is evaluated (NaN when it could not be).
    fn value(&self, point: Vec<f64>) -> f64 {
        let Ok(mut round) = self.round.lock() else {
            return f64::NAN;
        };
        // A call of the next generation waits until this one's values are all handed out.
        while round.values.is_some() {
            round = match self.ready.wait(round) {
                Ok(r) => r,
                Err(_) => return f64::NAN,
            };
        }
        let index = round.points.len();
        let number = round.number;
        round.points.push(point);
        if round.points.len() == self.lambda {
            let points = std::mem::take(&mut round.points);
            let values = self
                .to_server
                .lock()
                .ok()
                .and_then(|tx| tx.send(points).ok())
                .and_then(|()| self.from_server.lock().ok()?.recv().ok())
                .unwrap_or_else(|| vec![f64::NAN; self.lambda]);
            round.values = Some(values);
            self.ready.notify_all();
        } else {
            while !(round.number == number && round.values.is_some()) {
                round = match self.ready.wait(round) {
                    Ok(r) => r,
                    Err(_) => return f64::NAN,
                };
            }
        }
        let value = round
            .values
            .as_ref()
            .and_then(|v| v.get(index).copied())
            .unwrap_or(f64::NAN);
        round.taken += 1;
        if round.taken == self.lambda {
            *round = Round {
                number: number + 1,
                ..Round::default()
            };
            self.ready.notify_all();
        }
        value
    }
}

/// Runs the swarm; returns the best plant values found and its objective.
fn swarm(problem: Problem<'_>, seed: u64) -> Result<(Vec<f64>, f64, Problem<'_>), String> {
    let cal = problem.cal;
    let d = cal.fit.len();
    let swarm = ParticleSwarm::new((vec![0.0; d], vec![1.0; d]), cal.particles)
        .with_rng_generator(Xoshiro256PlusPlus::seed_from_u64(seed));
    let iterations = cal.iterations;
    let mut result = Executor::new(problem, swarm)
        .configure(|state| state.max_iters(iterations))
        .run()
        .map_err(|e| e.to_string())?;
    let state = result.state();
    let best = state
        .get_best_param()
        .map(|p| p.position.clone())
        .ok_or("the swarm found no best point")?;
    let cost = state.get_best_cost();
    let problem = result
        .problem
        .problem
        .take()
        .ok_or("the optimiser lost its problem")?;
    Ok((problem.values(&best), cost, problem))
}

#[cfg(test)]
mod tests {
    use super::{Bound, CMAES_START_STEP, Weights, minimise_on_unit_cube, reflect};
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A generation's values from a function of one point.
    fn each(
        f: impl Fn(&[f64]) -> Result<f64, String>,
    ) -> impl Fn(&[Vec<f64>], Bound<'_>) -> Result<Vec<f64>, String> {
        move |units, _| units.iter().map(|u| f(u)).collect()
    }

    /// An ill-conditioned valley (axes scaled 1 : 30, turned 45°) with its minimum near two
    /// faces of the cube, as a fitted plant often lies at a bound.
    fn valley(u: &[f64]) -> f64 {
        let (a, b) = (u[0] - 0.97, u[1] - 0.04);
        let (p, q) = ((a + b) / 2f64.sqrt(), (a - b) / 2f64.sqrt());
        p * p + 900.0 * q * q + (u[2] - 0.5).powi(2)
    }

    #[test]
    fn cmaes_finds_a_narrow_valley_near_the_bounds_and_repeats_itself() {
        let calls = AtomicUsize::new(0);
        let f = |u: &[f64]| {
            calls.fetch_add(1, Ordering::Relaxed);
            assert!(
                u.iter().all(|x| (0.0..=1.0).contains(x)),
                "{u:?} left the cube"
            );
            Ok(valley(u))
        };
        let (best, value) = minimise_on_unit_cube(
            &[0.5; 3],
            CMAES_START_STEP,
            8,
            60,
            5,
            Weights::Active,
            each(f),
        )
        .unwrap();
        assert!(value < 1e-5, "value {value} at {best:?}");
        assert!(
            (best[0] - 0.97).abs() < 2e-3 && (best[1] - 0.04).abs() < 2e-3,
            "{best:?}"
        );
        // At most the generations asked for, after the start.
        assert!(calls.load(Ordering::Relaxed) <= 1 + 8 * 60);
        // The same seed, the same search.
        let again = minimise_on_unit_cube(
            &[0.5; 3],
            CMAES_START_STEP,
            8,
            60,
            5,
            Weights::Active,
            each(|u| Ok(valley(u))),
        )
        .unwrap();
        assert_eq!((best, value), again);
    }

    #[test]
    fn cmaes_starts_at_the_given_mean_with_the_given_step() {
        let first: std::sync::Mutex<Vec<Vec<f64>>> = std::sync::Mutex::new(Vec::new());
        let start = [0.8, 0.1, 0.5];
        let (best, _) = minimise_on_unit_cube(
            &start,
            0.02,
            6,
            3,
            2,
            Weights::Active,
            each(|u| {
                first.lock().unwrap().push(u.to_vec());
                Ok(valley(u))
            }),
        )
        .unwrap();
        let seen = first.into_inner().unwrap();
        // The first generation (6 candidates, after the start) lies within 5 steps of the
        // start on every axis.
        for u in &seen[1..7] {
            for (x, m) in u.iter().zip(start) {
                assert!((x - m).abs() < 0.1, "{u:?} far from {start:?}");
            }
        }
        // Three generations of small steps stay near the start, far from the valley's floor.
        assert!((best[0] - 0.8).abs() < 0.15, "{best:?}");
        // The start is the search's first candidate.
        assert_eq!(seen[0], start.to_vec());
        // Started at the minimum, the search returns it: nothing it samples is better.
        let floor = [0.97, 0.04, 0.5];
        let (best, value) = minimise_on_unit_cube(
            &floor,
            0.2,
            6,
            3,
            2,
            Weights::Active,
            each(|u| Ok(valley(u))),
        )
        .unwrap();
        assert_eq!((best, value), (floor.to_vec(), valley(&floor)));
    }

    #[test]
    fn an_evaluation_error_ends_the_search_with_that_error() {
        let calls = AtomicUsize::new(0);
        let r = minimise_on_unit_cube(
            &[0.5; 2],
            CMAES_START_STEP,
            6,
            50,
            1,
            Weights::Active,
            each(|u| {
                if calls.fetch_add(1, Ordering::Relaxed) >= 10 {
                    Err("stopped".to_string())
                } else {
                    Ok(u[0])
                }
            }),
        );
        assert_eq!(r, Err("stopped".to_string()));
        // It stopped within the generation the error came in (the start, then 6 a generation).
        assert!(calls.load(Ordering::Relaxed) <= 19);
        let r = minimise_on_unit_cube(
            &[0.5; 2],
            CMAES_START_STEP,
            6,
            50,
            1,
            Weights::Active,
            each(|_| Ok(f64::NAN)),
        );
        assert!(r.unwrap_err().contains("NaN"));
    }

    #[test]
    fn standard_cmaes_reads_only_its_best_half() {
        // Standard CMA-ES told, for every candidate outside a generation's best μ = 4 of 8,
        // any value above the 4th best (here in the reverse of their true order) searches as
        // when told every true value, bit for bit: the pruning of `generation` is exact.
        let bounds_seen = AtomicUsize::new(0);
        let pruned = |units: &[Vec<f64>], bound: Bound<'_>| {
            let truth: Vec<f64> = units.iter().map(|u| valley(u)).collect();
            let Bound::BestOf(mu) = bound else {
                return Ok(truth);
            };
            if mu >= truth.len() {
                return Ok(truth);
            }
            bounds_seen.fetch_add(1, Ordering::Relaxed);
            let mut sorted = truth.clone();
            sorted.sort_by(f64::total_cmp);
            let mu_th = sorted[mu - 1];
            // Above the μ-th best, in the reverse of their true order.
            Ok(truth
                .iter()
                .map(|&v| {
                    if v > mu_th {
                        mu_th + 1.0 / (1.0 + v)
                    } else {
                        v
                    }
                })
                .collect())
        };
        let told_lower = minimise_on_unit_cube(
            &[0.5; 3],
            CMAES_START_STEP,
            8,
            25,
            3,
            Weights::Positive,
            pruned,
        )
        .unwrap();
        let told_true = minimise_on_unit_cube(
            &[0.5; 3],
            CMAES_START_STEP,
            8,
            25,
            3,
            Weights::Positive,
            each(|u| Ok(valley(u))),
        )
        .unwrap();
        // Every generation was told its μ (at most the 25 asked for).
        let generations = bounds_seen.load(Ordering::Relaxed);
        assert!(
            (10..=25).contains(&generations),
            "{generations} generations"
        );
        assert_eq!(told_lower, told_true);
        assert!(told_true.1 < 1e-2, "{told_true:?}");
        // Active CMA-ES weighs the worst ranks too: told the same values, it searches
        // elsewhere (which is why it is never pruned).
        let active = |units: &[Vec<f64>], _: Bound<'_>| pruned(units, Bound::BestOf(4));
        let active_lower = minimise_on_unit_cube(
            &[0.5; 3],
            CMAES_START_STEP,
            8,
            25,
            3,
            Weights::Active,
            active,
        )
        .unwrap();
        let active_true = minimise_on_unit_cube(
            &[0.5; 3],
            CMAES_START_STEP,
            8,
            25,
            3,
            Weights::Active,
            each(|u| Ok(valley(u))),
        )
        .unwrap();
        assert_ne!(active_lower, active_true);
    }

    #[test]
    fn reflection_folds_the_line_onto_the_unit_interval() {
        for (x, u) in [
            (0.25, 0.25),
            (1.25, 0.75),
            (-0.25, 0.25),
            (2.25, 0.25),
            (-1.5, 0.5),
        ] {
            assert!((reflect(x) - u).abs() < 1e-12, "{x} -> {}", reflect(x));
        }
        // Continuous at the faces: no jump where a step crosses a bound.
        for face in [0.0, 1.0, 2.0, -1.0] {
            assert!((reflect(face - 1e-9) - reflect(face + 1e-9)).abs() < 1e-8);
        }
    }
}
