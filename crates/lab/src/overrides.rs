//! Scene overrides: `KEY=VALUE` pairs that replace one dotted key of a scene
//! (`plant.ball.rolling_resistance=0.002`) before it is validated, so an override is checked
//! exactly as the same line in the scene file would be. Sweeps use them for their grid points;
//! `ballplate run --set` and `ballplate replay --set` for a one-off variant of a scene or of
//! the whole paper; `--plant FILE` applies every key of a plant fragment (what `ballplate
//! calibrate` writes) the same way.
//!
//! A key may end in an index, `plant.plate.level_error_rad[1]=0.002`, to replace one
//! component of an array (a per-axis setting written as one number for both axes is spread to
//! [x, y] first); the other components keep the scene's value or the default.

use crate::scene::{Scene, SceneError, error_message, toml_error};
use std::path::Path;

/// One `key = value` replacement.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    /// Dotted key, as in the scene file's tables (`plant.servo.lag_s`).
    pub key: String,
    /// The value, as the scene file would write it.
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
    split_index(key)?;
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
    let mut table: toml::Table = if overrides.iter().any(|o| o.key.ends_with(']')) {
        // An indexed key changes one component of an array the file may not spell out:
        // start from the scene with every default written.
        let full = Scene::parse(text, path)?.to_toml()?;
        toml::from_str(&full).map_err(|e| toml_error(&full, path, &e))?
    } else {
        toml::from_str(text).map_err(|e| toml_error(text, path, &e))?
    };
    for o in overrides {
        set_key(&mut table, &o.key, from_working_directory(o))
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
            error_message(&text, &e)
        ))
    })?;
    scene
        .finish(path)
        .map_err(|e| SceneError(format!("{} (with {label})", e.0)))?;
    Ok(scene)
}

/// An override's value, with a relative `controller.policy` path made absolute from the
/// working directory: given on the command line (or from Python), a path is the user's, not
/// the scene file's (which a path written in the file is relative to).
fn from_working_directory(o: &Override) -> toml::Value {
    match (&o.value, o.key.as_str()) {
        (toml::Value::String(p), "controller.policy") if Path::new(p).is_relative() => {
            std::path::absolute(p).map_or_else(
                |_| o.value.clone(),
                |a| toml::Value::String(a.to_string_lossy().into_owned()),
            )
        }
        _ => o.value.clone(),
    }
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

/// Reads a plant fragment (a TOML file holding only a `[plant]` table, as `ballplate
/// calibrate` writes it) as one override per key, in file order.
pub fn load_plant_file(path: &Path) -> Result<Vec<Override>, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        SceneError(format!(
            "{}: cannot read the plant file: {e}",
            path.display()
        ))
    })?;
    plant_overrides(&text, path)
}

/// The overrides of a plant fragment's text; `path` names it in errors (see
/// [`load_plant_file`]).
pub fn plant_overrides(text: &str, path: &Path) -> Result<Vec<Override>, SceneError> {
    let table: toml::Table = toml::from_str(text).map_err(|e| toml_error(text, path, &e))?;
    let err = |m: String| SceneError(format!("{}: {m}", path.display()));
    let mut out = Vec::new();
    for (key, value) in table {
        match value {
            toml::Value::Table(t) if key == "plant" => flatten("plant", t, &mut out),
            _ => {
                return Err(err(format!(
                    "key {key}: a plant file holds only plant.* keys (a [plant] table)"
                )));
            }
        }
    }
    if out.is_empty() {
        return Err(err("holds no plant.* key".into()));
    }
    Ok(out)
}

fn flatten(prefix: &str, table: toml::Table, out: &mut Vec<Override>) {
    for (k, v) in table {
        let key = format!("{prefix}.{k}");
        match v {
            toml::Value::Table(t) => flatten(&key, t, out),
            value => out.push(Override { key, value }),
        }
    }
}

/// Splits `name[i]` into (`name`, Some(i)); a key without an index gives None.
fn split_index(key: &str) -> Result<(&str, Option<usize>), String> {
    let Some(open) = key.find('[') else {
        return Ok((key, None));
    };
    let index = key[open + 1..]
        .strip_suffix(']')
        .and_then(|i| i.parse::<usize>().ok())
        .ok_or_else(|| format!("`{key}`: an index must read NAME[N], e.g. level_error_rad[1]"))?;
    if key[..open].is_empty() || key[..open].ends_with('.') {
        return Err(format!("`{key}`: the index must follow a key name"));
    }
    Ok((&key[..open], Some(index)))
}

/// Sets a dotted key (`plant.ball.mass_kg`, or one component: `plant.servo.lag_s[1]`) in a
/// TOML table, creating tables on the way.
fn set_key(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let (key, index) = split_index(key)?;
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
    let Some(i) = index else {
        t.insert(last.to_string(), value);
        return Ok(());
    };
    let current = t
        .get_mut(last)
        .ok_or_else(|| format!("{last} is not a key of this table, so [{i}] names nothing"))?;
    if !current.is_array() {
        // A per-axis setting written as one number: spread it to [x, y] first.
        let both = current.clone();
        *current = toml::Value::Array(vec![both.clone(), both]);
    }
    let array = current.as_array_mut().ok_or("is not an array")?;
    let len = array.len();
    let slot = array
        .get_mut(i)
        .ok_or_else(|| format!("index {i} is out of range (the array has {len} values)"))?;
    *slot = value;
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
    fn an_index_replaces_one_component() {
        let path = Path::new("base.toml");
        let s = parse_scene(
            BASE,
            path,
            &[parse("plant.plate.level_error_rad[1]=0.002").unwrap()],
        )
        .unwrap();
        assert_eq!(s.plant.plate.level_error_rad, [0.0, 0.002]);
        // A per-axis scalar spreads to both axes, then one changes.
        let s = parse_scene(
            "[controller]\npreset = \"mpc3\"\n[plant.servo]\nlag_s = 0.01\n",
            path,
            &[parse("plant.servo.lag_s[0]=0.03").unwrap()],
        )
        .unwrap();
        assert_eq!(s.plant.servo.lag_s.0, [0.03, 0.01]);
        let e = parse_scene(
            BASE,
            path,
            &[parse("plant.plate.level_error_rad[2]=0.0").unwrap()],
        )
        .unwrap_err()
        .0;
        assert!(e.contains("out of range"), "{e}");
        assert!(parse("plant.servo.lag_s[x]=1").is_err());
        assert!(parse("[0]=1").is_err());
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
