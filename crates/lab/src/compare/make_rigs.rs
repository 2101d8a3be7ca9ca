//! The plausible-rig set a model selection implies, from its calibration reports (what
//! `ballplate calibrate` writes as `*_report.json`). The rule:
//!
//! - **Weight: the Brier skill over a coin** on held-out Table 4's settle flags,
//!   `max(0, 1 − B / 0.25)`, normalised over the set. B is the score of the selection table
//!   (`bench/model_selection.py`): the mean squared gap between the share of the model's
//!   plausible plants that settle and the paper's flag. A model that predicts the held-out
//!   flags no better than a coin (B ≥ 0.25) says nothing about the rig and gets none.
//! - **The ledger: a model the paper's words rule out gets none.** Two rules ([`Rule`]):
//!   - [`Rule::Ledger`] (the default): every claim of the paper's ledger (`crate::ledger`, 24
//!     statements about behaviour) judged on the model's fitted plant, a replay of it; a model
//!     gets none when another model of the selection holds every claim it holds and more (it
//!     is dominated). "None for breaking any claim" would leave no model: every fitted plant
//!     breaks a claim another holds, so only dominance separates them;
//!   - [`Rule::Tables`]: none for a model whose fit breaks one of the nine table claims (the
//!     report's `claims`) that another model holds.
//! - **Draws: a seeded Latin hypercube inside the 90 % interval of every fitted key** (the
//!   report's `intervals`), the same number per model; each draw has its model's weight over
//!   the draws.

use super::lhs::latin_hypercube;
use super::rig_set::{Model, RigSet};
use crate::error::LabError;
use crate::overrides;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

/// The Brier score of a coin that says "settles" half the time.
pub const COIN_BRIER: f64 = 0.25;

/// Which of the paper's claims rule a model out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    /// The whole ledger on each fitted plant: none for a model another dominates.
    Ledger,
    /// The nine table claims of each report: none for breaking one another model holds.
    Tables,
}

impl Rule {
    /// `ledger` or `tables`, as `ballplate rigs --rule` takes it.
    pub fn parse(s: &str) -> Result<Rule, String> {
        match s {
            "ledger" => Ok(Rule::Ledger),
            "tables" => Ok(Rule::Tables),
            _ => Err(format!("rule `{s}`: expected ledger or tables")),
        }
    }

    /// The rule's name in files and commands.
    pub fn name(self) -> &'static str {
        match self {
            Rule::Ledger => "ledger",
            Rule::Tables => "tables",
        }
    }
}

/// How to draw the set.
#[derive(Clone, Debug)]
pub struct MakeRigs {
    /// Which claims rule a model out.
    pub rule: Rule,
    /// The selection's calibration reports.
    pub reports: Vec<PathBuf>,
    /// Draws per model.
    pub draws: usize,
    /// Panel-noise seeds every rig runs with.
    pub seeds: Vec<u64>,
    /// Seed of the Latin hypercube.
    pub seed: u64,
}

/// One report's scores and what the rule made of them.
#[derive(Clone, Debug)]
pub struct ModelScore {
    /// The model's name (the report's file stem without `_report`).
    pub name: String,
    /// Held-out Brier score of Table 4's flags.
    pub brier: f64,
    /// How many flags that score is over.
    pub flags: usize,
    /// Claims the fit holds (the rule's: the ledger's or the tables'), of `claims_of`.
    pub claims_held: usize,
    /// Claims judged.
    pub claims_of: usize,
    /// Its normalised weight (0: not plausible, `reason` says why).
    pub weight: f64,
    /// Why the weight is 0.
    pub reason: Option<String>,
}

impl ModelScore {
    /// `name: Brier B (n flags), claims h of n, weight w (why 0)`.
    pub fn line(&self) -> String {
        format!(
            "{}: Brier {:.3} ({} flags), claims {} of {}, weight {:.3}{}",
            self.name,
            self.brier,
            self.flags,
            self.claims_held,
            self.claims_of,
            self.weight,
            self.reason
                .as_ref()
                .map_or(String::new(), |r| format!(" ({r})"))
        )
    }
}

/// The set and the scores it came from.
#[derive(Clone, Debug)]
pub struct Selection {
    /// The set.
    pub set: RigSet,
    /// Every report's scores, in the order given.
    pub scores: Vec<ModelScore>,
    /// The rule that weighed them.
    pub rule: Rule,
}

struct Report {
    name: String,
    path: PathBuf,
    brier: f64,
    flags: usize,
    claims: BTreeSet<String>,
    claims_of: usize,
    plant: BTreeMap<String, toml::Value>,
    intervals: BTreeMap<String, [f64; 2]>,
}

fn read_report(path: &Path) -> Result<Report, LabError> {
    let err = |m: String| LabError::input(format!("{}: {m}", path.display()));
    let text = std::fs::read_to_string(path)
        .map_err(|e| err(format!("cannot read the calibration report: {e}")))?;
    let r: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| err(format!("not a calibration report (JSON: {e})")))?;
    let number = |v: &serde_json::Value| v.as_bool().map(f64::from).or_else(|| v.as_f64());
    let mut gaps = Vec::new();
    for t in r["targets"]
        .as_array()
        .ok_or_else(|| err("key targets: expected a list".into()))?
    {
        let metric = t["metric"].as_str().unwrap_or("");
        if t["held_out"].as_bool() != Some(true) || !metric.starts_with("settles.") {
            continue;
        }
        let share = number(&t["predicted"]["share_true"]).or_else(|| number(&t["measured"]));
        let (Some(share), Some(observed)) = (share, number(&t["observed"])) else {
            return Err(err(format!(
                "key targets ({metric}): a held-out flag needs predicted.share_true or measured, and observed"
            )));
        };
        gaps.push((share - observed).powi(2));
    }
    if gaps.is_empty() {
        return Err(err(
            "key targets: no held-out settle flag, so no held-out score to weigh the model by (fit it with Table 4 held out)".into(),
        ));
    }
    let claims = r["claims"]
        .as_array()
        .ok_or_else(|| err("key claims: expected a list".into()))?;
    let held = claims
        .iter()
        .filter(|c| c["holds"].as_bool() == Some(true))
        .map(|c| {
            format!(
                "{}: {}",
                c["controller"].as_str().unwrap_or("?"),
                c["claim"].as_str().unwrap_or("?")
            )
        })
        .collect();
    let plant_text = r["plant_toml"]
        .as_str()
        .ok_or_else(|| err("key plant_toml: expected the fitted plant file's text".into()))?;
    // The model's plant: what its calibration held fixed, then the fitted keys, as the fit ran.
    let mut plant: BTreeMap<String, toml::Value> = fixed_plant(&r, path)?
        .into_iter()
        .map(|o| (o.key, o.value))
        .collect();
    plant.extend(
        overrides::plant_overrides(plant_text, path)?
            .into_iter()
            .map(|o| (o.key, o.value)),
    );
    let intervals = serde_json::from_value(r["intervals"].clone())
        .map_err(|e| err(format!("key intervals: expected {{key: [lo, hi]}} ({e})")))?;
    let stem = path
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    Ok(Report {
        name: stem.strip_suffix("_report").unwrap_or(&stem).to_string(),
        path: path.to_path_buf(),
        brier: gaps.iter().sum::<f64>() / gaps.len() as f64,
        flags: gaps.len(),
        claims: held,
        claims_of: claims.len(),
        plant,
        intervals,
    })
}

/// The keys the report's calibration file held fixed (its `plant = FILE`, applied under the
/// fitted keys), so that a model fitted on another lab than the paper scenes carry today runs
/// on the lab it was fitted on. The file's path is as `ballplate calibrate` was given it: found
/// from the working folder or from a folder above the report.
fn fixed_plant(r: &serde_json::Value, report: &Path) -> Result<Vec<overrides::Override>, LabError> {
    let err = |m: String| LabError::input(format!("{}: {m}", report.display()));
    let Some(name) = r["calibration"].as_str() else {
        return Err(err(
            "key calibration: expected the calibration file's path".into()
        ));
    };
    let found = std::iter::once(PathBuf::from(name))
        .chain(report.ancestors().skip(1).map(|d| d.join(name)))
        .find(|p| p.is_file())
        .ok_or_else(|| {
            err(format!(
                "key calibration: {name} is not found (its plant = FILE is the lab the model was fitted on)"
            ))
        })?;
    let text = std::fs::read_to_string(&found)
        .map_err(|e| err(format!("{}: cannot read it: {e}", found.display())))?;
    let table: toml::Table = toml::from_str(&text)
        .map_err(|e| err(format!("{}: not a calibration file: {e}", found.display())))?;
    match table.get("plant") {
        None => Ok(Vec::new()),
        Some(toml::Value::String(file)) => {
            let dir = found.parent().unwrap_or(Path::new("."));
            overrides::load_plant_file(&dir.join(file)).map_err(|e| err(e.0))
        }
        Some(_) => Err(err(format!(
            "{}: key plant: expected a plant file's path",
            found.display()
        ))),
    }
}

/// The ledger's claims that hold on the report's fitted plant (a replay of the paper with its
/// keys), and how many were judged.
fn ledger_held(r: &Report) -> Result<(BTreeSet<String>, usize), LabError> {
    let keys: Vec<overrides::Override> = r
        .plant
        .iter()
        .map(|(key, value)| overrides::Override {
            key: key.clone(),
            value: value.clone(),
        })
        .collect();
    let replay = crate::replay::replay(&crate::replay::ReplayOptions {
        scenes: None,
        overrides: &keys,
        jobs: None,
        out: None,
        stop: None,
        on_run: &|_| Ok(()),
        progress: &|_, _| {},
    })
    .map_err(|e| {
        LabError::input(format!(
            "{}: the ledger on its plant: {e}",
            r.path.display()
        ))
    })?;
    let held = replay
        .ledger
        .iter()
        .filter(|e| e.holds)
        .map(|e| format!("{}: {}", e.controller, e.claim))
        .collect();
    Ok((held, replay.ledger.len()))
}

/// `path` relative to the folder `from` (both taken from the working directory).
fn relative(path: &Path, from: &Path) -> PathBuf {
    let (Ok(p), Ok(f)) = (std::path::absolute(path), std::path::absolute(from)) else {
        return path.to_path_buf();
    };
    let (p, f): (Vec<Component>, Vec<Component>) =
        (p.components().collect(), f.components().collect());
    let common = p.iter().zip(&f).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..f.len() {
        out.push("..");
    }
    for c in &p[common..] {
        out.push(c);
    }
    out
}

/// The set the reports imply; report paths are written relative to `set_dir`, the folder the
/// set file goes to.
pub fn make_rigs(o: &MakeRigs, set_dir: &Path) -> Result<Selection, LabError> {
    if o.reports.is_empty() {
        return Err(LabError::input("no calibration report given: at least one"));
    }
    if o.draws == 0 {
        return Err(LabError::input("--draws must be at least 1"));
    }
    if o.seeds.is_empty() {
        return Err(LabError::input("--seeds must hold at least one seed"));
    }
    let mut reports = o
        .reports
        .iter()
        .map(|p| read_report(p))
        .collect::<Result<Vec<_>, _>>()?;
    if o.rule == Rule::Ledger {
        for r in &mut reports {
            (r.claims, r.claims_of) = ledger_held(r)?;
        }
    }
    let held_by_some: BTreeSet<&String> = reports.iter().flat_map(|r| &r.claims).collect();
    let mut scores = Vec::new();
    let mut models = Vec::new();
    for (i, r) in reports.iter().enumerate() {
        let broken: Vec<&&String> = held_by_some
            .iter()
            .filter(|c| !r.claims.contains(**c))
            .collect();
        // Ledger: dominated by a model holding all this one holds and more.
        let dominated_by = reports
            .iter()
            .find(|other| other.claims.len() > r.claims.len() && r.claims.is_subset(&other.claims));
        let skill = (1.0 - r.brier / COIN_BRIER).max(0.0);
        let ruled_out = match o.rule {
            Rule::Tables => broken
                .first()
                .map(|c| format!("breaks a claim another model holds ({c})")),
            Rule::Ledger => dominated_by.map(|d| {
                format!(
                    "dominated by {}: it holds all {} ledger claims this one holds, and {} more",
                    d.name,
                    r.claims.len(),
                    d.claims.len() - r.claims.len()
                )
            }),
        };
        let reason = if ruled_out.is_some() {
            ruled_out
        } else if skill == 0.0 {
            Some(format!(
                "held-out Brier {:.3} no better than a coin's 0.25",
                r.brier
            ))
        } else {
            None
        };
        let weight = if reason.is_some() { 0.0 } else { skill };
        scores.push(ModelScore {
            name: r.name.clone(),
            brier: r.brier,
            flags: r.flags,
            claims_held: r.claims.len(),
            claims_of: r.claims_of,
            weight,
            reason,
        });
        if weight == 0.0 {
            continue;
        }
        let keys: Vec<&String> = r.intervals.keys().collect();
        let seed = o.seed ^ (i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let draws = latin_hypercube(o.draws, keys.len(), seed)
            .into_iter()
            .map(|u| {
                keys.iter()
                    .zip(u)
                    .map(|(k, u)| {
                        let [lo, hi] = r.intervals[*k];
                        ((*k).clone(), (lo + u * (hi - lo)).clamp(lo, hi))
                    })
                    .collect()
            })
            .collect();
        models.push(Model {
            name: r.name.clone(),
            report: relative(&r.path, set_dir).to_string_lossy().into_owned(),
            brier: Some(r.brier),
            claims_held: Some(r.claims.len()),
            weight,
            plant: r.plant.clone(),
            intervals: r.intervals.clone(),
            draws,
        });
    }
    if models.is_empty() {
        return Err(LabError::input(
            "no model of these reports is plausible by the rule (each is ruled out by the paper's claims or scores no better than a coin)",
        ));
    }
    let total: f64 = models.iter().map(|m| m.weight).sum();
    for m in &mut models {
        m.weight /= total;
    }
    for s in &mut scores {
        s.weight /= total;
    }
    let set = RigSet {
        seeds: o.seeds.clone(),
        models,
    };
    // What is written must load: a report's interval the wrong way round fails here.
    set.check().map_err(LabError::input)?;
    Ok(Selection {
        set,
        scores,
        rule: o.rule,
    })
}

impl Selection {
    /// The set as its file: a header saying how it was made and what the rule did with every
    /// model, then the TOML. `command` is the command line that made it.
    pub fn to_file(&self, command: &str) -> Result<String, LabError> {
        let mut out = String::from("#:schema ../schema/rigs.schema.json\n");
        let _ = writeln!(
            out,
            "# The plausible-rig set of the model selection, made by:\n#   {command}"
        );
        out.push_str(match self.rule {
            Rule::Ledger => {
                "# Weight: the held-out Brier skill over a coin, max(0, 1 - B/0.25), normalised; none for a\n\
                 # model another dominates on the paper's ledger (it holds every claim this one holds, and\n\
                 # more). Draws: a seeded Latin hypercube in each fitted key's 90 % interval\n\
                 # (crates/lab/src/compare/make_rigs.rs).\n"
            }
            Rule::Tables => {
                "# Weight: the held-out Brier skill over a coin, max(0, 1 - B/0.25), normalised; none for a\n\
                 # model that breaks a table claim another model holds. Draws: a seeded Latin hypercube in\n\
                 # each fitted key's 90 % interval (crates/lab/src/compare/make_rigs.rs).\n"
            }
        });
        for s in &self.scores {
            let _ = writeln!(out, "#   {}", s.line());
        }
        let body = toml::to_string(&self.set)
            .map_err(|e| LabError::other(format!("cannot write the rig set: {e}")))?;
        out.push('\n');
        out.push_str(&body);
        Ok(out)
    }
}
