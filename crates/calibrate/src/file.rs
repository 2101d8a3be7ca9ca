//! The calibration file: which plant keys to fit within which physical bounds, and what was
//! observed on the rig (metric targets and recorded trajectories). Everything is checked when
//! the file is loaded, before any physics runs; an error is one line naming the file, the
//! entry and what was expected.
//!
//! ```toml
//! [objective]               # optional
//! seeds = 4                 # panel-noise seeds each candidate runs on (default 1)
//!
//! [optimiser]               # optional
//! method = "swarm"          # or "cmaes" (see `Method`)
//! particles = 24            # candidates per generation: swarm size, or CMA-ES's population
//! iterations = 30           # generations after the initial one
//! weights = "active"        # CMA-ES only: or "positive" (see `Weights`)
//!
//! [optimiser.search_twin]   # optional: a cheaper twin for the search alone (see `SearchTwin`)
//! dt_s = 0.005
//! solver_iterations = 1
//!
//! [[fit]]
//! key = "plant.ball.viscous_rolling_s"   # a plant.* scene key; `name[i]` fits one component
//! min = 0.0
//! max = 1.0
//! source = "why these bounds"            # optional, copied to the report
//!
//! [[target]]
//! scene = "../paper/fig05_mpc3.toml"     # relative to this file
//! metric = "ise.x"                       # see `Metric`
//! value = 373.7                          # a number, or true/false for flags
//! weight = 1.0                           # optional; 0 = held out: reported, not fitted
//!
//! [[candidate]]                           # an experiment not yet run on the rig, for --suggest
//! scene = "lqr2_lean_probe.toml"         # relative to this file
//!
//! [[prediction]]                          # a scene not run on the rig: the report predicts it
//! scene = "../paper/fig12_lqr3.toml"     # relative to this file
//! metrics = ["ise", "settles.x"]         # as for [[target]]
//!
//! [[trajectory]]
//! scene = "step_run.toml"
//! csv = "rig_step_run.csv"               # ballplate's run CSV schema
//! seed = 7                               # optional panel-noise seed of the simulated run
//! ```

use super::metric::Metric;
use super::trajectory::{self, Recorded};
use ballplate_lab::overrides::{self, Override};
use ballplate_lab::scene::{Scene, SceneError};
use schemars::JsonSchema;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A calibration file: plant keys to fit within physical bounds, and what the rig showed.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFile {
    /// What the calibration fits, copied to the report.
    #[serde(default)]
    description: String,
    /// A plant file (relative to this file) applied to every scene before `--plant`, `--set`
    /// and the fitted keys: the keys this model holds fixed where the scenes' own plant
    /// differs (a model fitted before a mechanism was adopted keeps it neutral here).
    #[serde(default)]
    plant: Option<PathBuf>,
    /// How each candidate plant is judged.
    #[serde(default)]
    objective: RawObjective,
    /// Settings of the search.
    #[serde(default)]
    optimiser: RawOptimiser,
    /// The plant keys to fit, each within bounds a data sheet or a measurement gives.
    #[serde(default)]
    fit: Vec<RawFit>,
    /// Metrics observed on the rig (or in the paper's tables).
    #[serde(default)]
    target: Vec<RawTarget>,
    /// Recorded runs of the rig, compared sample by sample.
    #[serde(default)]
    trajectory: Vec<RawTrajectory>,
    /// Experiments not yet run on the rig, ranked by `--suggest`.
    #[serde(default)]
    candidate: Vec<RawCandidate>,
    /// Scenes not run on the rig whose metrics the report predicts, with their spread.
    #[serde(default)]
    prediction: Vec<RawPrediction>,
}

/// A scene whose metrics the plausible plants predict.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawPrediction {
    /// Its scene, relative to this file.
    scene: PathBuf,
    /// The metrics to predict, named as a `[[target]]`'s (`ise`, `settles.x`, …).
    metrics: Vec<String>,
}

/// An experiment one could run next.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawCandidate {
    /// Its scene (controller, set-points, duration), relative to this file.
    scene: PathBuf,
}

/// How each candidate plant is judged.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
struct RawObjective {
    /// Panel-noise seeds each candidate runs every scene on: seed k is the scene's (or the
    /// trajectory's) own seed + k, the same for every candidate. The objective is the mean
    /// over them, and its spread over them is the objective's own noise. Default 1.
    #[schemars(extend("x-unit" = "1", "minimum" = 1, "maximum" = 64))]
    seeds: usize,
}

impl Default for RawObjective {
    fn default() -> Self {
        Self { seeds: 1 }
    }
}

/// Settings of the search.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
struct RawOptimiser {
    /// The search: `swarm` (argmin's particle swarm) or `cmaes` (CMA-ES, Hansen's covariance
    /// matrix adaptation). Default `swarm`.
    method: Method,
    /// Candidates evaluated per generation, in parallel: the swarm's particles, or CMA-ES's
    /// population λ. Default 24.
    #[schemars(extend("x-unit" = "1", "minimum" = 2, "maximum" = 1000))]
    particles: usize,
    /// Generations after the initial one (CMA-ES may end sooner, once its steps fall below
    /// what changes the objective). Default 30.
    #[schemars(extend("x-unit" = "1", "maximum" = 10000))]
    iterations: u64,
    /// CMA-ES only: a plant file (relative to this file, as `calibrate` writes one) whose
    /// values of the fitted keys are the search's first mean, to refine an earlier fit.
    /// Unset: the centre of the bounds.
    start: Option<PathBuf>,
    /// CMA-ES only: its first step, as a share of each parameter's bounds. Default 0.3 (from
    /// the centre, most candidates fall inside the bounds); smaller from a `start` that is
    /// already near the fit.
    #[schemars(extend("x-unit" = "1", "exclusiveMinimum" = 0, "maximum" = 1))]
    step: f64,
    /// CMA-ES only: how a generation's ranked candidates weigh in its update (see
    /// `Weights`). Default `active`.
    weights: Weights,
    /// The twin the search judges its candidates on, when it is not the scenes' own (see
    /// `SearchTwin`). Unset: the scenes' own twin throughout.
    search_twin: Option<SearchTwin>,
}

impl Default for RawOptimiser {
    fn default() -> Self {
        Self {
            method: Method::Swarm,
            particles: 24,
            iterations: 30,
            start: None,
            step: super::optimise::CMAES_START_STEP,
            weights: Weights::Active,
            search_twin: None,
        }
    }
}

/// A cheaper twin for the search alone, a screening model: every candidate the search
/// evaluates runs with this physics step and these solver iterations, and the plant it ends at
/// is then assessed on the scenes' own twin: the fit's objective, the profile, the intervals,
/// the predictions and the suggestions. It changes which plant the search ends at (within what
/// `bench/README.md`, "A cheaper twin for the search", measured), never what the report
/// computes at that plant. Validated for fits to metric targets (the paper fit); a fit to
/// `[[trajectory]]` logs, which decide parameters more finely, left the scenes' own twin's
/// intervals on a synthetic case with every step tried (2.5, 5 and 10 ms), and `calibrate`
/// warns of it.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, JsonSchema, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct SearchTwin {
    /// The search's physics step (`plant.physics.dt_s`); it must divide the control period.
    #[schemars(extend("x-unit" = "s", "exclusiveMinimum" = 0, "maximum" = 0.01))]
    pub dt_s: f64,
    /// The search's Rapier solver iterations (`plant.physics.solver_iterations`).
    #[schemars(extend("x-unit" = "1", "minimum" = 1, "maximum" = 64))]
    pub solver_iterations: u32,
}

impl SearchTwin {
    /// The scene keys that make a scene run on this twin.
    fn overrides(&self) -> [Override; 2] {
        [
            Override {
                key: "plant.physics.dt_s".into(),
                value: toml::Value::Float(self.dt_s),
            },
            Override {
                key: "plant.physics.solver_iterations".into(),
                value: toml::Value::Integer(i64::from(self.solver_iterations)),
            },
        ]
    }
}

/// How the fitted values are searched for within their bounds (scaled to the unit cube).
///
/// `swarm`: argmin's particle swarm (SPSO 2011), robust on rugged objectives, but it spends as
/// many evaluations late in the search as early. `cmaes`: CMA-ES (the `cmaes` crate), a
/// Gaussian search distribution whose mean, step size and covariance follow the best
/// candidates of each generation; it starts at the centre of the bounds with a step of
/// 0.3 of each range (`step`; or at the values of a `start` plant file) and learns which
/// parameters trade off.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, JsonSchema, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    // (No doc comments on the variants: the schema then lists them as one `enum`.)
    #[allow(missing_docs)]
    Swarm,
    #[allow(missing_docs)]
    Cmaes,
}

/// How CMA-ES weighs a generation's candidates, ranked by their objective, in its update.
///
/// `active`: the `cmaes` crate's default, active CMA-ES (Jastrebski & Arnold 2006): the best
/// half pull the mean and the covariance toward them, the worst half push the covariance away,
/// each by its rank, so every candidate's rank counts and each must be evaluated to the end.
/// `positive`: standard CMA-ES (Hansen's tutorial, 2016): only the best half count, and the
/// search ends on its generation count or its step size, never on the spread of the
/// objective's values; a candidate whose runs so far already cost more than the
/// half's worst cannot change the search, and its remaining runs are skipped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, JsonSchema, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Weights {
    // (No doc comments on the variants: the schema then lists them as one `enum`.)
    #[allow(missing_docs)]
    Active,
    #[allow(missing_docs)]
    Positive,
}

/// One fitted key and its bounds.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawFit {
    /// A `plant.*` scene key; `name[i]` fits one component.
    key: String,
    /// Lower bound, in the key's own unit (see `ballplate scene --defaults`).
    #[schemars(extend("x-unit" = "the key's"))]
    min: f64,
    /// Upper bound, above `min`, in the key's own unit.
    #[schemars(extend("x-unit" = "the key's"))]
    max: f64,
    /// Where the bounds come from, copied to the report.
    #[serde(default)]
    source: String,
}

/// One observed metric.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawTarget {
    /// The scene that produced it, relative to this file.
    scene: PathBuf,
    /// The metric (`ise.x`, `settling_avg.y`, `settles.x`, … see `scenes/calibration/README.md`).
    metric: String,
    /// The observed value: a number, or true/false for flags.
    #[schemars(
        with = "serde_json::Value",
        extend("type" = ["number", "boolean"], "x-unit" = "the metric's")
    )]
    value: toml::Value,
    /// Weight in the objective; 0 = held out (reported, not fitted). Default 1.
    #[serde(default = "one")]
    #[schemars(extend("x-unit" = "1", "minimum" = 0))]
    weight: f64,
}

/// One recorded run.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawTrajectory {
    /// The scene of the run, relative to this file.
    scene: PathBuf,
    /// The recorded run, in ballplate's run CSV schema, relative to this file.
    csv: PathBuf,
    /// Weight in the objective. Default 1.
    #[serde(default = "one")]
    #[schemars(extend("x-unit" = "1", "minimum" = 0))]
    weight: f64,
    /// Panel-noise seed of the simulated run. Default: the scene's.
    #[schemars(extend("x-unit" = "1"))]
    seed: Option<u64>,
}

fn one() -> f64 {
    1.0
}

/// One fitted parameter: a plant key and its physical bounds.
#[derive(Clone, Debug)]
pub struct FitParam {
    /// The `plant.*` key the parameter sets.
    pub key: String,
    /// Lower bound of the search.
    pub min: f64,
    /// Upper bound of the search.
    pub max: f64,
    /// Where the bounds come from.
    pub source: String,
}

impl FitParam {
    /// The value a fraction `u` of the way from `min` to `max` (0 and 1 give the bounds
    /// themselves: min + 1 · (max − min) can round one ulp past max, which the scene's own
    /// bound check would then refuse).
    pub fn at_fraction(&self, u: f64) -> f64 {
        (self.min + u.clamp(0.0, 1.0) * self.range()).clamp(self.min, self.max)
    }

    /// The width of the bounds.
    pub fn range(&self) -> f64 {
        self.max - self.min
    }
}

/// The overrides that set the fitted parameters `fit` to the values `x`.
pub fn fit_overrides(fit: &[FitParam], x: &[f64]) -> Vec<Override> {
    fit.iter()
        .zip(x)
        .map(|(f, v)| Override {
            key: f.key.clone(),
            value: toml::Value::Float(*v),
        })
        .collect()
}

/// The name of each fitted parameter in reports: its key.
pub fn fit_names(fit: &[FitParam]) -> Vec<String> {
    fit.iter().map(|f| f.key.clone()).collect()
}

/// What was observed: a number or a flag.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Observed {
    /// A measured value (an ISE, a settling time).
    Number(f64),
    /// A yes or no (settled, the ball kept).
    Flag(bool),
}

impl Observed {
    /// As a report's JSON gives it: a number or a flag.
    pub fn json(self) -> serde_json::Value {
        match self {
            Observed::Number(x) => serde_json::json!(x),
            Observed::Flag(b) => serde_json::json!(b),
        }
    }
}

/// A metric the rig showed in one scene.
#[derive(Clone, Debug)]
pub struct Target {
    /// Index into [`Calibration::scenes`].
    pub scene: usize,
    /// What was measured.
    pub metric: Metric,
    /// What the rig showed.
    pub observed: Observed,
    /// 0 = held out: measured and reported, not part of the objective.
    pub weight: f64,
}

/// A recorded run the twin should reproduce sample by sample.
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// Index into [`Calibration::scenes`].
    pub scene: usize,
    /// The recorded run's CSV.
    pub csv: PathBuf,
    /// Its samples.
    pub recorded: Recorded,
    /// Weight of its cost in the objective (0 = held out).
    pub weight: f64,
    /// Panel-noise seed of the simulated run (the scene's own when unset).
    pub seed: Option<u64>,
}

/// A scene the observations refer to, as text (the fit's overrides are applied per
/// evaluation).
#[derive(Clone, Debug)]
pub struct SceneSource {
    /// The scene file.
    pub path: PathBuf,
    /// Its text.
    pub text: String,
    /// The scene as the file says, without the fit (for names and defaults).
    pub scene: Scene,
}

/// A scene not run on the rig, and the metrics the report predicts for it.
#[derive(Clone, Debug)]
pub struct PredictionScene {
    /// The scene.
    pub source: SceneSource,
    /// The metrics, each with its name as the file gives it.
    pub metrics: Vec<(String, Metric)>,
}

/// A loaded, checked calibration.
#[derive(Clone, Debug)]
pub struct Calibration {
    /// The calibration file.
    pub path: PathBuf,
    /// What it fits, in words.
    pub description: String,
    /// The search.
    pub method: Method,
    /// Candidates per generation.
    pub particles: usize,
    /// Generations after the initial one.
    pub iterations: u64,
    /// CMA-ES's first mean, in the order of `fit` (`None`: the centre of the bounds).
    pub start: Option<Vec<f64>>,
    /// CMA-ES's first step, as a share of each range.
    pub step: f64,
    /// CMA-ES's weights.
    pub weights: Weights,
    /// Skip the runs that cannot change the search ([`crate::generation`]); not read from
    /// the file (true), it changes no value: turned off only to show that it does not.
    pub prune: bool,
    /// Panel-noise seeds each candidate runs on ([`super::objective`]).
    pub seeds: usize,
    /// The plant keys fitted, with their bounds.
    pub fit: Vec<FitParam>,
    /// The scenes the observations refer to.
    pub scenes: Vec<SceneSource>,
    /// The metrics the rig showed.
    pub targets: Vec<Target>,
    /// The recorded runs to reproduce.
    pub trajectories: Vec<Trajectory>,
    /// Experiments not yet run on the rig (`[[candidate]]`), for `--suggest`.
    pub candidates: Vec<SceneSource>,
    /// Scenes whose metrics the report predicts (`[[prediction]]`).
    pub predictions: Vec<PredictionScene>,
    /// Applied to every scene before the fit: the file's `plant`, then `--plant` and `--set`.
    pub base: Vec<Override>,
    /// The twin the search judges its candidates on (`[optimiser.search_twin]`), when it is
    /// not the scenes' own.
    pub search_twin: Option<SearchTwin>,
    /// This is the search's calibration ([`Calibration::for_search`]): its scenes run on
    /// `search_twin`, and the journal keeps its values apart from the scenes' own twin's.
    pub on_search_twin: bool,
}

impl Calibration {
    /// Reads and checks a calibration file; `base` overrides (from `--plant` and `--set`)
    /// apply to every scene before the fitted keys.
    pub fn load(path: &Path, base: &[Override]) -> Result<Calibration, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            SceneError(format!(
                "{}: cannot read the calibration file: {e}",
                path.display()
            ))
        })?;
        Self::parse(&text, path, base)
    }

    /// Parses and checks calibration `text`; `path` names it in errors and anchors the
    /// relative scene and CSV paths.
    pub fn parse(text: &str, path: &Path, base: &[Override]) -> Result<Calibration, SceneError> {
        let err = |m: String| SceneError(format!("{}: {m}", path.display()));
        let raw: RawFile =
            toml::from_str(text).map_err(|e| ballplate_lab::scene::toml_error(text, path, &e))?;
        if raw.fit.is_empty() {
            return Err(err("needs at least one [[fit]] parameter".into()));
        }
        if raw.target.is_empty() && raw.trajectory.is_empty() {
            return Err(err(
                "needs at least one [[target]] or [[trajectory]] to fit to".into(),
            ));
        }
        if !(2..=1000).contains(&raw.optimiser.particles) {
            return Err(err(format!(
                "optimiser.particles must be in 2..=1000, got {}",
                raw.optimiser.particles
            )));
        }
        if !(1..=64).contains(&raw.objective.seeds) {
            return Err(err(format!(
                "objective.seeds must be in 1..=64 (panel-noise seeds per candidate), got {}",
                raw.objective.seeds
            )));
        }
        if raw.optimiser.iterations > 10_000 {
            return Err(err(format!(
                "optimiser.iterations must be at most 10000, got {}",
                raw.optimiser.iterations
            )));
        }
        if !(raw.optimiser.step > 0.0 && raw.optimiser.step <= 1.0) {
            return Err(err(format!(
                "optimiser.step must be in (0, 1] (a share of each parameter's bounds), got {}",
                raw.optimiser.step
            )));
        }
        if raw.optimiser.method != Method::Cmaes
            && (raw.optimiser.start.is_some()
                || raw.optimiser.step != super::optimise::CMAES_START_STEP
                || raw.optimiser.weights != Weights::Active)
        {
            return Err(err(
                "optimiser.start, optimiser.step and optimiser.weights set CMA-ES: they need \
                 optimiser.method = \"cmaes\""
                    .into(),
            ));
        }
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut file_base = match &raw.plant {
            Some(p) => overrides::load_plant_file(&dir.join(p))
                .map_err(|e| err(format!("plant: {}", e.0)))?,
            None => Vec::new(),
        };
        file_base.extend_from_slice(base);
        let mut cal = Calibration {
            path: path.to_path_buf(),
            description: raw.description,
            method: raw.optimiser.method,
            particles: raw.optimiser.particles,
            iterations: raw.optimiser.iterations,
            start: None,
            step: raw.optimiser.step,
            weights: raw.optimiser.weights,
            prune: true,
            seeds: raw.objective.seeds,
            fit: Vec::new(),
            scenes: Vec::new(),
            targets: Vec::new(),
            trajectories: Vec::new(),
            candidates: Vec::new(),
            predictions: Vec::new(),
            base: file_base,
            search_twin: raw.optimiser.search_twin,
            on_search_twin: false,
        };
        for t in &raw.target {
            cal.scene_index(dir, &t.scene)?;
        }
        for t in &raw.trajectory {
            cal.scene_index(dir, &t.scene)?;
        }
        for (i, c) in raw.candidate.iter().enumerate() {
            let source =
                entry_scene(dir, &c.scene, &format!("candidate[{i}]"), &cal.base).map_err(err)?;
            cal.candidates.push(source);
        }
        for (i, p) in raw.prediction.iter().enumerate() {
            let name = format!("prediction[{i}]");
            let source = entry_scene(dir, &p.scene, &name, &cal.base).map_err(err)?;
            if p.metrics.is_empty() {
                return Err(err(format!(
                    "{name}: metrics must name at least one metric"
                )));
            }
            let metrics = p
                .metrics
                .iter()
                .map(|m| Metric::parse(m).map(|metric| (m.clone(), metric)))
                .collect::<Result<_, _>>()
                .map_err(|m| err(format!("{name}: {m}")))?;
            cal.predictions.push(PredictionScene { source, metrics });
        }

        for (i, f) in raw.fit.iter().enumerate() {
            let name = format!("fit[{i}] (key {})", f.key);
            if !f.key.starts_with("plant.") {
                return Err(err(format!(
                    "{name}: only plant.* keys are fitted (one plant serves every scene)"
                )));
            }
            if raw.fit[..i].iter().any(|g| g.key == f.key) {
                return Err(err(format!("{name}: the key is fitted twice")));
            }
            if !(f.min.is_finite() && f.max.is_finite()) {
                return Err(err(format!(
                    "{name}: min and max must be finite numbers, got {} and {}",
                    f.min, f.max
                )));
            }
            if f.min >= f.max {
                return Err(err(format!(
                    "{name}: min must be below max, got min {} and max {}",
                    f.min, f.max
                )));
            }
            cal.fit.push(FitParam {
                key: f.key.clone(),
                min: f.min,
                max: f.max,
                source: f.source.clone(),
            });
        }
        if let Some(start) = &raw.optimiser.start {
            let file = dir.join(start);
            let o = overrides::load_plant_file(&file)
                .map_err(|e| err(format!("optimiser.start: {}", e.0)))?;
            let values = super::values_in(&cal, &o)
                .map_err(|e| err(format!("optimiser.start ({}): {e}", start.display())))?;
            for (f, v) in cal.fit.iter().zip(&values) {
                if !(f.min..=f.max).contains(v) {
                    return Err(err(format!(
                        "optimiser.start ({}): {} = {v} lies outside its bounds {} … {}",
                        start.display(),
                        f.key,
                        f.min,
                        f.max
                    )));
                }
            }
            cal.start = Some(values);
        }
        // Each bound must give a value `check` accepts, in every scene.
        for (i, f) in cal.fit.iter().enumerate() {
            for (bound, value) in [("min", f.min), ("max", f.max)] {
                let mut o = cal.base.clone();
                o.extend(fit_overrides(std::slice::from_ref(f), &[value]));
                let predicted = cal.predictions.iter().map(|p| &p.source);
                for s in cal.scenes.iter().chain(&cal.candidates).chain(predicted) {
                    overrides::parse_scene(&s.text, &s.path, &o).map_err(|e| {
                        err(format!(
                            "fit[{i}] (key {}): {bound} = {value} is not a valid value: {}",
                            f.key, e.0
                        ))
                    })?;
                }
            }
        }

        for (i, t) in raw.target.iter().enumerate() {
            let name = format!("target[{i}]");
            let metric = Metric::parse(&t.metric).map_err(|m| err(format!("{name}: {m}")))?;
            let observed = match (&t.value, metric.is_flag()) {
                (toml::Value::Boolean(b), true) => Observed::Flag(*b),
                (toml::Value::Float(v), false) if v.is_finite() && *v >= 0.0 => {
                    Observed::Number(*v)
                }
                (toml::Value::Integer(v), false) if *v >= 0 => Observed::Number(*v as f64),
                (v, true) => {
                    return Err(err(format!(
                        "{name}: metric {} is a flag: value must be true or false, got {v}",
                        t.metric
                    )));
                }
                (v, false) => {
                    return Err(err(format!(
                        "{name}: metric {} needs a finite number ≥ 0 as value, got {v}",
                        t.metric
                    )));
                }
            };
            check_weight(t.weight).map_err(|m| err(format!("{name}: {m}")))?;
            let scene = cal.scene_index(dir, &t.scene)?;
            cal.targets.push(Target {
                scene,
                metric,
                observed,
                weight: t.weight,
            });
        }

        for (i, t) in raw.trajectory.iter().enumerate() {
            let name = format!("trajectory[{i}]");
            check_weight(t.weight).map_err(|m| err(format!("{name}: {m}")))?;
            let scene = cal.scene_index(dir, &t.scene)?;
            let csv = dir.join(&t.csv);
            let recorded = trajectory::read_csv(&csv)
                .map_err(|m| err(format!("{name}: {}: {m}", csv.display())))?;
            let ts = cal.scenes[scene].scene.control_period();
            recorded
                .check_against(&cal.scenes[scene].scene, ts)
                .map_err(|m| err(format!("{name}: {}: {m}", csv.display())))?;
            cal.trajectories.push(Trajectory {
                scene,
                csv,
                recorded,
                weight: t.weight,
                seed: t.seed,
            });
        }
        if let Some(twin) = cal.search_twin {
            let search = cal.for_search();
            let period = cal.scenes[0].scene.control_period();
            let steps = period / twin.dt_s;
            if !(twin.dt_s > 0.0 && twin.dt_s <= 0.01) || (steps - steps.round()).abs() > 1e-6 {
                return Err(err(format!(
                    "optimiser.search_twin.dt_s must be in (0, 0.01] s and divide the control \
                     period of {period} s, got {}",
                    twin.dt_s
                )));
            }
            for s in &search.scenes {
                overrides::parse_scene(&s.text, &s.path, &search.base)
                    .map_err(|e| err(format!("optimiser.search_twin: {}", e.0)))?;
            }
        }
        if cal
            .targets
            .iter()
            .map(|t| t.weight)
            .chain(cal.trajectories.iter().map(|t| t.weight))
            .all(|w| w == 0.0)
        {
            return Err(err(
                "every observation is held out (weight 0): nothing to fit to".into(),
            ));
        }
        Ok(cal)
    }

    /// The index of the scene at `rel` (relative to the file's folder), loading it once.
    fn scene_index(&mut self, dir: &Path, rel: &Path) -> Result<usize, SceneError> {
        let path = dir.join(rel);
        if let Some(i) = self.scenes.iter().position(|s| s.path == path) {
            return Ok(i);
        }
        let text = std::fs::read_to_string(&path).map_err(|e| {
            SceneError(format!(
                "{}: scene {}: cannot read it: {e}",
                self.path.display(),
                path.display()
            ))
        })?;
        let scene = overrides::parse_scene(&text, &path, &self.base)?;
        self.scenes.push(SceneSource { path, text, scene });
        Ok(self.scenes.len() - 1)
    }

    /// The calibration the search evaluates its candidates with: this one, or, with
    /// `[optimiser.search_twin]`, this one with that twin's physics keys on every scene.
    pub fn for_search(&self) -> Calibration {
        let mut search = self.clone();
        if let Some(twin) = self.search_twin {
            search.base.extend(twin.overrides());
            search.on_search_twin = true;
        }
        search
    }

    /// The scene `i` with the base overrides and the fitted values `x` applied.
    pub fn scene_with(&self, i: usize, x: &[f64]) -> Result<Scene, SceneError> {
        let s = &self.scenes[i];
        let mut o = self.base.clone();
        o.extend(fit_overrides(&self.fit, x));
        overrides::parse_scene(&s.text, &s.path, &o)
    }
}

/// The scene of entry `name` (`candidate[0]`, …) at `rel` from the file's folder `dir`, read
/// and checked with the `base` overrides; the error names the entry.
fn entry_scene(
    dir: &Path,
    rel: &Path,
    name: &str,
    base: &[Override],
) -> Result<SceneSource, String> {
    let path = dir.join(rel);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("{name}: scene {}: cannot read it: {e}", path.display()))?;
    let scene =
        overrides::parse_scene(&text, &path, base).map_err(|e| format!("{name}: {}", e.0))?;
    Ok(SceneSource { path, text, scene })
}

fn check_weight(w: f64) -> Result<(), String> {
    if w.is_finite() && w >= 0.0 {
        Ok(())
    } else {
        Err(format!("weight must be a finite number ≥ 0, got {w}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = "../../scenes/paper/fig05_mpc3.toml";

    #[test]
    fn the_breakaway_ratio_is_fitted_as_a_plant_key() {
        let text = format!(
            "[[fit]]\nkey = \"plant.ball.breakaway_ratio\"\nmin = 1.0\nmax = 4.0\n\
             [[fit]]\nkey = \"plant.ball.rolling_resistance\"\nmin = 0.001\nmax = 0.003\n\
             [[target]]\nscene = \"{SCENE}\"\nmetric = \"ise.x\"\nvalue = 1.0\n"
        );
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cal.toml");
        let cal = Calibration::parse(&text, &path, &[]).unwrap();
        let scene = cal.scene_with(0, &[2.5, 0.002]).unwrap();
        let b = &scene.plant.ball;
        assert_eq!(b.rolling_resistance, 0.002);
        assert_eq!(b.breakaway_ratio, Some(2.5));
        assert!((b.breakaway_resistance() - 0.005).abs() < 1e-15);
        let v = super::super::values_in(&cal, &fit_overrides(&cal.fit, &[2.5, 0.002])).unwrap();
        assert_eq!(v, vec![2.5, 0.002]);
    }

    #[test]
    fn the_files_plant_holds_its_keys_under_the_command_line_and_the_fitted_ones() {
        // before_slow_noise.toml: breakaway ratio 2.0 and no slow read noise, over a scene that
        // carries 1.32 and 18.5 counts; `--set` then wins over the file, the fit over both.
        let text = format!(
            "plant = \"../../scenes/calibration/before_slow_noise.toml\"\n\
             [[fit]]\nkey = \"plant.ball.rolling_resistance\"\nmin = 0.001\nmax = 0.003\n\
             [[target]]\nscene = \"{SCENE}\"\nmetric = \"ise.x\"\nvalue = 1.0\n"
        );
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cal.toml");
        let set = overrides::parse("plant.ball.breakaway_ratio=3.0").unwrap();
        let plain = Calibration::parse(&text, &path, &[]).unwrap();
        let scene = plain.scene_with(0, &[0.002]).unwrap();
        assert_eq!(scene.plant.ball.breakaway_ratio, Some(2.0));
        assert_eq!(scene.plant.panel.slow_noise_counts, 0.0);
        assert_eq!(scene.plant.ball.rolling_resistance, 0.002);
        let with_set = Calibration::parse(&text, &path, &[set]).unwrap();
        let scene = with_set.scene_with(0, &[0.002]).unwrap();
        assert_eq!(scene.plant.ball.breakaway_ratio, Some(3.0));
        assert_eq!(scene.plant.panel.slow_noise_counts, 0.0);
        // A missing file is one line naming the calibration file and the key.
        let bad = text.replace("before_slow_noise.toml", "no_such_plant.toml");
        let e = Calibration::parse(&bad, &path, &[]).unwrap_err().0;
        assert!(e.contains("cal.toml: plant: ") && !e.contains('\n'), "{e}");
    }
}
