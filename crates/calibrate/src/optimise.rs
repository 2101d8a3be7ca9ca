//! The search over the fitted parameters scaled to [0, 1]: argmin's particle swarm
//! (Zambrano-Bigiarini et al., SPSO 2011) or CMA-ES (Hansen, "The CMA Evolution Strategy: A
//! Tutorial", 2016; the `cmaes` crate), each generation's evaluations in parallel on a rayon
//! pool of `jobs` threads. Deterministic for a given seed: the search's random numbers come
//! from one seeded generator and every evaluation is a deterministic run, whatever thread
//! runs it.

use super::file::{Calibration, Method};
use super::objective;
use argmin::core::{CostFunction, Error, Executor, State};
use argmin::solver::particleswarm::ParticleSwarm;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::SeedableRng;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// How far the search has come.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Objective evaluations done.
    pub evaluations: usize,
    /// Evaluations the search plans in all.
    pub planned: usize,
    /// The best objective so far (NaN when no search runs: an assessment at given values).
    pub best: f64,
}

/// The objective on the unit cube, counting evaluations and reporting progress.
pub(super) struct Problem<'a> {
    pub cal: &'a Calibration,
    pub evaluations: AtomicUsize,
    pub planned: usize,
    pub best: Mutex<f64>,
    pub progress: &'a (dyn Fn(Progress) + Sync),
    /// Raised from outside to stop (Ctrl-C): evaluations not yet begun fail with [`STOPPED`].
    pub stop: Option<&'a AtomicBool>,
}

/// The error of an evaluation refused because a stop was asked for.
pub const STOPPED: &str = "stopped before the calibration finished";

impl Problem<'_> {
    /// The plant values of a point of the unit cube.
    pub fn values(&self, unit: &[f64]) -> Vec<f64> {
        self.cal
            .fit
            .iter()
            .zip(unit)
            .map(|(f, u)| f.at_fraction(*u))
            .collect()
    }

    pub fn objective(&self, values: &[f64]) -> Result<f64, String> {
        if self.stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
            return Err(STOPPED.into());
        }
        let j = objective::evaluate(self.cal, values)?.objective;
        let evaluations = self.evaluations.fetch_add(1, Ordering::Relaxed) + 1;
        let best = match self.best.lock() {
            Ok(mut b) => {
                *b = b.min(j);
                *b
            }
            Err(_) => j,
        };
        (self.progress)(Progress {
            evaluations,
            planned: self.planned,
            best,
        });
        Ok(j)
    }
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, unit: &Vec<f64>) -> Result<f64, Error> {
        self.objective(&self.values(unit)).map_err(Error::msg)
    }
}

/// CMA-ES's first step, as a share of each parameter's bounds: the search starts at their
/// centre and its first generation reaches about ±0.3 of them, so most of its candidates
/// fall inside (the tutorial's advice: the optimum within mean ± 2σ per coordinate).
pub const CMAES_START_STEP: f64 = 0.3;

/// Runs the file's search; returns the best plant values found, its objective and the
/// evaluations made.
pub(super) fn search(problem: Problem<'_>, seed: u64) -> Result<(Vec<f64>, f64, usize), String> {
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

fn cmaes(problem: Problem<'_>, seed: u64) -> Result<(Vec<f64>, f64, usize), String> {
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
        |unit| problem.objective(&problem.values(unit)),
    )?;
    Ok((
        problem.values(&unit),
        cost,
        problem.evaluations.load(Ordering::Relaxed),
    ))
}

/// CMA-ES on the unit cube from `mean` with a first step of `step`: `population` candidates
/// a generation, at most `generations` generations, evaluated in parallel on the current
/// rayon pool, after `mean` itself. Returns the best point evaluated and its value, so a
/// search started at an earlier fit never ends worse than it began (on this objective). An
/// evaluation's error (a stop, a scene that fails) ends the search and is returned.
pub(super) fn minimise_on_unit_cube(
    mean: &[f64],
    step: f64,
    population: usize,
    generations: usize,
    seed: u64,
    f: impl Fn(&[f64]) -> Result<f64, String> + Sync,
) -> Result<(Vec<f64>, f64), String> {
    // The mean itself first: CMA-ES samples around it and need not evaluate it.
    let at_mean = f(mean)?;
    // CMA-ES hears of an error as an invalid value and stops; the error is kept here.
    let failure: Mutex<Option<String>> = Mutex::new(None);
    let objective = |x: &cmaes::DVector<f64>| -> f64 {
        let unit: Vec<f64> = x.iter().map(|&u| reflect(u)).collect();
        match f(&unit) {
            Ok(j) if j.is_finite() => j,
            Ok(j) => {
                if let Ok(mut e) = failure.lock() {
                    e.get_or_insert(format!("the objective was {j} at {unit:?}"));
                }
                f64::NAN
            }
            Err(error) => {
                if let Ok(mut e) = failure.lock() {
                    e.get_or_insert(error);
                }
                f64::NAN
            }
        }
    };
    let mut state = cmaes::CMAESOptions::new(mean.to_vec(), step)
        .population_size(population)
        .max_generations(generations)
        .seed(seed)
        .build(objective)
        .map_err(|e| format!("CMA-ES refused its options: {e:?}"))?;
    let _ = state.run_parallel();
    let best = state.overall_best_individual().map(|b| {
        (
            b.point.iter().map(|&u| reflect(u)).collect::<Vec<f64>>(),
            b.value,
        )
    });
    drop(state);
    if let Some(e) = failure.into_inner().map_err(|_| "an evaluation panicked")? {
        return Err(e);
    }
    match best {
        Some((point, value)) if value < at_mean => Ok((point, value)),
        _ if at_mean.is_finite() => Ok((mean.to_vec(), at_mean)),
        _ => Err(format!("the objective was {at_mean} at {mean:?}")),
    }
}

/// Runs the swarm; returns the best plant values found and its objective.
fn swarm(problem: Problem<'_>, seed: u64) -> Result<(Vec<f64>, f64, usize), String> {
    let cal = problem.cal;
    let d = cal.fit.len();
    let swarm = ParticleSwarm::new((vec![0.0; d], vec![1.0; d]), cal.particles)
        .with_rng_generator(Xoshiro256PlusPlus::seed_from_u64(seed));
    let iterations = cal.iterations;
    let result = Executor::new(problem, swarm)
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
        .as_ref()
        .ok_or("the optimiser lost its problem")?;
    Ok((
        problem.values(&best),
        cost,
        problem.evaluations.load(Ordering::Relaxed),
    ))
}

#[cfg(test)]
mod tests {
    use super::{CMAES_START_STEP, minimise_on_unit_cube, reflect};
    use std::sync::atomic::{AtomicUsize, Ordering};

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
        let (best, value) =
            minimise_on_unit_cube(&[0.5; 3], CMAES_START_STEP, 8, 60, 5, f).unwrap();
        assert!(value < 1e-5, "value {value} at {best:?}");
        assert!(
            (best[0] - 0.97).abs() < 2e-3 && (best[1] - 0.04).abs() < 2e-3,
            "{best:?}"
        );
        // At most the generations asked for, after the start.
        assert!(calls.load(Ordering::Relaxed) <= 1 + 8 * 60);
        // The same seed, the same search.
        let again = minimise_on_unit_cube(&[0.5; 3], CMAES_START_STEP, 8, 60, 5, |u| Ok(valley(u)))
            .unwrap();
        assert_eq!((best, value), again);
    }

    #[test]
    fn cmaes_starts_at_the_given_mean_with_the_given_step() {
        let first: std::sync::Mutex<Vec<Vec<f64>>> = std::sync::Mutex::new(Vec::new());
        let start = [0.8, 0.1, 0.5];
        let (best, _) = minimise_on_unit_cube(&start, 0.02, 6, 3, 2, |u| {
            first.lock().unwrap().push(u.to_vec());
            Ok(valley(u))
        })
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
        let (best, value) = minimise_on_unit_cube(&floor, 0.2, 6, 3, 2, |u| Ok(valley(u))).unwrap();
        assert_eq!((best, value), (floor.to_vec(), valley(&floor)));
    }

    #[test]
    fn an_evaluation_error_ends_the_search_with_that_error() {
        let calls = AtomicUsize::new(0);
        let r = minimise_on_unit_cube(&[0.5; 2], CMAES_START_STEP, 6, 50, 1, |u| {
            if calls.fetch_add(1, Ordering::Relaxed) >= 10 {
                Err("stopped".to_string())
            } else {
                Ok(u[0])
            }
        });
        assert_eq!(r, Err("stopped".to_string()));
        // It stopped within the generation the error came in (the start, then 6 a generation).
        assert!(calls.load(Ordering::Relaxed) <= 19);
        let r = minimise_on_unit_cube(&[0.5; 2], CMAES_START_STEP, 6, 50, 1, |_| Ok(f64::NAN));
        assert!(r.unwrap_err().contains("NaN"));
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
