//! The search: argmin's particle swarm (Zambrano-Bigiarini et al., SPSO 2011) over the fitted
//! parameters scaled to [0, 1], each swarm's evaluations in parallel on a rayon pool of
//! `jobs` threads. Deterministic for a given seed: the swarm's random numbers come from one
//! seeded generator and every evaluation is a deterministic run, whatever thread runs it.

use super::file::Calibration;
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
            .map(|(f, u)| f.min + u.clamp(0.0, 1.0) * f.range())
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

/// Runs the swarm; returns the best plant values found and its objective.
pub(super) fn search(problem: Problem<'_>, seed: u64) -> Result<(Vec<f64>, f64, usize), String> {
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
