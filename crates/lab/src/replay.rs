//! Replaying the paper: every figure scene on the twin, Tables 3 and 4 beside the paper's, a
//! verdict per claim, the scores of the whole (Spearman's ρ of Table 3's ISE sums, the
//! settle / never-settle pattern of Table 4, the claims that hold) and the paper's ledger
//! ([`crate::ledger`]), for which the replay also makes the ledger's nine variant runs. A set
//! of overrides replays the paper on another lab (the same change in every scene, variants
//! included; controller keys are refused).

use crate::backend::Backend;
use crate::error::LabError;
use crate::ledger::{self, Entry};
use crate::metrics::Metrics;
use crate::overrides::{Override, load_scene, parse_scene};
use crate::paper;
use crate::run_result::{End, RunResult};
use crate::runner::{RunOptions, run_with};
use crate::scene::Scene;
use crate::verdict::{Verdict, verdicts};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// How a replay runs.
pub struct ReplayOptions<'a> {
    /// Read the paper scenes from this folder instead of the built-in copies.
    pub scenes: Option<&'a Path>,
    /// Changes of the shared lab (a plant file's keys, `--set`), applied to every scene.
    pub overrides: &'a [Override],
    /// Parallel runs (default: one per core).
    pub jobs: Option<usize>,
    /// Where the shell writes the runs' files, named in what a stop says was kept.
    pub out: Option<&'a Path>,
    /// Raised from outside to stop (Ctrl-C).
    pub stop: Option<&'static AtomicBool>,
    /// Called with each finished run (not one a stop cut short), from the worker that ran it:
    /// the shell writes its files here.
    pub on_run: &'a (dyn Fn(&ReplayRun) -> Result<(), LabError> + Sync),
    /// Called after each finished run, the figures' and the ledger's variants', with (done,
    /// total).
    pub progress: &'a (dyn Fn(usize, usize) + Sync),
}

/// One figure's run.
#[derive(Clone, Debug)]
pub struct ReplayRun {
    /// The scene file's stem (`fig05_mpc3`).
    pub stem: String,
    /// The scene as it ran.
    pub scene: Scene,
    /// The run.
    pub result: RunResult,
}

/// How the replay compares with the paper as a whole.
#[derive(Clone, Debug, PartialEq)]
pub struct Scores {
    /// Spearman's ρ between the paper's and the twin's ISE sums (Table 3), or why it is
    /// undefined (the twin's sums all tie when no run ever saw the ball, for instance).
    pub spearman: Result<f64, crate::ranking::Undefined>,
    /// Controllers whose settles / never-settles matches Table 4 on both axes.
    pub pattern_right: usize,
    /// Controllers Table 4 has.
    pub pattern_of: usize,
    /// Claims of the paper that hold on the twin.
    pub claims_hold: usize,
}

/// The whole replay.
#[derive(Clone, Debug)]
pub struct Replay {
    /// The nine figures' runs, in figure order.
    pub runs: Vec<ReplayRun>,
    /// Each claim of the paper, judged on the runs.
    pub verdicts: Vec<Verdict>,
    /// The scores against the paper.
    pub scores: Scores,
    /// The ledger's variant runs (name, run), in ledger order.
    pub variants: Vec<(String, RunResult)>,
    /// Every statement of the paper about behaviour, checked.
    pub ledger: Vec<Entry>,
}

/// Runs a replay makes: the figures' and the ledger's variants' (`figures` of them with every
/// figure present).
pub fn run_count(figures: &[(String, Scene)]) -> usize {
    figures.len() + ledger::variants::scenes(figures).len()
}

/// Runs every paper figure scene. A stop ends it with [`LabError::interrupted`], naming the
/// scenes kept (passed to `on_run`), cut short and not started.
pub fn replay(o: &ReplayOptions<'_>) -> Result<Replay, LabError> {
    let scenes = prepare(o.scenes, o.overrides)?;
    // The figures first, then the variants (same pool: the variants are as long as the
    // figures they change, and idle workers take them).
    let variant_scenes = ledger::variants::scenes(&scenes);
    let all: Vec<(&String, &Scene, bool)> = scenes
        .iter()
        .map(|(n, s)| (n, s, true))
        .chain(variant_scenes.iter().map(|(n, s)| (n, s, false)))
        .collect();
    let results = crate::parallel::map_until_stop(
        &all,
        o.jobs,
        o.stop,
        o.progress,
        |(stem, scene, figure)| {
            let options = RunOptions {
                stop: o.stop,
                ..RunOptions::default()
            };
            let r = run_with(scene, None, Backend::Sil, options)
                .map_err(|e| LabError::input(format!("{stem}: {e}")))?;
            if r.end == End::Interrupted {
                return Ok::<_, LabError>(None);
            }
            let run = ReplayRun {
                stem: stem.to_string(),
                scene: (*scene).clone(),
                result: r,
            };
            // A finished run is written whole, even if a stop comes meanwhile: it takes
            // milliseconds. The variants are measured, not written.
            if *figure {
                (o.on_run)(&run)?;
            }
            Ok(Some(run))
        },
    )?;
    let mut runs = Vec::new();
    let mut variants = Vec::new();
    let (mut kept, mut cut, mut not_started) = (Vec::new(), Vec::new(), Vec::new());
    let mut variants_unfinished = 0;
    for ((stem, _, figure), r) in all.iter().zip(results) {
        let finished = match r {
            None if *figure => {
                not_started.push(stem.as_str());
                continue;
            }
            None => None,
            Some(r) => r?,
        };
        match (finished, figure) {
            (Some(r), true) => {
                kept.push(stem.as_str());
                runs.push(r);
            }
            (None, true) => cut.push(stem.as_str()),
            (Some(r), false) => variants.push((r.stem, r.result)),
            (None, false) => variants_unfinished += 1,
        }
    }
    if !cut.is_empty() || !not_started.is_empty() || variants_unfinished > 0 {
        let mut m = format!("kept {} of {} scenes", kept.len(), scenes.len());
        if let Some(out) = o.out {
            m.push_str(&format!(" in {}", out.display()));
        }
        if !kept.is_empty() {
            m.push_str(&format!(" ({})", kept.join(", ")));
        }
        if !cut.is_empty() {
            m.push_str(&format!("; cut short, not written: {}", cut.join(", ")));
        }
        if !not_started.is_empty() {
            m.push_str(&format!("; not started: {}", not_started.join(", ")));
        }
        if variants_unfinished > 0 {
            m.push_str(&format!(
                "; the ledger's variant runs not finished: {variants_unfinished} of {}",
                variant_scenes.len()
            ));
        }
        return Err(LabError::interrupted(m));
    }
    let named: Vec<(String, Metrics)> = runs
        .iter()
        .map(|r| (r.result.controller.clone(), r.result.metrics.clone()))
        .collect();
    let variant_metrics: Vec<(String, Metrics)> = variants
        .iter()
        .map(|(n, r)| (n.clone(), r.metrics.clone()))
        .collect();
    let verdicts = verdicts(&named);
    let scores = scores(&runs, &verdicts);
    let ledger = ledger::ledger(&named, &variant_metrics, &design_facts(&scenes));
    Ok(Replay {
        runs,
        verdicts,
        scores,
        variants,
        ledger,
    })
}

/// What the figures' designs say: MPC3's step on its own design model (the MPC3 figure's
/// `[model]` and loop keys).
fn design_facts(scenes: &[(String, Scene)]) -> ledger::DesignFacts {
    let mpc3 = scenes.iter().find(|(_, s)| s.controller.preset == "mpc3");
    let overshoot = mpc3.and_then(|(_, s)| {
        let d = ballplate_design::design(
            ballplate_design::Preset::Mpc3,
            &crate::controller::design_options(s),
        )
        .ok()?;
        ballplate_design::step_overshoot_pct(&d)
    });
    ledger::DesignFacts {
        mpc3_step_overshoot_pct: overshoot,
    }
}

impl Replay {
    /// The object `ballplate replay --json` prints (`out`: where the files went).
    pub fn to_json(&self, out: Option<&Path>, overrides: &[Override]) -> serde_json::Value {
        let s = &self.scores;
        serde_json::json!({
            "out": out.map(|o| o.display().to_string()),
            "runs": self.runs.iter().map(|r| r.result.to_json()).collect::<Vec<_>>(),
            "paper": paper::TABLES.iter().map(|p| serde_json::json!({
                "controller": p.controller,
                "ise": {"x": p.ise[0], "y": p.ise[1]},
                "settling_s": p.settling.map(|s| serde_json::json!({"x": {"avg": s[0], "max": s[1]}, "y": {"avg": s[2], "max": s[3]}})),
            })).collect::<Vec<_>>(),
            "verdicts": self.verdicts,
            "ledger": self.ledger,
            "ledger_runs": self.variants.iter().map(|(name, r)| {
                let mut j = r.to_json();
                j["name"] = name.as_str().into();
                j
            }).collect::<Vec<_>>(),
            "scores": {
                "spearman_ise": s.spearman.ok(),
                "spearman_ise_undefined": s.spearman.err().map(|u| u.as_str()),
                "settling_pattern": {"right": s.pattern_right, "of": s.pattern_of},
                "claims": {"hold": s.claims_hold, "of": self.verdicts.len()},
                "ledger": {
                    "hold": self.ledger.iter().filter(|e| e.holds).count(),
                    "of": self.ledger.len(),
                    "signal_hold": self.ledger.iter().filter(|e| e.signal && e.holds).count(),
                    "signal_of": self.ledger.iter().filter(|e| e.signal).count(),
                },
            },
            "overrides": overrides.iter().map(ToString::to_string).collect::<Vec<_>>(),
        })
    }
}

/// The scores of a set of runs against Tables 3 and 4.
pub fn scores(runs: &[ReplayRun], verdicts: &[Verdict]) -> Scores {
    let mut paper_sum = Vec::new();
    let mut twin_sum = Vec::new();
    let (mut right, mut of) = (0, 0);
    for r in runs {
        if let Some(p) = paper::row(&r.result.controller) {
            let m = &r.result.metrics;
            paper_sum.push(p.ise[0] + p.ise[1]);
            twin_sum.push(m.ise.x + m.ise.y);
            let settles = p.settling.is_some();
            of += 1;
            right += usize::from(
                m.settling_s.x.is_some() == settles && m.settling_s.y.is_some() == settles,
            );
        }
    }
    Scores {
        spearman: crate::ranking::spearman(&paper_sum, &twin_sum),
        pattern_right: right,
        pattern_of: of,
        claims_hold: verdicts.iter().filter(|v| v.holds).count(),
    }
}

/// The scenes a replay with `overrides` runs, checked: controller keys are refused (each
/// figure keeps its own controller), every scene validated.
pub fn prepare(
    dir: Option<&Path>,
    overrides: &[Override],
) -> Result<Vec<(String, Scene)>, LabError> {
    if let Some(ov) = overrides
        .iter()
        .find(|ov| ov.key == "controller" || ov.key.starts_with("controller."))
    {
        return Err(LabError::input(format!(
            "--set {ov}: replay runs each figure with its own controller; change controllers with `ballplate run`"
        )));
    }
    paper_scenes(dir, overrides)
}

/// The paper scenes, from `dir` or the built-in copies, in figure order, with `overrides`.
pub fn paper_scenes(
    dir: Option<&Path>,
    overrides: &[Override],
) -> Result<Vec<(String, Scene)>, LabError> {
    paper::SCENES
        .iter()
        .map(|(stem, text)| {
            let scene = match dir {
                Some(d) => load_scene(&d.join(format!("{stem}.toml")), overrides),
                None => parse_scene(
                    text,
                    &PathBuf::from(format!("scenes/paper/{stem}.toml")),
                    overrides,
                ),
            }?;
            Ok((stem.to_string(), scene))
        })
        .collect()
}
