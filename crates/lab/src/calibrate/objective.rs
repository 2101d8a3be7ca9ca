//! The calibration objective: one plant (the fitted values) for every scene of the file, each
//! scene run on the file's `objective.seeds` panel-noise seeds per evaluation, and the
//! weighted mean of the observations' costs, averaged over the seeds:
//!
//! J = (1/K) Σₖ Jₖ,  Jₖ = Σ wᵢ cᵢₖ / Σ wᵢ
//!
//! over the metric targets (cᵢₖ from [`super::metric`]: a factor e off or a wrong flag costs 1)
//! and the trajectories (cᵢₖ = the mean over both axes of the normalised squared error of the
//! filtered positions, [`super::trajectory`]). Held-out observations (weight 0) are measured
//! but do not count.
//!
//! Why several seeds: the rig's run is one draw of its panel noise, which is never known, and
//! a fit against one draw of the twin's follows that draw (the objective at the true plant
//! is higher than at a wrong one that happens to match the noise). Averaged over K draws, J is
//! the expected cost of the observation under the twin's noise, and the same seeds for every
//! candidate (common random numbers: seed k of a scene is its own seed + k) keep two
//! candidates' difference free of the noise that the seeds share.

use super::file::{Calibration, Observed};
use super::metric::Measured;
use crate::metrics::Metrics;
use crate::runner;
use crate::trace::TraceRow;

/// One scene's run inside an evaluation.
#[derive(Clone, Debug)]
pub struct SceneRun {
    /// Index into [`Calibration::scenes`].
    pub scene: usize,
    /// The trajectory's panel-noise seed, `None` for the scene's own.
    pub seed: Option<u64>,
    /// The controller's name, as `ballplate run --json` gives it.
    pub controller: String,
    /// The run's metrics.
    pub metrics: Metrics,
    /// How the run ended.
    pub end: String,
}

/// Everything one evaluation measured.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// J, the mean over the seeds.
    pub objective: f64,
    /// Jₖ per seed, in seed order.
    pub per_seed: Vec<f64>,
    /// Per target: the value measured on the first seed (the scene's own, as `ballplate run`
    /// gives it) and the cost averaged over the seeds.
    pub targets: Vec<(Measured, f64)>,
    /// Per flag target, the share of seeds on which the measured flag matches the observed
    /// one (`None` for a number).
    pub flag_shares: Vec<Option<f64>>,
    /// Per trajectory: NMSE [x, y] on the first seed and the cost averaged over the seeds.
    pub trajectories: Vec<([f64; 2], f64)>,
    /// The runs on the first seed.
    pub runs: Vec<SceneRun>,
}

impl Evaluation {
    /// The standard deviation of Jₖ over the seeds: the objective's own noise (0 for one seed).
    pub fn spread(&self) -> f64 {
        let k = self.per_seed.len() as f64;
        if k < 2.0 {
            return 0.0;
        }
        let mean = self.per_seed.iter().sum::<f64>() / k;
        (self
            .per_seed
            .iter()
            .map(|j| (j - mean).powi(2))
            .sum::<f64>()
            / (k - 1.0))
            .sqrt()
    }
}

/// Runs every scene the observations need on the plant `x`, on every seed, and scores them.
pub fn evaluate(cal: &Calibration, x: &[f64]) -> Result<Evaluation, String> {
    let mut needed: Vec<(usize, Option<u64>)> = Vec::new();
    for t in &cal.targets {
        if !needed.contains(&(t.scene, None)) {
            needed.push((t.scene, None));
        }
    }
    for t in &cal.trajectories {
        if !needed.contains(&(t.scene, t.seed)) {
            needed.push((t.scene, t.seed));
        }
    }
    let find = |scene: usize, seed: Option<u64>| {
        needed.iter().position(|&k| k == (scene, seed)).unwrap_or(0)
    };
    let scenes: Vec<crate::scene::Scene> = needed
        .iter()
        .map(|&(i, _)| cal.scene_with(i, x).map_err(|e| e.0))
        .collect::<Result<_, _>>()?;

    let weights: f64 = cal
        .targets
        .iter()
        .map(|t| t.weight)
        .chain(cal.trajectories.iter().map(|t| t.weight))
        .sum();
    let k_seeds = cal.seeds as f64;
    let mut e = Evaluation {
        objective: 0.0,
        per_seed: Vec::with_capacity(cal.seeds),
        targets: Vec::with_capacity(cal.targets.len()),
        flag_shares: vec![None; cal.targets.len()],
        trajectories: Vec::with_capacity(cal.trajectories.len()),
        runs: Vec::with_capacity(needed.len()),
    };
    for k in 0..cal.seeds {
        let mut runs: Vec<(Metrics, Vec<TraceRow>)> = Vec::with_capacity(needed.len());
        for (scene, &(i, seed)) in scenes.iter().zip(&needed) {
            let seed_k = seed.unwrap_or(scene.seed).wrapping_add(k as u64);
            let r = runner::run(scene, Some(seed_k)).map_err(|e| format!("{}: {e}", scene.name))?;
            if k == 0 {
                e.runs.push(SceneRun {
                    scene: i,
                    seed,
                    controller: r.controller.clone(),
                    metrics: r.metrics.clone(),
                    end: r.end.as_str().to_string(),
                });
            }
            runs.push((r.metrics, r.trace));
        }
        let mut total = 0.0;
        for (n, t) in cal.targets.iter().enumerate() {
            let metrics = &runs[find(t.scene, None)].0;
            let measured = t.metric.measure(metrics);
            let cost = t.metric.cost(measured, t.observed, metrics.completed);
            total += t.weight * cost;
            if k == 0 {
                e.targets.push((measured, 0.0));
            }
            e.targets[n].1 += cost / k_seeds;
            if let Some(right) = flag_matches(measured, t.observed) {
                *e.flag_shares[n].get_or_insert(0.0) += f64::from(u8::from(right)) / k_seeds;
            }
        }
        for (n, t) in cal.trajectories.iter().enumerate() {
            let j = find(t.scene, t.seed);
            let half = [
                0.5 * scenes[j].plant.plate.width_m,
                0.5 * scenes[j].plant.plate.height_m,
            ];
            let err = t.recorded.nmse(&runs[j].1, half);
            let cost = 0.5 * (err[0] + err[1]);
            total += t.weight * cost;
            if k == 0 {
                e.trajectories.push((err, 0.0));
            }
            e.trajectories[n].1 += cost / k_seeds;
        }
        e.per_seed.push(total / weights);
    }
    e.objective = e.per_seed.iter().sum::<f64>() / k_seeds;
    Ok(e)
}

/// True when a measured flag or number agrees with the observation in kind and, for flags,
/// in value; for numbers, when both exist.
pub fn flag_matches(measured: Measured, observed: Observed) -> Option<bool> {
    match (measured, observed) {
        (Measured::Flag(a), Observed::Flag(b)) => Some(a == b),
        _ => None,
    }
}
