//! The calibration objective: one plant (the fitted values) for every scene of the file, each
//! scene run on the file's `objective.seeds` panel-noise seeds per evaluation, and the
//! weighted mean of the observations' costs, averaged over the seeds:
//!
//! J = (1/K) Σₖ Jₖ,  Jₖ = Σ wᵢ cᵢₖ / Σ wᵢ
//!
//! over the metric targets (cᵢₖ from [`super::metric`]: a factor e off or a wrong flag costs 1)
//! and the trajectories (cᵢₖ from [`Recorded::cost`]: the normalised squared error of the
//! filtered positions, mean over both axes, less half its mean distance to the other seeds'
//! runs, so that the mean over k is the error of the plant's mean run and does not favour
//! plants whose runs vary less). Held-out observations (weight 0) are measured but do not
//! count.
//!
//! Why several seeds: the rig's run is one draw of its panel noise, which is never known, and
//! a fit against one draw of the twin's follows that draw (the objective at the true plant
//! is higher than at a wrong one that happens to match the noise). Averaged over K draws, J is
//! the expected cost of the observation under the twin's noise, and the same seeds for every
//! candidate (common random numbers: seed k of a scene is its own seed + k) keep two
//! candidates' difference free of the noise that the seeds share.

use super::file::{Calibration, Observed};
use super::metric::Measured;
use super::trajectory::Recorded;
use ballplate_lab::metrics::Metrics;
use ballplate_lab::runner;
use ballplate_lab::trace::TraceRow;
use rayon::prelude::*;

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

/// The runs of one candidate plant: every scene the observations need, on every seed.
#[derive(Clone)]
pub struct Sims {
    /// The (scene, trajectory seed) pairs run, in order.
    needed: Vec<(usize, Option<u64>)>,
    /// Half the plate per needed run [m]: the error of a period the twin did not reach.
    half: Vec<[f64; 2]>,
    /// Per seed, per needed run: metrics and trace.
    runs: Vec<Vec<(Metrics, Vec<TraceRow>)>>,
    /// The first seed's runs, named.
    first: Vec<SceneRun>,
}

impl Sims {
    /// How many seeds were run.
    pub fn seeds(&self) -> usize {
        self.runs.len()
    }

    /// The runs of the first `n` seeds alone: what [`simulate`] on `n` seeds gives.
    pub fn first_seeds(&self, n: usize) -> Sims {
        Sims {
            needed: self.needed.clone(),
            half: self.half.clone(),
            runs: self.runs[..n.min(self.runs.len())].to_vec(),
            first: self.first.clone(),
        }
    }

    /// Target `t` of `cal` as measured on every seed.
    pub fn measured<'a>(
        &'a self,
        cal: &'a Calibration,
        t: usize,
    ) -> impl Iterator<Item = Measured> + 'a {
        let target = &cal.targets[t];
        let j = self.index(target.scene, None);
        self.runs
            .iter()
            .map(move |r| target.metric.measure(&r[j].0))
    }

    fn index(&self, scene: usize, seed: Option<u64>) -> usize {
        self.needed
            .iter()
            .position(|&k| k == (scene, seed))
            .unwrap_or(0)
    }
}

/// The (scene, trajectory seed) pairs one seed of an evaluation runs, in order.
fn needed_runs(cal: &Calibration) -> Vec<(usize, Option<u64>)> {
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
    needed
}

/// Runs of one plant on one seed: every scene the observations need.
pub fn runs_per_seed(cal: &Calibration) -> usize {
    needed_runs(cal).len()
}

/// Runs every scene the observations of `cal` need on the plant `x`, on `seeds` panel-noise
/// seeds (seed k: the scene's or trajectory's own + k).
pub fn simulate(cal: &Calibration, x: &[f64], seeds: usize) -> Result<Sims, String> {
    simulate_seeds(cal, x, 0..seeds)
}

/// Jₖ of plant `x`, for a file without trajectories: its metric targets on seed k alone. Each
/// is what [`evaluation_of`] and [`objective_over`] compute for seed k from the runs of every
/// seed, bit for bit (a metric target's cost reads its own seed's run only), and is ≥ 0.
pub fn seed_objective(cal: &Calibration, x: &[f64], k: usize) -> Result<f64, String> {
    debug_assert!(cal.trajectories.is_empty());
    let sims = simulate_seeds(cal, x, k..k + 1)?;
    Ok(score(cal, &sims, 0, &[0], Rig::File).objective)
}

/// [`simulate`] on the seeds `seeds` (the first of them is index 0 of the runs).
fn simulate_seeds(
    cal: &Calibration,
    x: &[f64],
    seeds: std::ops::Range<usize>,
) -> Result<Sims, String> {
    let needed = needed_runs(cal);
    let first_seed = seeds.start;
    let seeds = seeds.len();
    let scenes: Vec<ballplate_lab::scene::Scene> = needed
        .iter()
        .map(|&(i, _)| cal.scene_with(i, x).map_err(|e| e.0))
        .collect::<Result<_, _>>()?;
    let mut sims = Sims {
        half: scenes
            .iter()
            .map(|s| [0.5 * s.plant.plate.width_m, 0.5 * s.plant.plate.height_m])
            .collect(),
        needed,
        runs: Vec::with_capacity(seeds),
        first: Vec::new(),
    };
    // Every (seed, scene) run in parallel too: a lone candidate (CMA-ES's first mean, a
    // profile's last values) then still keeps every core busy. Each run is deterministic, so
    // the order they finish in changes nothing.
    let pairs: Vec<(usize, usize)> = (0..seeds)
        .flat_map(|k| (0..scenes.len()).map(move |j| (k, j)))
        .collect();
    let done: Vec<ballplate_lab::RunResult> = pairs
        .par_iter()
        .map(|&(k, j)| {
            let scene = &scenes[j];
            let seed_k = sims.needed[j]
                .1
                .unwrap_or(scene.seed)
                .wrapping_add((first_seed + k) as u64);
            runner::run(scene, Some(seed_k)).map_err(|e| format!("{}: {e}", scene.name))
        })
        .collect::<Result<_, String>>()?;
    // In the order of `pairs`: seed by seed, scene by scene.
    let mut done = done.into_iter();
    for k in 0..seeds {
        let mut runs = Vec::with_capacity(scenes.len());
        for &(i, seed) in &sims.needed {
            let r = done.next().ok_or("a run went missing")?;
            if k == 0 {
                sims.first.push(SceneRun {
                    scene: i,
                    seed,
                    controller: r.controller.clone(),
                    metrics: r.metrics.clone(),
                    end: r.end.as_str().to_string(),
                });
            }
            runs.push((r.metrics, r.trace));
        }
        sims.runs.push(runs);
    }
    Ok(sims)
}

/// What a candidate's runs are compared with: the file's observations (the rig), or one seed
/// of another candidate's runs standing in for a rig (a pseudo-rig, for the intervals).
#[derive(Clone, Copy)]
pub enum Rig<'a> {
    /// The calibration file's targets and recorded trajectories.
    File,
    /// Seed `.1` of these runs, measured as the rig would be.
    Pseudo(&'a Sims, usize),
}

/// One seed's scores: per target the measured value and cost, per trajectory the NMSE and
/// cost, and the seed's objective Jₖ.
struct SeedScore {
    targets: Vec<(Measured, f64)>,
    trajectories: Vec<([f64; 2], f64)>,
    objective: f64,
}

/// Scores seed `k` of `sims` against `rig`, among the seeds `among` (which hold `k`) whose runs
/// give a trajectory's spread across seeds ([`Recorded::cost`]).
fn score(cal: &Calibration, sims: &Sims, k: usize, among: &[usize], rig: Rig<'_>) -> SeedScore {
    let runs = &sims.runs[k];
    let mut total = 0.0;
    let mut weights = 0.0;
    let mut targets = Vec::with_capacity(cal.targets.len());
    for t in &cal.targets {
        let metrics = &runs[sims.index(t.scene, None)].0;
        let measured = t.metric.measure(metrics);
        let cost = match rig {
            Rig::File => t.metric.cost(measured, t.observed, metrics.completed),
            Rig::Pseudo(p, q) => {
                let seen = t.metric.measure(&p.runs[q][p.index(t.scene, None)].0);
                match (seen, measured) {
                    (Measured::Flag(b), _) => {
                        t.metric
                            .cost(measured, Observed::Flag(b), metrics.completed)
                    }
                    (Measured::Number(Some(o)), _) => {
                        t.metric
                            .cost(measured, Observed::Number(o), metrics.completed)
                    }
                    // The pseudo-rig cannot give it (a settling time of a run that never
                    // settles): right when the candidate cannot either.
                    (Measured::Number(None), Measured::Number(None)) => 0.0,
                    (Measured::Number(None), _) => 1.0,
                }
            }
        };
        total += t.weight * cost;
        weights += t.weight;
        targets.push((measured, cost));
    }
    let mut trajectories = Vec::with_capacity(cal.trajectories.len());
    for t in &cal.trajectories {
        let j = sims.index(t.scene, t.seed);
        let traces: Vec<&[TraceRow]> = among
            .iter()
            .map(|&q| sims.runs[q][j].1.as_slice())
            .collect();
        let at = among.iter().position(|&q| q == k).unwrap_or(0);
        let (err, cost) = match rig {
            Rig::File => t.recorded.cost(&traces, at, sims.half[j]),
            Rig::Pseudo(p, q) => {
                let seen = &p.runs[q][p.index(t.scene, t.seed)].1;
                Recorded::of_trace(seen, t.recorded.t.len()).cost(&traces, at, sims.half[j])
            }
        };
        total += t.weight * cost;
        weights += t.weight;
        trajectories.push((err, cost));
    }
    SeedScore {
        targets,
        trajectories,
        objective: total / weights,
    }
}

/// The objective of `sims` against `rig` over the seeds `ks`: the mean of the per-seed
/// objectives.
pub fn objective_over(
    cal: &Calibration,
    sims: &Sims,
    ks: impl Iterator<Item = usize>,
    rig: Rig<'_>,
) -> f64 {
    let among: Vec<usize> = ks.collect();
    let sum: f64 = among
        .iter()
        .map(|&k| score(cal, sims, k, &among, rig).objective)
        .sum();
    sum / among.len().max(1) as f64
}

/// Runs every scene the observations need on the plant `x`, on every seed, and scores them.
pub fn evaluate(cal: &Calibration, x: &[f64]) -> Result<Evaluation, String> {
    let sims = simulate(cal, x, cal.seeds)?;
    Ok(evaluation_of(cal, sims))
}

/// The evaluation of a candidate's runs against the file's observations.
pub fn evaluation_of(cal: &Calibration, sims: Sims) -> Evaluation {
    let k_seeds = sims.seeds() as f64;
    let mut e = Evaluation {
        objective: 0.0,
        per_seed: Vec::with_capacity(sims.seeds()),
        targets: Vec::with_capacity(cal.targets.len()),
        flag_shares: vec![None; cal.targets.len()],
        trajectories: Vec::with_capacity(cal.trajectories.len()),
        runs: Vec::new(),
    };
    let among: Vec<usize> = (0..sims.seeds()).collect();
    for k in 0..sims.seeds() {
        let s = score(cal, &sims, k, &among, Rig::File);
        for (n, (t, (measured, cost))) in cal.targets.iter().zip(s.targets).enumerate() {
            if k == 0 {
                e.targets.push((measured, 0.0));
            }
            e.targets[n].1 += cost / k_seeds;
            if let Some(right) = flag_matches(measured, t.observed) {
                *e.flag_shares[n].get_or_insert(0.0) += f64::from(u8::from(right)) / k_seeds;
            }
        }
        for (n, (err, cost)) in s.trajectories.into_iter().enumerate() {
            if k == 0 {
                e.trajectories.push((err, 0.0));
            }
            e.trajectories[n].1 += cost / k_seeds;
        }
        e.per_seed.push(s.objective);
    }
    e.objective = e.per_seed.iter().sum::<f64>() / k_seeds;
    e.runs = sims.first;
    e
}

/// True when a measured flag or number agrees with the observation in kind and, for flags,
/// in value; for numbers, when both exist.
pub fn flag_matches(measured: Measured, observed: Observed) -> Option<bool> {
    match (measured, observed) {
        (Measured::Flag(a), Observed::Flag(b)) => Some(a == b),
        _ => None,
    }
}
