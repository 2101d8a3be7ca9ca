//! What a calibration leaves behind: the fitted plant as a scene fragment (only `plant.*`
//! keys, accepted by `--plant` of run, check, replay and sweep) and a report — the fitted
//! values beside their bounds and sensitivity, every observation measured against what was
//! observed (held-out ones apart), and, when the scenes are the paper's figures, the rank
//! correlation of the ISE sums, the settling pattern and the paper's claims.

use super::file::{Calibration, Observed};
use super::metric::{Measured, Metric};
use super::{Fit, Sensitivity};
use ballplate_lab::overrides;
use ballplate_lab::ranking::spearman;
use ballplate_lab::verdict::{self, Verdict};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// One fitted parameter in the report.
#[derive(Clone, Debug, Serialize)]
pub struct FittedParam {
    /// The plant key.
    pub key: String,
    /// Its fitted value.
    pub value: f64,
    /// Lower bound of the search.
    pub min: f64,
    /// Upper bound of the search.
    pub max: f64,
    /// Where the bounds come from.
    pub source: String,
    /// Where the value sits in its bounds (0 = min, 1 = max).
    pub position: f64,
    /// How the objective changes around the value.
    pub sensitivity: Sensitivity,
    /// The 90 % interval.
    pub interval: super::Interval,
}

/// One observation, measured.
#[derive(Clone, Debug, Serialize)]
pub struct TargetRow {
    /// The scene's name.
    pub scene: String,
    /// Its controller.
    pub controller: String,
    /// The metric's name.
    pub metric: String,
    /// A number, `true`/`false`, or `null` when the run cannot give it.
    pub observed: serde_json::Value,
    /// What the twin measured at the fit, the same way.
    pub measured: serde_json::Value,
    /// The cost, averaged over the seeds.
    pub cost: f64,
    /// For a flag: the share of seeds on which it matches the observation.
    pub flag_share: Option<f64>,
    /// What the plausible plants predict for it (the intervals' runs).
    pub predicted: super::interval::Prediction,
    /// Its weight in the objective.
    pub weight: f64,
    /// Weight 0: measured and reported, not fitted to.
    pub held_out: bool,
}

/// One trajectory, measured.
#[derive(Clone, Debug, Serialize)]
pub struct TrajectoryRow {
    /// The scene's name.
    pub scene: String,
    /// The recorded run's CSV.
    pub csv: String,
    /// Normalised mean square error [x, y] of the filtered position against it.
    pub nmse: [f64; 2],
    /// The trajectory's cost at the fit.
    pub cost: f64,
    /// Its weight in the objective.
    pub weight: f64,
}

/// How many flags agree, of how many.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Count {
    /// Flags the twin gets right.
    pub right: usize,
    /// Flags observed.
    pub of: usize,
}

/// The whole report.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The calibration file.
    pub calibration: String,
    /// What it fits, in words.
    pub description: String,
    /// The search: `swarm` or `cmaes`.
    pub method: super::file::Method,
    /// The cheaper twin the search judged its candidates on (`[optimiser.search_twin]`); the
    /// rest of the report is on the scenes' own.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub search_twin: Option<super::file::SearchTwin>,
    /// The seed of the search.
    pub seed: u64,
    /// The values came from the search (false: re-measured at given values, no search).
    pub searched: bool,
    /// Objective evaluations of the search and the profile.
    pub evaluations: usize,
    /// Search evaluations decided before their last run: their value could no longer change
    /// the search ([`crate::generation`]).
    pub pruned: usize,
    /// Runs those skipped.
    pub skipped_runs: usize,
    /// The objective at the fit.
    pub objective: f64,
    /// Panel-noise seeds each evaluation ran on.
    pub seeds: usize,
    /// The objective's own noise at the fit: the standard deviation of the per-seed
    /// objectives (0 with one seed).
    pub objective_spread: f64,
    /// The per-seed objectives at the fit.
    pub objective_per_seed: Vec<f64>,
    /// Panel-noise seeds the intervals ran on.
    pub interval_seeds: usize,
    /// The fitted values by key.
    pub fitted: BTreeMap<String, f64>,
    /// Each fitted parameter with its bounds and sensitivity.
    pub parameters: Vec<FittedParam>,
    /// Each observation, measured at the fit.
    pub targets: Vec<TargetRow>,
    /// Each recorded trajectory, measured at the fit.
    pub trajectories: Vec<TrajectoryRow>,
    /// Spearman's ρ between observed and measured ISE sums, over the scenes with both ISE
    /// targets (`None` with fewer than three such scenes).
    pub spearman_ise: Option<f64>,
    /// Settling flags (`settles`, `settles.x`, `settles.y`) that agree, fitted ones.
    pub settle_flags: Count,
    /// The same for held-out flags: predicted, not fitted.
    pub settle_flags_held_out: Count,
    /// Held-out observations that fall inside what the plausible plants predict.
    pub held_out_inside_prediction: Count,
    /// The paper's claims (§5) on the calibrated runs; judged only when all nine of its
    /// figure scenes are observed (a claim compares controllers: "MPC3 the best" means
    /// nothing on a subset), empty otherwise.
    pub claims: Vec<Verdict>,
    /// The paper's ledger on the calibrated plant (the figure runs of the first seed and the
    /// ledger's variant runs): judged, like `claims`, only when all nine figures are observed.
    /// A model that breaks a signal claim is not one to adopt, whatever its fit.
    pub ledger: Vec<ballplate_lab::ledger::Entry>,
    /// How many of the paper's nine figure scenes the observations cover.
    pub paper_figures: usize,
    /// The fitted plant as a scene fragment (TOML).
    pub plant_toml: String,
    /// The file's candidate experiments ranked by `--suggest` (empty without it).
    pub suggestions: Vec<super::suggest::Suggestion>,
    /// What the plausible plants predict for the `[[prediction]]` scenes, metric by metric.
    pub predictions: Vec<super::predict::ScenePrediction>,
}

/// A prediction in words: a flag's share, or a number's range (and the share of runs that
/// cannot give it).
fn predicted_text(p: &super::interval::Prediction) -> String {
    match (p.share_true, p.range) {
        (Some(share), _) => format!("true on {:.0} %", 100.0 * share),
        (None, Some([lo, hi])) if p.undefined > 0.0 => {
            format!("{lo:.2} … {hi:.2}; none on {:.0} %", 100.0 * p.undefined)
        }
        (None, Some([lo, hi])) => format!("{lo:.2} … {hi:.2}"),
        (None, None) => "none".into(),
    }
}

/// The plant fragment: the base `plant.*` overrides and the fitted keys, each written with
/// its whole value as the first scene resolves it (an indexed fit writes its whole array).
pub fn plant_fragment(cal: &Calibration, values: &[f64], seed: u64) -> Result<String, String> {
    let scene = cal.scene_with(0, values).map_err(|e| e.0)?;
    let full: toml::Table = toml::from_str(&scene.to_toml().map_err(|e| e.0)?)
        .map_err(|e| format!("cannot read the scene back: {e}"))?;
    let mut keys: Vec<String> = Vec::new();
    for k in cal
        .base
        .iter()
        .map(|o| o.key.as_str())
        .chain(cal.fit.iter().map(|f| f.key.as_str()))
        .filter(|k| k.starts_with("plant."))
    {
        let k = k.split('[').next().unwrap_or(k).to_string();
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mut out = toml::Table::new();
    for k in &keys {
        let mut parts = k.split('.');
        let first = parts.next().and_then(|p| full.get(p));
        if let Some(v) = parts.try_fold(first, |v, p| Some(v?.get(p))).flatten() {
            insert(&mut out, k, v.clone());
        }
    }
    let body = toml::to_string(&out).map_err(|e| format!("cannot write the plant: {e}"))?;
    Ok(format!(
        "# Fitted by `ballplate calibrate {}` (seed {seed}). Use with --plant FILE.\n{body}",
        cal.path.display()
    ))
}

fn insert(table: &mut toml::Table, key: &str, value: toml::Value) {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().unwrap_or(key);
    let mut t = table;
    for p in parts {
        t = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .expect("plant keys nest tables");
    }
    t.insert(last.to_string(), value);
}

impl Report {
    /// The report of `fit` on `cal`.
    pub fn new(cal: &Calibration, fit: &Fit) -> Result<Report, String> {
        let name = |i: usize| cal.scenes[i].scene.name.clone();
        let controller = |i: usize| {
            fit.best
                .runs
                .iter()
                .find(|r| r.scene == i)
                .map_or(String::new(), |r| r.controller.clone())
        };
        let names = super::file::fit_names(&cal.fit);
        let parameters: Vec<FittedParam> = cal
            .fit
            .iter()
            .zip(&names)
            .zip(&fit.values)
            .zip(&fit.sensitivity)
            .zip(&fit.intervals)
            .map(|((((f, key), v), s), interval)| FittedParam {
                key: key.clone(),
                value: *v,
                min: f.min,
                max: f.max,
                source: f.source.clone(),
                position: (v - f.min) / f.range(),
                sensitivity: s.clone(),
                interval: interval.clone(),
            })
            .collect();
        let targets: Vec<TargetRow> = cal
            .targets
            .iter()
            .zip(&fit.best.targets)
            .zip(&fit.best.flag_shares)
            .zip(&fit.predictions)
            .map(|(((t, (m, c)), share), predicted)| TargetRow {
                scene: name(t.scene),
                controller: controller(t.scene),
                metric: t.metric.name(),
                observed: t.observed.json(),
                measured: m.json(),
                cost: *c,
                flag_share: *share,
                predicted: predicted.clone(),
                weight: t.weight,
                held_out: t.weight == 0.0,
            })
            .collect();
        let trajectories = cal
            .trajectories
            .iter()
            .zip(&fit.best.trajectories)
            .map(|(t, (e, c))| TrajectoryRow {
                scene: name(t.scene),
                csv: t.csv.display().to_string(),
                nmse: *e,
                cost: *c,
                weight: t.weight,
            })
            .collect();

        // Table 3: scenes with both ISE targets.
        let mut observed_sum = Vec::new();
        let mut measured_sum = Vec::new();
        for i in 0..cal.scenes.len() {
            let ise = |axis: usize| {
                cal.targets
                    .iter()
                    .zip(&fit.best.targets)
                    .find(|(t, _)| t.scene == i && t.metric == Metric::Ise(axis))
                    .and_then(|(t, (m, _))| match (t.observed, m) {
                        (Observed::Number(o), Measured::Number(Some(m))) => Some((o, *m)),
                        _ => None,
                    })
            };
            if let (Some(x), Some(y)) = (ise(0), ise(1)) {
                observed_sum.push(x.0 + y.0);
                measured_sum.push(x.1 + y.1);
            }
        }
        let mut settle_flags = Count::default();
        let mut settle_flags_held_out = Count::default();
        for (t, (m, _)) in cal.targets.iter().zip(&fit.best.targets) {
            if !matches!(t.metric, Metric::Settles | Metric::SettlesAxis(_)) {
                continue;
            }
            let right = super::objective::flag_matches(*m, t.observed) == Some(true);
            let c = if t.weight == 0.0 {
                &mut settle_flags_held_out
            } else {
                &mut settle_flags
            };
            c.of += 1;
            c.right += usize::from(right);
        }
        let named: Vec<(String, ballplate_lab::metrics::Metrics)> = fit
            .best
            .runs
            .iter()
            .filter(|r| r.seed.is_none())
            .map(|r| (r.controller.clone(), r.metrics.clone()))
            .collect();
        let held_out_inside_prediction = Count {
            right: targets
                .iter()
                .filter(|t| t.held_out && t.predicted.holds_observed == Some(true))
                .count(),
            of: targets.iter().filter(|t| t.held_out).count(),
        };
        let plant_toml = plant_fragment(cal, &fit.values, fit.seed)?;
        // The fragment must read back as a plant file that gives the fitted plant.
        check_fragment(cal, &fit.values, &plant_toml)?;
        Ok(Report {
            calibration: cal.path.display().to_string(),
            description: cal.description.clone(),
            method: cal.method,
            search_twin: cal.search_twin.filter(|_| fit.searched),
            seed: fit.seed,
            searched: fit.searched,
            evaluations: fit.evaluations,
            pruned: fit.pruned,
            skipped_runs: fit.skipped_runs,
            objective: fit.objective,
            seeds: cal.seeds,
            objective_spread: fit.best.spread(),
            objective_per_seed: fit.best.per_seed.clone(),
            interval_seeds: super::interval::seeds(cal),
            fitted: names
                .iter()
                .cloned()
                .zip(fit.values.iter().copied())
                .collect(),
            parameters,
            targets,
            trajectories,
            spearman_ise: spearman(&observed_sum, &measured_sum).ok(),
            settle_flags,
            settle_flags_held_out,
            held_out_inside_prediction,
            claims: if paper_figures_observed(cal) == ballplate_lab::paper::SCENES.len() {
                verdict::verdicts(&named)
            } else {
                Vec::new()
            },
            ledger: if paper_figures_observed(cal) == ballplate_lab::paper::SCENES.len() {
                ballplate_lab::ledger::ledger(
                    &named,
                    &fit.variant_runs,
                    &ballplate_lab::ledger::DesignFacts::default(),
                )
            } else {
                Vec::new()
            },
            paper_figures: paper_figures_observed(cal),
            plant_toml,
            suggestions: Vec::new(),
            predictions: fit.scene_predictions.clone(),
        })
    }

    /// The objective's noise over the seeds, when there are several.
    fn write_noise(&self, s: &mut String) {
        if self.seeds > 1 {
            let per_seed: Vec<String> = self
                .objective_per_seed
                .iter()
                .map(|j| format!("{j:.4}"))
                .collect();
            let _ = writeln!(
                s,
                "Each candidate ran on {} panel-noise seeds (the same for all); the objective is \
                 their mean. Its own noise at the fit: standard deviation **{:.4}** over the \
                 seeds ({}), standard error of the mean {:.4}.\n",
                self.seeds,
                self.objective_spread,
                per_seed.join(", "),
                self.objective_spread / (self.seeds as f64).sqrt()
            );
        }
    }

    /// The report as Markdown.
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# Calibration report: `{}`\n", self.calibration);
        if !self.description.is_empty() {
            let _ = writeln!(s, "{}\n", self.description.trim());
        }
        if self.searched {
            let _ = writeln!(
                s,
                "{} seed {}, {} objective evaluations ({} decided early, {} runs skipped), \
                 objective at the fit **{:.4}** (weighted mean cost per observation: a factor e \
                 off or a wrong flag costs 1).\n",
                match self.method {
                    super::file::Method::Swarm => "Particle swarm,",
                    super::file::Method::Cmaes => "CMA-ES,",
                },
                self.seed,
                self.evaluations,
                self.pruned,
                self.skipped_runs,
                self.objective
            );
            if let Some(t) = self.search_twin {
                let _ = writeln!(
                    s,
                    "The search judged its candidates on a cheaper twin (physics step {} ms, {} \
                     solver iteration{}); the fit's objective and everything below are on the \
                     scenes' own twin.\n",
                    t.dt_s * 1e3,
                    t.solver_iterations,
                    if t.solver_iterations == 1 { "" } else { "s" }
                );
            }
            self.write_noise(&mut s);
        } else {
            let _ = writeln!(
                s,
                "Re-measured at the plant's values, no search ({} objective evaluations: the \
                 point and its profile); objective **{:.4}** (weighted mean cost per \
                 observation: a factor e off or a wrong flag costs 1).\n",
                self.evaluations, self.objective
            );
            self.write_noise(&mut s);
        }
        if let Some(rho) = self.spearman_ise {
            let _ = writeln!(
                s,
                "- Spearman ρ of the ISE sums (observed vs measured): **{rho:.2}**"
            );
        }
        if self.settle_flags.of > 0 {
            let _ = writeln!(
                s,
                "- settling flags right (fitted): **{} of {}**",
                self.settle_flags.right, self.settle_flags.of
            );
        }
        if self.held_out_inside_prediction.of > 0 {
            let _ = writeln!(
                s,
                "- held-out observations inside the range the plausible plants predict: **{} of {}**",
                self.held_out_inside_prediction.right, self.held_out_inside_prediction.of
            );
        }
        if self.settle_flags_held_out.of > 0 {
            let _ = writeln!(
                s,
                "- settling flags right (held out, predicted): **{} of {}**",
                self.settle_flags_held_out.right, self.settle_flags_held_out.of
            );
        }
        if !self.ledger.is_empty() {
            let signal: Vec<_> = self.ledger.iter().filter(|e| e.signal).collect();
            let broken = signal.iter().filter(|e| !e.holds).count();
            let _ = writeln!(
                s,
                "- the paper's ledger: **{} of {}** claims hold; signal claims **{} of {}**{}",
                self.ledger.iter().filter(|e| e.holds).count(),
                self.ledger.len(),
                signal.len() - broken,
                signal.len(),
                if broken > 0 {
                    " (a model that breaks one is not adopted)"
                } else {
                    ""
                }
            );
        }
        if !self.claims.is_empty() {
            let holds = self.claims.iter().filter(|c| c.holds).count();
            let _ = writeln!(
                s,
                "- the paper's claims that hold: **{holds} of {}**",
                self.claims.len()
            );
        } else if self.paper_figures > 0 {
            let _ = writeln!(
                s,
                "- the paper's claims: not judged, the observations cover {} of its {} figure \
                 scenes (each claim compares the controllers of all of them)",
                self.paper_figures,
                ballplate_lab::paper::SCENES.len()
            );
        }
        let _ = writeln!(s, "\n## Fitted plant\n");
        let _ = writeln!(
            s,
            "*90 % interval*: the values whose objective, profiled on a grid of {} values \
             across the bounds (a third of the bounds apart, then finer where the verdict \
             changes; the others at the fit, {} noise seeds each), rises above its minimum by no \
             more than the rise that the rig's noise alone gives at the truth (estimated with \
             the fit's own runs as pseudo-rigs: the *threshold*; method in \
             `crates/calibrate/src/interval.rs`). *Pinned* means that interval is narrower \
             than {:.0} % of the bounds: only then does the data decide the value. The \
             sensitivity reads the same profile at its nearest values either side of the fit: \
             *rise* is the smaller increase of the objective there, *curvature* its second \
             difference per (share of the bounds)².\n",
            super::interval::GRID,
            self.interval_seeds,
            super::interval::PINNED_WIDTH * 100.0,
        );
        let _ = writeln!(
            s,
            "| key | value | bounds | at | 90 % interval | width | threshold | misfit | pinned | rise | curvature | bounds from |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
        );
        for p in &self.parameters {
            let _ = writeln!(
                s,
                "| `{}` | {:.5} | {} … {} | {:.0} % | {:.5} … {:.5} | {:.0} % | {:.4} | {:.1} | {} | {:.4} | {:.3} | {} |",
                p.key,
                p.value,
                p.min,
                p.max,
                p.position * 100.0,
                p.interval.lo,
                p.interval.hi,
                p.interval.width * 100.0,
                p.interval.threshold,
                p.interval.misfit,
                if p.sensitivity.pinned { "yes" } else { "no" },
                p.sensitivity.rise,
                p.sensitivity.curvature,
                p.source.replace('|', "/")
            );
        }
        let (decided, open): (Vec<&FittedParam>, Vec<&FittedParam>) =
            self.parameters.iter().partition(|p| p.sensitivity.pinned);
        let list = |ps: &[&FittedParam]| {
            ps.iter()
                .map(|p| format!("`{}`", p.key))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            s,
            "\n**The observations decide {} of the {} parameters**{}{}.",
            decided.len(),
            self.parameters.len(),
            if decided.is_empty() {
                String::new()
            } else {
                format!(" ({})", list(&decided))
            },
            if open.is_empty() {
                String::new()
            } else {
                format!(
                    "; they leave open {}{}",
                    list(&open),
                    if self.suggestions.is_empty() {
                        " (list `[[candidate]]` experiments and run `--suggest` to rank which \
                         would close the widest)"
                    } else {
                        " (the run that would close the widest: *The next experiment*, below)"
                    }
                )
            }
        );
        for p in &self.parameters {
            if p.value < p.interval.lo || p.value > p.interval.hi {
                let _ = writeln!(
                    s,
                    "\n`{}`: the fitted value lies outside its interval — along this parameter \
                     the noise-aware objective is lower elsewhere than at the fit, so the search \
                     did not reach its minimum (more particles, iterations or seeds).",
                    p.key
                );
            }
        }
        let _ = writeln!(s, "\n```toml\n{}```\n", self.plant_toml);
        for held_out in [false, true] {
            let rows: Vec<&TargetRow> = self
                .targets
                .iter()
                .filter(|t| t.held_out == held_out)
                .collect();
            if rows.is_empty() {
                continue;
            }
            let _ = writeln!(
                s,
                "\n## {}\n\n| scene | controller | metric | observed | measured | cost | predicted (plausible plants) | inside |\n|---|---|---|---|---|---|---|---|",
                if held_out {
                    "Held-out observations (predicted, not fitted)"
                } else {
                    "Observations"
                }
            );
            for t in rows {
                let v = |v: &serde_json::Value| match v {
                    serde_json::Value::Number(n) => {
                        format!("{:.2}", n.as_f64().unwrap_or(f64::NAN))
                    }
                    serde_json::Value::Null => "–".into(),
                    other => other.to_string(),
                };
                let p = &t.predicted;
                let predicted = predicted_text(p);
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | {:.3} | {predicted} | {} |",
                    t.scene,
                    t.controller.to_uppercase(),
                    t.metric,
                    v(&t.observed),
                    v(&t.measured),
                    t.cost,
                    if p.holds_observed == Some(true) {
                        "yes"
                    } else {
                        "no"
                    }
                );
            }
        }
        if !self.trajectories.is_empty() {
            let _ = writeln!(
                s,
                "\n## Trajectories\n\n| scene | csv | NMSE x | NMSE y |\n|---|---|---|---|"
            );
            for t in &self.trajectories {
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.4} | {:.4} |",
                    t.scene, t.csv, t.nmse[0], t.nmse[1]
                );
            }
        }
        if !self.predictions.is_empty() {
            let _ = writeln!(
                s,
                "\n## Predictions (scenes not run on the rig)\n\nEach scene on every plausible \
                 plant, each on the intervals' seeds: the range of a number, the share of runs \
                 on which a flag holds.\n\n| scene | controller | metric | predicted | runs |\n|---|---|---|---|---|"
            );
            for p in &self.predictions {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} |",
                    p.scene,
                    p.controller.to_uppercase(),
                    p.metric,
                    predicted_text(&p.predicted),
                    p.predicted.runs
                );
            }
        }
        if !self.suggestions.is_empty() {
            let _ = writeln!(
                s,
                "\n## The next experiment\n\nThe widest interval is `{}`'s ({:.0} % of its \
                 bounds). Each candidate's run, judged on pseudo-rigs at the fit, would leave it \
                 this wide on its own (best first):\n\n| candidate | width after |\n|---|---|",
                self.suggestions[0].parameter,
                100.0 * self.suggestions[0].width_now
            );
            for c in &self.suggestions {
                let _ = writeln!(s, "| `{}` | {:.0} % |", c.scene, 100.0 * c.width_after);
            }
        }
        if !self.ledger.is_empty() {
            let _ = writeln!(
                s,
                "\n## The paper's ledger on the calibrated plant\n\n\
                 Signal claims (`*`) are what a plant model must not break.\n"
            );
            for e in &self.ledger {
                let _ = writeln!(
                    s,
                    "- {} {}{} **{}** {}: {} (threshold: {})",
                    if e.holds { "yes" } else { "no" },
                    if e.signal { "*" } else { "" },
                    e.section,
                    e.controller,
                    e.claim,
                    e.measured,
                    e.threshold
                );
            }
        }
        if !self.claims.is_empty() {
            let _ = writeln!(s, "\n## The paper's claims on the calibrated plant\n");
            for c in &self.claims {
                let _ = writeln!(
                    s,
                    "- {} **{}** {} — {}",
                    if c.holds { "yes" } else { "no" },
                    c.controller.to_uppercase(),
                    c.claim,
                    c.measured
                );
            }
        }
        s
    }
}

/// How many of the paper's figure scenes are among the scenes `cal` observes with metric
/// targets ([`paper_figure_scenes`]).
fn paper_figures_observed(cal: &Calibration) -> usize {
    paper_figure_scenes(cal).len()
}

/// The paper's figure scenes among the scenes `cal` observes with metric targets, as (stem,
/// index into [`Calibration::scenes`]): a scene counts when it reads, with the same base
/// overrides, as the same scene as one of the paper's (whatever its file is called).
pub fn paper_figure_scenes(cal: &Calibration) -> Vec<(String, usize)> {
    let as_run = |s: &ballplate_lab::scene::Scene| {
        let mut s = s.clone();
        s.name.clear();
        s.to_toml().ok()
    };
    let observed: Vec<(usize, Option<String>)> = cal
        .targets
        .iter()
        .map(|t| (t.scene, as_run(&cal.scenes[t.scene].scene)))
        .collect();
    ballplate_lab::paper::SCENES
        .iter()
        .filter_map(|(stem, text)| {
            let path = std::path::Path::new("scenes/paper").join(format!("{stem}.toml"));
            let paper = overrides::parse_scene(text, &path, &cal.base)
                .ok()
                .and_then(|p| as_run(&p))?;
            let (i, _) = observed
                .iter()
                .find(|(_, o)| o.as_deref() == Some(paper.as_str()))?;
            Some((stem.to_string(), *i))
        })
        .collect()
}

/// Reads `text` back as a plant file and checks that it gives the fitted plant.
fn check_fragment(cal: &Calibration, values: &[f64], text: &str) -> Result<(), String> {
    let o = overrides::plant_overrides(text, std::path::Path::new("plant.toml"))
        .map_err(|e| format!("the plant fragment does not read back: {e}"))?;
    let s = &cal.scenes[0];
    let from_fragment = overrides::parse_scene(&s.text, &s.path, &o).map_err(|e| e.0)?;
    let fitted = cal.scene_with(0, values).map_err(|e| e.0)?;
    if from_fragment.plant != fitted.plant {
        return Err("the plant fragment does not reproduce the fitted plant".into());
    }
    Ok(())
}

impl Report {
    /// The object `ballplate calibrate --json` prints and `report.json` holds: the report with
    /// `sensitivity` {key: curvature}.
    pub fn to_json(&self) -> Result<serde_json::Value, ballplate_lab::LabError> {
        let mut obj = serde_json::to_value(self)
            .map_err(|e| ballplate_lab::LabError::other(e.to_string()))?;
        obj["sensitivity"] = serde_json::json!(
            self.parameters
                .iter()
                .map(|p| (p.key.clone(), serde_json::json!(p.sensitivity.curvature)))
                .collect::<serde_json::Map<_, _>>()
        );
        obj["intervals"] = serde_json::json!(
            self.parameters
                .iter()
                .map(|p| (
                    p.key.clone(),
                    serde_json::json!([p.interval.lo, p.interval.hi])
                ))
                .collect::<serde_json::Map<_, _>>()
        );
        Ok(obj)
    }

    /// Writes `out/plant.toml` (a scene fragment for `--plant`), `out/report.md` and
    /// `out/report.json`, each atomically. They hold only what the fit's seed decides, so the
    /// same file and seed write the same bytes.
    pub fn write(&self, out: &std::path::Path) -> Result<(), ballplate_lab::LabError> {
        use ballplate_lab::files::write_file;
        let text = serde_json::to_string_pretty(&self.to_json()?).unwrap_or_default();
        write_file(&out.join("plant.toml"), self.plant_toml.as_bytes())?;
        write_file(&out.join("report.md"), self.to_markdown().as_bytes())?;
        write_file(&out.join("report.json"), format!("{text}\n").as_bytes())
    }
}
