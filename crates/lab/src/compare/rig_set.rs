//! The plausible-rig set: the plant models the rig's data leave open, each with its weight,
//! its fitted plant, the 90 % intervals of its fitted keys and draws within them, and the
//! panel-noise seeds every rig runs with. A rig is one draw of one model: the twin's default
//! plant, then the model's fitted keys, then the draw's keys. `ballplate rigs` writes the set
//! from calibration reports (`super::make_rigs`); this file reads and checks it.
//!
//! ```toml
//! seeds = [0, 1]
//! [[model]]
//! name = "paper_table3_slow_noise"
//! weight = 0.57
//! [model.plant]
//! "plant.ball.rolling_resistance" = 0.0029
//! [model.intervals]
//! "plant.ball.rolling_resistance" = [0.0009, 0.003]
//! [[model.draw]]
//! "plant.ball.rolling_resistance" = 0.0021
//! ```

use crate::error::LabError;
use crate::overrides::{self, Override};
use crate::scene::toml_error;
use ballplate_twin::PlantParams;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The plant models a rig's data leave open (`ballplate compare --rigs`, what `ballplate rigs`
/// writes): each with its weight, fitted plant, 90 % intervals and draws inside them, and the
/// panel-noise seeds every rig runs with.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RigSet {
    /// Panel-noise seeds every rig runs with; at least one.
    #[schemars(extend("x-unit" = "1"), length(min = 1))]
    pub seeds: Vec<u64>,
    /// The models still plausible; at least one with a weight above 0.
    #[serde(rename = "model")]
    #[schemars(length(min = 1))]
    pub models: Vec<Model>,
}

/// One plant model of the set.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Model {
    /// The model's name (its calibration's), unique in the set.
    pub name: String,
    /// The calibration report the model comes from, relative to the set file (provenance:
    /// not read when the set runs).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub report: String,
    /// The held-out Brier score of Table 4's flags the weight comes from (provenance).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub brier: Option<f64>,
    /// The paper's claims the model's fit holds, of those its set's rule judged: the ledger's
    /// or the tables' (provenance).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub claims_held: Option<usize>,
    /// The model's share of belief; the set's weights need not sum to 1 (they are normalised).
    /// A model of weight 0 is kept for the record and not run.
    #[schemars(extend("x-unit" = "1", "minimum" = 0))]
    pub weight: f64,
    /// The fitted plant: dotted `plant.*` keys as `--set` writes them (what its calibration
    /// held fixed, then the fitted keys).
    #[schemars(with = "BTreeMap<String, serde_json::Value>")]
    pub plant: BTreeMap<String, toml::Value>,
    /// The 90 % interval [lo, hi] of every key a draw may set.
    pub intervals: BTreeMap<String, [f64; 2]>,
    /// The draws: each a value inside its interval for some of the interval keys (the rest
    /// keep the fitted plant's); at least one.
    #[serde(rename = "draw")]
    #[schemars(length(min = 1))]
    pub draws: Vec<BTreeMap<String, f64>>,
}

/// One rig of the set: one draw of one model, with its full plant.
#[derive(Clone, Debug)]
pub struct Rig {
    /// The model's position in the set.
    pub model: usize,
    /// The model's name.
    pub model_name: String,
    /// The draw's position in the model.
    pub draw: usize,
    /// The draw's values (the keys the model's intervals leave open).
    pub values: BTreeMap<String, f64>,
    /// The rig's share of the set: its model's normalised weight over its model's draws.
    pub weight: f64,
    /// The whole plant as a plant file (every `plant.*` key), what `--plant FILE` takes.
    pub plant_file: String,
    /// The same plant as overrides, in file order.
    pub plant: Vec<Override>,
}

impl RigSet {
    /// Reads and checks the set file at `path`.
    pub fn load(path: &Path) -> Result<RigSet, LabError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            LabError::input(format!("{}: cannot read the rig set: {e}", path.display()))
        })?;
        Self::parse(&text, path)
    }

    /// Parses and checks a set's text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<RigSet, LabError> {
        let set: RigSet = toml::from_str(text).map_err(|e| toml_error(text, path, &e))?;
        set.check()
            .map_err(|m| LabError::input(format!("{}: {m}", path.display())))?;
        Ok(set)
    }

    /// The checks of a loaded set: seeds, unique names, weights, keys, draws inside their
    /// intervals.
    pub(super) fn check(&self) -> Result<(), String> {
        if self.seeds.is_empty() {
            return Err("seeds must hold at least one seed".into());
        }
        if self.models.is_empty() {
            return Err("holds no [[model]]: a rig set needs at least one".into());
        }
        for (i, m) in self.models.iter().enumerate() {
            let at = format!("model[{i}] ({})", m.name);
            if m.name.is_empty() {
                return Err(format!("model[{i}].name must not be empty"));
            }
            if self.models[..i].iter().any(|o| o.name == m.name) {
                return Err(format!("{at}.name: the name is used by an earlier model"));
            }
            if !(m.weight.is_finite() && m.weight >= 0.0) {
                return Err(format!(
                    "{at}.weight = {}: expected a finite number ≥ 0",
                    m.weight
                ));
            }
            if let Some(k) = m.plant.keys().find(|k| !k.starts_with("plant.")) {
                return Err(format!("{at}.plant: key {k} is not a plant.* key"));
            }
            for (k, [lo, hi]) in &m.intervals {
                if !k.starts_with("plant.") {
                    return Err(format!("{at}.intervals: key {k} is not a plant.* key"));
                }
                if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                    return Err(format!(
                        "{at}.intervals: key {k} = [{lo}, {hi}]: expected finite lo ≤ hi"
                    ));
                }
            }
            if m.draws.is_empty() {
                return Err(format!("{at}: holds no [[model.draw]]: at least one"));
            }
            for (j, d) in m.draws.iter().enumerate() {
                for (k, v) in d {
                    let Some([lo, hi]) = m.intervals.get(k) else {
                        return Err(format!(
                            "{at}.draw[{j}]: key {k} has no interval in the model (expected one of {})",
                            m.intervals.keys().cloned().collect::<Vec<_>>().join(", ")
                        ));
                    };
                    if !(v.is_finite() && lo <= v && v <= hi) {
                        return Err(format!(
                            "{at}.draw[{j}]: key {k} = {v} is outside its 90 % interval [{lo}, {hi}]"
                        ));
                    }
                }
            }
        }
        if !self.models.iter().any(|m| m.weight > 0.0) {
            return Err("every model has weight 0: at least one must weigh more".into());
        }
        Ok(())
    }

    /// Every rig of the models that weigh, in file order, each plant checked as a plant file
    /// is; `path` names the set in errors.
    pub fn rigs(&self, path: &Path) -> Result<Vec<Rig>, LabError> {
        let total: f64 = self.models.iter().map(|m| m.weight).sum();
        let mut out = Vec::new();
        for (i, m) in self.models.iter().enumerate() {
            if m.weight <= 0.0 {
                continue;
            }
            for (j, d) in m.draws.iter().enumerate() {
                let mut keys: Vec<Override> = m
                    .plant
                    .iter()
                    .map(|(k, v)| Override {
                        key: k.clone(),
                        value: v.clone(),
                    })
                    .collect();
                keys.extend(d.iter().map(|(k, v)| Override {
                    key: k.clone(),
                    value: toml::Value::Float(*v),
                }));
                let at = format!("{}: model[{i}] ({}).draw[{j}]", path.display(), m.name);
                let scene = overrides::parse_scene(PLANT_ONLY, path, &keys)
                    .map_err(|e| LabError::input(format!("{at}: {}", e.0)))?;
                let plant_file =
                    plant_file(&scene.plant).map_err(|e| LabError::input(format!("{at}: {e}")))?;
                let plant = overrides::plant_overrides(&plant_file, path)?;
                out.push(Rig {
                    model: i,
                    model_name: m.name.clone(),
                    draw: j,
                    values: d.clone(),
                    weight: m.weight / total / m.draws.len() as f64,
                    plant_file,
                    plant,
                });
            }
        }
        Ok(out)
    }
}

/// A scene that is only there to check a plant (a scene needs a controller).
const PLANT_ONLY: &str = "[controller]\npreset = \"mpc3\"\n";

/// A plant as a plant file holding every `plant.*` key, so applied over any scene it gives
/// this plant whatever the scene's own `[plant]` says. An unset breakaway ratio is written as
/// its meaning, 1 (the scene's own could not be unset by a file).
pub fn plant_file(plant: &PlantParams) -> Result<String, String> {
    #[derive(Serialize)]
    struct File<'a> {
        plant: &'a PlantParams,
    }
    let mut plant = plant.clone();
    if plant.ball.static_rolling_resistance.is_none() {
        plant.ball.breakaway_ratio.get_or_insert(1.0);
    }
    toml::to_string(&File { plant: &plant }).map_err(|e| format!("cannot write the plant: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SET: &str = "seeds = [0]\n[[model]]\nname = \"m\"\nweight = 1.0\n[model.plant]\n\"plant.ball.rolling_resistance\" = 0.002\n[model.intervals]\n\"plant.servo.lag_s[1]\" = [0.0, 0.08]\n[[model.draw]]\n\"plant.servo.lag_s[1]\" = 0.04\n";

    fn err(text: &str) -> String {
        RigSet::parse(text, Path::new("set.toml"))
            .unwrap_err()
            .message
    }

    #[test]
    fn a_rig_is_defaults_then_the_model_then_the_draw() {
        let p = Path::new("set.toml");
        let set = RigSet::parse(SET, p).unwrap();
        let rigs = set.rigs(p).unwrap();
        assert_eq!(rigs.len(), 1);
        let plant = overrides::parse_scene(PLANT_ONLY, p, &rigs[0].plant)
            .unwrap()
            .plant;
        assert_eq!(plant.ball.rolling_resistance, 0.002);
        assert_eq!(plant.servo.lag_s.0, [0.0, 0.04]);
        assert_eq!(rigs[0].weight, 1.0);
    }

    #[test]
    fn bad_sets_get_one_line_naming_the_key() {
        let e = err(&SET.replace("0.04", "0.09"));
        assert!(
            e.contains("set.toml") && e.contains("lag_s[1]") && e.contains("outside"),
            "{e}"
        );
        let e = err(&SET.replace(
            "\"plant.servo.lag_s[1]\" = 0.04",
            "\"plant.servo.lag\" = 0.04",
        ));
        assert!(
            e.contains("plant.servo.lag ") && e.contains("no interval"),
            "{e}"
        );
        let e = err("seeds = [0]\n");
        assert!(e.contains("model"), "{e}");
        let e = err(&SET.replace("seeds = [0]", "seeds = []"));
        assert!(e.contains("seeds"), "{e}");
        let e = err(&SET.replace("weight = 1.0", "weight = 0.0"));
        assert!(e.contains("weight 0"), "{e}");
        let e = err(&SET.replace("weight = 1.0", "wieght = 1.0"));
        assert!(e.contains("wieght"), "{e}");
        assert!(!e.contains('\n'), "{e}");
        // A key the plant does not have fails when the rig is built, before any run.
        let bad = SET.replace(
            "rolling_resistance\" = 0.002",
            "rolling_resistanc\" = 0.002",
        );
        let set = RigSet::parse(&bad, Path::new("set.toml")).unwrap();
        let e = set.rigs(Path::new("set.toml")).unwrap_err().message;
        assert!(
            e.contains("rolling_resistanc") && e.contains("draw[0]"),
            "{e}"
        );
    }
}
