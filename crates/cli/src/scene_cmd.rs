//! `ballplate scene`: a scene as it runs, the whole default scene with every key explained,
//! the reference page of every file key, and the files' JSON Schemas.

use crate::Failure;
use ballplate_calibrate::schema::{FileKind, reference_page, schema_text};
use ballplate_lab::overrides::{Override, load_scene, parse_scene};
use ballplate_lab::schema::annotated_scene;
use std::path::Path;

/// The scene `--defaults` shows: the one required key set to the paper's best controller.
const DEFAULT_SCENE: &str = "[controller]\npreset = \"mpc3\"\n";

/// What to print.
pub enum Show<'a> {
    /// A scene file as it runs; with comments or as the recordings carry it.
    Scene { path: &'a Path, comments: bool },
    /// The default scene, commented.
    Defaults,
    /// The reference page (`scenes/README.md`).
    Reference,
    /// One JSON Schema (`scenes/schema/KIND.schema.json`).
    Schema(&'a str),
}

pub fn run(show: Show, overrides: &[Override]) -> Result<(), Failure> {
    let text = match show {
        Show::Scene { path, comments } => {
            let scene = load_scene(path, overrides).map_err(|e| Failure::input(e.0))?;
            // A scene is only good if its controller can be designed too (as `check`).
            ballplate_lab::controller::plan(&scene)
                .map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
            if comments {
                let title = format!(
                    "{} as it runs: every key with its unit, range and meaning.",
                    path.display()
                );
                annotated_scene(&scene, &title).map_err(|e| Failure::other(e.0))?
            } else {
                scene.to_toml().map_err(|e| Failure::other(e.0))?
            }
        }
        Show::Defaults => {
            let scene = parse_scene(DEFAULT_SCENE, Path::new("defaults.toml"), overrides)
                .map_err(|e| Failure::input(e.0))?;
            annotated_scene(&scene, DEFAULTS_TITLE).map_err(|e| Failure::other(e.0))?
        }
        Show::Reference => reference_page(),
        Show::Schema(kind) => {
            let kind = FileKind::from_name(kind).ok_or_else(|| {
                Failure::input(format!(
                    "--schema must be one of scene, sweep, calibration, plant, rigs, got `{kind}`"
                ))
            })?;
            schema_text(kind)
        }
    };
    print!("{text}");
    Ok(())
}

const DEFAULTS_TITLE: &str = "The whole default scene: the paper's lab, with controller.preset (the one key
without a default) set to mpc3. Each key says its unit, its valid range and where its value
comes from. A scene file needs only the keys it changes; `ballplate scene FILE` shows one as
it runs. For completion in editors, start a file with `#:schema PATH/scenes/schema/scene.schema.json`.";
