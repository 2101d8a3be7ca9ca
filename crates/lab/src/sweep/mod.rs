//! Parameter sweeps: one base scene, a grid of values for some of its keys, and seeds. Each
//! grid point is the base scene with those keys replaced, validated like any scene (so a typo
//! in a key fails before anything runs), then run.
//!
//! ```toml
//! scene = "../paper/fig04_mpc2.toml"      # relative to the sweep file
//! seeds = [0, 1, 2]                       # default [the scene's seed]
//! [[vary]]
//! key = "plant.ball.rolling_resistance"
//! values = [0.0, 0.0005, 0.001, 0.002]
//! [[vary]]
//! key = "plant.servo.deadband_us"
//! values = [0.0, 5.0]
//! ```

pub mod journal;
pub mod manifest;
pub mod merge;
pub mod run;
pub mod table;

pub use journal::Entry;
pub use merge::{Merged, merge};
pub use run::{SweepOptions, SweepOutcome, run_preset, run_sweep};

use crate::overrides::{self, Override};
use crate::scene::{Scene, SceneError};
use schemars::JsonSchema;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A sweep file: one base scene, a grid of values for some of its keys, and seeds.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct SweepFile {
    /// The base scene, relative to the sweep file.
    scene: PathBuf,
    /// Seeds every grid point runs with. Default: the base scene's seed.
    #[serde(default)]
    #[schemars(extend("x-unit" = "1"))]
    seeds: Vec<u64>,
    /// The keys to vary; the grid is every combination of their values.
    #[serde(default)]
    vary: Vec<Vary>,
}

/// One varied key.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct Vary {
    /// A dotted scene key (`plant.ball.rolling_resistance`), or one component of an array
    /// (`plant.plate.level_error_rad[1]`).
    key: String,
    /// The values the key takes, each checked as the scene line would be; at least one.
    #[schemars(with = "Vec<serde_json::Value>", length(min = 1))]
    values: Vec<toml::Value>,
}

/// One run of a sweep: the scene with its grid values applied, and the seed.
#[derive(Clone, Debug)]
pub struct SweepPoint {
    /// Position in the whole grid (before sharding), for stable output order.
    pub index: usize,
    /// The grid values, as `key = value` pairs.
    pub values: Vec<(String, String)>,
    /// The seed of the point's run.
    pub seed: u64,
    /// The scene with the point's values applied, validated.
    pub scene: Scene,
}

/// Parses a shard `I/N` (`--shard`) with 0 ≤ I < N.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (i, n) = s.split_once('/').ok_or("expected I/N, e.g. 0/4")?;
    let (i, n): (usize, usize) = (
        i.trim()
            .parse()
            .map_err(|_| format!("shard index {i:?} is not a number"))?,
        n.trim()
            .parse()
            .map_err(|_| format!("shard count {n:?} is not a number"))?,
    );
    if n == 0 || i >= n {
        return Err(format!("shard {i}/{n}: need 0 ≤ I < N"));
    }
    Ok((i, n))
}

/// Reads a sweep file and expands its grid into validated scenes. `shard` = (i, n) keeps the
/// points whose index is i modulo n. `base` overrides (a `--plant` file) apply to every point
/// before its grid values.
pub fn load(
    path: &Path,
    shard: (usize, usize),
    base: &[Override],
) -> Result<Vec<SweepPoint>, SceneError> {
    let err = |m: String| SceneError(format!("{}: {m}", path.display()));
    let text = std::fs::read_to_string(path)
        .map_err(|e| err(format!("cannot read the sweep file: {e}")))?;
    let sweep: SweepFile =
        toml::from_str(&text).map_err(|e| err(e.message().trim().replace('\n', " ")))?;
    let base_path = path.parent().unwrap_or(Path::new(".")).join(&sweep.scene);
    let base_text = std::fs::read_to_string(&base_path)
        .map_err(|e| err(format!("scene: cannot read {}: {e}", base_path.display())))?;
    for (i, v) in sweep.vary.iter().enumerate() {
        if v.values.is_empty() {
            return Err(err(format!(
                "vary[{i}].values must hold at least one value"
            )));
        }
    }
    let base_seed = Scene::parse(&base_text, &base_path)?.seed;
    let seeds = if sweep.seeds.is_empty() {
        vec![base_seed]
    } else {
        sweep.seeds.clone()
    };

    let sizes: Vec<usize> = sweep.vary.iter().map(|v| v.values.len()).collect();
    let combos: usize = sizes.iter().product::<usize>() * seeds.len();
    let mut out = Vec::new();
    for index in (0..combos).filter(|i| i % shard.1 == shard.0) {
        let mut rest = index / seeds.len();
        let seed = seeds[index % seeds.len()];
        let mut overrides = base.to_vec();
        for v in &sweep.vary {
            overrides.push(Override {
                key: v.key.clone(),
                value: v.values[rest % v.values.len()].clone(),
            });
            rest /= v.values.len();
        }
        let mut scene = overrides::parse_scene(&base_text, &base_path, &overrides)?;
        let values = overrides[base.len()..]
            .iter()
            .map(|o| (o.key.clone(), o.value.to_string()))
            .collect();
        scene.seed = seed;
        out.push(SweepPoint {
            index,
            values,
            seed,
            scene,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    fn scratch(name: &str) -> crate::scratch::Scratch {
        crate::scratch::Scratch::new(&format!("ballplate-sweep-{name}"))
    }

    #[test]
    fn grid_times_seeds_and_shards() {
        let d = scratch("grid");
        write(
            &d,
            "base.toml",
            "duration_s = 1.0\n[controller]\npreset = \"lqr2\"\n",
        );
        let s = write(
            &d,
            "s.toml",
            "scene = \"base.toml\"\nseeds = [1, 2]\n[[vary]]\nkey = \"plant.ball.rolling_resistance\"\nvalues = [0.0, 0.001, 0.002]\n[[vary]]\nkey = \"controller.preset\"\nvalues = [\"lqr2\", \"lqr3\"]\n",
        );
        let all = load(&s, (0, 1), &[]).unwrap();
        assert_eq!(all.len(), 12);
        let mus: Vec<f64> = all
            .iter()
            .map(|p| p.scene.plant.ball.rolling_resistance)
            .collect();
        assert!(mus.contains(&0.002) && mus.contains(&0.0));
        assert!(
            all.iter()
                .any(|p| p.scene.controller.preset == "lqr3" && p.seed == 2)
        );
        let a = load(&s, (0, 2), &[]).unwrap();
        let b = load(&s, (1, 2), &[]).unwrap();
        assert_eq!(a.len() + b.len(), 12);
        assert!(a.iter().all(|p| p.index % 2 == 0) && b.iter().all(|p| p.index % 2 == 1));
    }

    #[test]
    fn a_typo_in_a_key_fails_before_running() {
        let d = scratch("typo");
        write(&d, "base.toml", "[controller]\npreset = \"lqr2\"\n");
        let s = write(
            &d,
            "s.toml",
            "scene = \"base.toml\"\n[[vary]]\nkey = \"plant.ball.mas_kg\"\nvalues = [0.1]\n",
        );
        let e = load(&s, (0, 1), &[]).unwrap_err().0;
        assert!(e.contains("mas_kg"), "{e}");
    }
}
