//! `ballplate design <preset|scene.toml> [--json] [--emit-rust FILE]`

use crate::Failure;
use crate::output::write_atomically;
use ballplate_design::{DesignOptions, Preset, design, emit_rust};
use ballplate_lab::Scene;
use ballplate_lab::controller::design_options;
use std::path::Path;

pub fn run(target: &str, json: bool, emit: Option<&Path>) -> Result<(), Failure> {
    if let Some(path) = emit {
        crate::output::ready_file(path)?;
    }
    let (preset, options) = if target.ends_with(".toml") || Path::new(target).is_file() {
        let scene = Scene::load(Path::new(target)).map_err(|e| Failure::input(e.0))?;
        let preset = Preset::from_name(&scene.controller.preset)
            .map_err(|e| Failure::input(format!("{target}: controller.preset: {e}")))?;
        (preset, design_options(&scene))
    } else {
        let preset = Preset::from_name(target).map_err(|e| Failure::input(e.to_string()))?;
        (preset, DesignOptions::default())
    };
    let d = design(preset, &options).map_err(|e| Failure::input(format!("{target}: {e}")))?;
    let report = d.report();
    if json {
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| Failure::other(format!("cannot encode the design as JSON: {e}")))?;
        println!("{text}");
    } else {
        print!("{report}");
    }
    if let Some(path) = emit {
        write_atomically(path, emit_rust(&d).as_bytes())?;
        if !json {
            println!("gains written to {}", path.display());
        }
    }
    Ok(())
}
