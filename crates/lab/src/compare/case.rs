//! The runs of a comparison: every rig of the set, with every seed, under every law, each
//! the base scene with the rig's whole plant, then the user's `--set` keys, then the law's
//! `controller.*` keys (so `ballplate run SCENE --plant RIG.toml --set … --seed N` is the same
//! run). Every scene is built and checked before anything runs.

use super::law::Law;
use super::rig_set::Rig;
use crate::error::LabError;
use crate::overrides::{self, Override};
use crate::sweep::SweepPoint;
use std::path::Path;

/// Where a run sits: the law, rig and seed positions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Place {
    /// The law's position.
    pub law: usize,
    /// The rig's position.
    pub rig: usize,
    /// The seed's position in the set's seeds.
    pub seed: usize,
}

/// The index of a run: rig-major, then seed, then law, so one rig's runs sit together.
pub fn index(p: Place, seeds: usize, laws: usize) -> usize {
    (p.rig * seeds + p.seed) * laws + p.law
}

/// Every run as a sweep point (index, its law / model / draw as values, seed, scene), in index
/// order. Errors name the scene, and the law or rig that made a scene invalid.
pub fn cases(
    scene_text: &str,
    scene_path: &Path,
    rigs: &[Rig],
    seeds: &[u64],
    laws: &[Law],
    sets: &[Override],
) -> Result<Vec<SweepPoint>, LabError> {
    let mut out = Vec::with_capacity(rigs.len() * seeds.len() * laws.len());
    for (r, rig) in rigs.iter().enumerate() {
        let mut scenes = Vec::with_capacity(laws.len());
        for law in laws {
            let mut keys = rig.plant.clone();
            keys.extend_from_slice(sets);
            keys.extend(law.overrides.iter().cloned());
            let scene = overrides::parse_scene(scene_text, scene_path, &keys).map_err(|e| {
                LabError::input(format!(
                    "law `{}` on rig {r} ({} draw {}): {}",
                    law.spec, rig.model_name, rig.draw, e.0
                ))
            })?;
            scenes.push(scene);
        }
        for (s, &seed) in seeds.iter().enumerate() {
            for (l, law) in laws.iter().enumerate() {
                let mut scene = scenes[l].clone();
                scene.seed = seed;
                out.push(SweepPoint {
                    index: index(
                        Place {
                            law: l,
                            rig: r,
                            seed: s,
                        },
                        seeds.len(),
                        laws.len(),
                    ),
                    values: vec![
                        ("law".into(), law.spec.clone()),
                        ("model".into(), rig.model_name.clone()),
                        ("draw".into(), rig.draw.to_string()),
                    ],
                    seed,
                    scene,
                });
            }
        }
    }
    Ok(out)
}
