//! The calibration objective: one plant (the fitted values) for every scene of the file, each
//! scene run once per evaluation, and the weighted mean of the observations' costs:
//!
//! J = Σ wᵢ cᵢ / Σ wᵢ
//!
//! over the metric targets (cᵢ from [`super::metric`]: a factor e off or a wrong flag costs 1)
//! and the trajectories (cᵢ = the mean over both axes of the normalised squared error of the
//! filtered positions, [`super::trajectory`]). Held-out observations (weight 0) are measured
//! but do not count.

use super::file::{Calibration, Observed};
use super::metric::Measured;
use crate::metrics::Metrics;
use crate::runner;

/// One scene's run inside an evaluation.
#[derive(Clone, Debug)]
pub struct SceneRun {
    /// Index into [`Calibration::scenes`].
    pub scene: usize,
    /// The seed it ran with (`None`: the scene's own).
    pub seed: Option<u64>,
    /// The controller's name.
    pub controller: String,
    /// What the run measured.
    pub metrics: Metrics,
    /// How the run ended (`End::as_str`).
    pub end: String,
}

/// Everything one evaluation measured.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// The weighted sum of the costs, the number the search minimises.
    pub objective: f64,
    /// Per target: measured value and cost.
    pub targets: Vec<(Measured, f64)>,
    /// Per trajectory: NMSE [x, y] and cost.
    pub trajectories: Vec<([f64; 2], f64)>,
    /// The runs the evaluation made.
    pub runs: Vec<SceneRun>,
}

/// Runs every scene the observations need on the plant `x` and scores them.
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
    let mut runs = Vec::with_capacity(needed.len());
    let mut traces = Vec::with_capacity(needed.len());
    for &(i, seed) in &needed {
        let scene = cal.scene_with(i, x).map_err(|e| e.0)?;
        let r = runner::run(&scene, seed).map_err(|e| format!("{}: {e}", scene.name))?;
        runs.push(SceneRun {
            scene: i,
            seed,
            controller: r.controller.clone(),
            metrics: r.metrics.clone(),
            end: r.end.as_str().to_string(),
        });
        let half = [
            0.5 * scene.plant.plate.width_m,
            0.5 * scene.plant.plate.height_m,
        ];
        traces.push((r.trace, half));
    }
    let find = |scene: usize, seed: Option<u64>| {
        needed.iter().position(|&k| k == (scene, seed)).unwrap_or(0)
    };

    let mut total = 0.0;
    let mut weights = 0.0;
    let mut targets = Vec::with_capacity(cal.targets.len());
    for t in &cal.targets {
        let run = &runs[find(t.scene, None)];
        let measured = t.metric.measure(&run.metrics);
        let cost = t.metric.cost(measured, t.observed, run.metrics.completed);
        total += t.weight * cost;
        weights += t.weight;
        targets.push((measured, cost));
    }
    let mut trajectories = Vec::with_capacity(cal.trajectories.len());
    for t in &cal.trajectories {
        let (trace, half) = &traces[find(t.scene, t.seed)];
        let e = t.recorded.nmse(trace, *half);
        let cost = 0.5 * (e[0] + e[1]);
        total += t.weight * cost;
        weights += t.weight;
        trajectories.push((e, cost));
    }
    Ok(Evaluation {
        objective: total / weights,
        targets,
        trajectories,
        runs,
    })
}

/// True when a measured flag or number agrees with the observation in kind and, for flags,
/// in value; for numbers, when both exist.
pub fn flag_matches(measured: Measured, observed: Observed) -> Option<bool> {
    match (measured, observed) {
        (Measured::Flag(a), Observed::Flag(b)) => Some(a == b),
        _ => None,
    }
}
