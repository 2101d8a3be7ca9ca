//! Scene overrides: `KEY=VALUE` pairs that replace one dotted key of a scene
//! (`plant.ball.rolling_resistance=0.002`) before it is validated, so an override is checked
//! exactly as the same line in the scene file would be. Sweeps use them for their grid points;
//! `ballplate run --set` and `ballplate replay --set` for a one-off variant of a scene or of
//! the whole paper.

use crate::scene::{Scene, SceneError, toml_error};
use std::path::Path;

/// One `key = value` replacement.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    /// Dotted key, as in the scene file's tables (`plant.servo.lag_s`).
    pub key: String,
    pub value: toml::Value,
}

impl std::fmt::Display for Override {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}={}", self.key, self.value)
    }
}

/// Parses `KEY=VALUE`. VALUE is a TOML value (`0.002`, `[0.001, 0.0]`, `"median"`); a bare
/// word that is not TOML (`median`) is taken as a string, so the scene's own validation, not
/// this parser, says whether it fits the key.
pub fn parse(text: &str) -> Result<Override, String> {
    let (key, value) = text
        .split_once('=')
        .ok_or_else(|| format!("`{text}` must be KEY=VALUE"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(format!(
            "`{text}`: KEY must be a dotted scene key such as plant.ball.mass_kg"
        ));
    }
    let value = value.trim();
    let value = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(value.into())),
        Err(_) => toml::Value::String(value.into()),
    };
    Ok(Override {
        key: key.to_string(),
        value,
    })
}

/// Parses and validates scene `text` (named `path` in errors) with `overrides` applied in
/// order. An error names the overrides, as the scene file alone may be fine.
pub fn parse_scene(text: &str, path: &Path, overrides: &[Override]) -> Result<Scene, SceneError> {
    if overrides.is_empty() {
        return Scene::parse(text, path);
    }
    let mut table: toml::Table = toml::from_str(text).map_err(|e| toml_error(text, path, &e))?;
    for o in overrides {
        set_key(&mut table, &o.key, o.value.clone())
            .map_err(|m| SceneError(format!("{}: key {}: {m}", path.display(), o.key)))?;
    }
    let text = toml::to_string(&table).map_err(|e| SceneError(e.to_string()))?;
    let label = overrides
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(", ");
    // Line numbers would point into the rewritten text, not the user's file: name the
    // overrides instead.
    let mut scene: Scene = toml::from_str(&text).map_err(|e| {
        SceneError(format!(
            "{}: {} (with {label})",
            path.display(),
            e.message().trim().replace('\n', " ")
        ))
    })?;
    scene
        .finish(path)
        .map_err(|e| SceneError(format!("{} (with {label})", e.0)))?;
    Ok(scene)
}

/// Reads the scene file at `path` and parses it with `overrides` (see [`parse_scene`]).
pub fn load_scene(path: &Path, overrides: &[Override]) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        SceneError(format!(
            "{}: cannot read the scene file: {e}",
            path.display()
        ))
    })?;
    parse_scene(&text, path, overrides)
}

/// Sets a dotted key (`plant.ball.mass_kg`) in a TOML table, creating tables on the way.
fn set_key(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().filter(|s| !s.is_empty()).ok_or("is empty")?;
    let mut t = table;
    for p in parts {
        let entry = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = entry
            .as_table_mut()
            .ok_or_else(|| format!("{p} is not a table"))?;
    }
    t.insert(last.to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "[controller]\npreset = \"mpc3\"\n";

    #[test]
    fn values_are_toml_and_bare_words_are_strings() {
        let o = parse("plant.ball.rolling_resistance=0.002").unwrap();
        assert_eq!(o.key, "plant.ball.rolling_resistance");
        assert_eq!(o.value, toml::Value::Float(0.002));
        let o = parse("plant.plate.level_error_rad = [0.001, 0.0]").unwrap();
        assert_eq!(o.value.as_array().map(Vec::len), Some(2));
        let o = parse("filters.averaging=median").unwrap();
        assert_eq!(o.value, toml::Value::String("median".into()));
    }

    #[test]
    fn malformed_pairs_are_refused() {
        assert!(parse("plant.ball.mass_kg").is_err());
        assert!(parse("=0.1").is_err());
        assert!(parse("plant..mass_kg=0.1").is_err());
    }

    #[test]
    fn an_override_is_validated_like_the_scene_line() {
        let path = Path::new("base.toml");
        let s = parse_scene(
            BASE,
            path,
            &[parse("plant.ball.rolling_resistance=0.002").unwrap()],
        )
        .unwrap();
        assert_eq!(s.plant.ball.rolling_resistance, 0.002);
        assert_eq!(s.controller.preset, "mpc3");

        let typo = parse_scene(BASE, path, &[parse("plant.ball.mas_kg=0.1").unwrap()]);
        let msg = typo.unwrap_err().0;
        assert!(msg.contains("mas_kg") && msg.contains("base.toml"), "{msg}");

        let negative = parse_scene(BASE, path, &[parse("plant.ball.mass_kg=-1").unwrap()]);
        let msg = negative.unwrap_err().0;
        assert!(
            msg.contains("mass_kg") && msg.contains("with plant.ball.mass_kg=-1"),
            "{msg}"
        );

        let not_a_table = parse_scene(BASE, path, &[parse("controller.preset.x=1").unwrap()]);
        assert!(not_a_table.unwrap_err().0.contains("preset is not a table"));
    }
}
