//! JSON Schemas of ballplate's files (scenes, sweeps, plant fragments, rig sets here; calibrations in
//! `ballplate_calibrate::schema`, which also lists every kind), generated from the very types
//! that read them: each key's description is its doc comment, its unit an
//! `x-unit` keyword beside it, its range the schema's `minimum`/`maximum` keywords, which a test
//! holds against the validation (`tests/tests/scene_reference.rs`). The reference page
//! (`scenes/README.md`) and `ballplate scene --defaults` are written from these schemas, so
//! there is one description per key.
//!
//! Committed under `scenes/schema/`; a file names its schema on its first line
//! (`#:schema ../schema/scene.schema.json`), which taplo / Even Better TOML read to complete
//! and check keys while typing.

mod annotated_scene;

pub use annotated_scene::annotated_scene;

use crate::Scene;
use crate::sweep::SweepFile;
use ballplate_twin::PlantParams;
use schemars::JsonSchema;
use schemars::generate::SchemaSettings;
use serde::Deserialize;
use serde_json::{Map, Value};

/// A plant fragment: a `[plant]` table and nothing else.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct PlantFile {
    /// The plant keys this file sets; the others keep the scene's values.
    #[serde(default)]
    #[expect(
        dead_code,
        reason = "read for its schema only; `load_plant_file` reads the file"
    )]
    plant: PlantParams,
}

/// The JSON Schema (draft 07, which taplo and most editors read) of the file type `T`, titled
/// `title`. Every kind of file has its schema made here, the calibration's too
/// (`ballplate_calibrate::schema`), so the per-axis bounds are spread alike in all of them.
pub fn schema_for<T: JsonSchema>(title: &str) -> Value {
    let mut root = SchemaSettings::draft07()
        .into_generator()
        .into_root_schema_for::<T>();
    root.insert("title".into(), title.into());
    let mut value = root.to_value();
    spread_per_axis_bounds(&mut value);
    value
}

/// The schema of a scene (`ballplate run`, `check`).
pub fn scene_schema() -> Value {
    schema_for::<Scene>("ballplate scene")
}

/// The schema of a sweep (`ballplate sweep`).
pub fn sweep_schema() -> Value {
    schema_for::<SweepFile>("ballplate sweep")
}

/// The schema of a plant fragment (`--plant`, what `calibrate` writes).
pub fn plant_schema() -> Value {
    schema_for::<PlantFile>("ballplate plant fragment")
}

/// The schema of a plausible-rig set (`ballplate compare --rigs`, what `ballplate rigs`
/// writes).
pub fn rigs_schema() -> Value {
    schema_for::<crate::compare::RigSet>("ballplate plausible-rig set")
}

/// A schema as committed: pretty JSON with a final newline.
pub fn committed_text(schema: &Value) -> String {
    let mut text = serde_json::to_string_pretty(schema).unwrap_or_default();
    text.push('\n');
    text
}

const BOUNDS: [&str; 4] = ["minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum"];

/// A per-axis setting's bounds are written beside it once; they hold for the one number and for
/// each of the two.
fn spread_per_axis_bounds(v: &mut Value) {
    match v {
        Value::Object(map) => {
            if map.get("x-per-axis") == Some(&Value::Bool(true)) {
                let bounds: Map<String, Value> = BOUNDS
                    .iter()
                    .filter_map(|k| map.get(*k).map(|b| (k.to_string(), b.clone())))
                    .collect();
                if let Some(Value::Array(forms)) = map.get_mut("anyOf") {
                    for form in forms {
                        let target = match form.get_mut("items") {
                            Some(items) => items,
                            None => form,
                        };
                        if let Value::Object(t) = target {
                            t.extend(bounds.clone());
                        }
                    }
                }
            }
            map.values_mut().for_each(spread_per_axis_bounds);
        }
        Value::Array(items) => items.iter_mut().for_each(spread_per_axis_bounds),
        _ => {}
    }
}

/// One key of a file, as the reference page and `scene --defaults` describe it.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyDoc {
    /// Dotted key (`plant.ball.mass_kg`); `[]` marks an array of tables
    /// (`setpoints.steps[].t_s`).
    pub key: String,
    /// Only under this condition (`kind = "square"`), or empty.
    pub when: String,
    /// `number`, `integer`, `string`, `bool`, `[number; 2]`, `number or [x, y]`, …
    pub ty: String,
    /// Unit of a numeric key (`1` = dimensionless).
    pub unit: Option<String>,
    /// The valid range or values, as text (`> 0`, `[0, 1]`, `one of mean, median`).
    pub range: String,
    /// The default as TOML text, `unset`, or `required`.
    pub default: String,
    /// The doc comment: meaning, default's source.
    pub description: String,
    /// True for a table (its keys follow), false for a value.
    pub is_table: bool,
}

/// Every key of `schema` in the order the types declare them, tables before their keys.
pub fn keys(schema: &Value) -> Vec<KeyDoc> {
    let mut out = Vec::new();
    walk(schema, schema, "", "", &mut out);
    out
}

/// `node` with `$ref` (also inside a one-element `allOf`, or beside `null` in an `anyOf`: an
/// optional table) replaced by its definition, and the node's own description kept.
fn resolve<'a>(root: &'a Value, node: &'a Value) -> &'a Value {
    let optional = || {
        let any = node.get("anyOf")?.as_array()?;
        let null = |v: &Value| v.get("type").and_then(Value::as_str) == Some("null");
        match any.as_slice() {
            [a, b] if null(b) => a.get("$ref"),
            [a, b] if null(a) => b.get("$ref"),
            _ => None,
        }
    };
    let target = node
        .get("$ref")
        .or_else(|| node.get("allOf")?.as_array()?.first()?.get("$ref"))
        .or_else(optional)
        .and_then(Value::as_str)
        .and_then(|r| r.strip_prefix("#/"))
        .and_then(|p| p.split('/').try_fold(root, |v, part| v.get(part)));
    target.unwrap_or(node)
}

fn text(v: Option<&Value>) -> String {
    v.and_then(Value::as_str)
        .unwrap_or_default()
        .replace('\n', " ")
}

fn walk(root: &Value, node: &Value, prefix: &str, when: &str, out: &mut Vec<KeyDoc>) {
    let node = resolve(root, node);
    let Some(props) = node.get("properties").and_then(Value::as_object) else {
        // A tagged enum: each variant's keys, under the tag's value.
        for variant in node
            .get("oneOf")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            let tag = variant
                .get("properties")
                .and_then(Value::as_object)
                .and_then(|p| p.iter().find_map(|(k, v)| Some((k, v.get("const")?))));
            let cond = tag.map_or(String::new(), |(k, v)| format!("{k} = {v}"));
            walk(root, variant, prefix, &cond, out);
        }
        return;
    };
    let required: Vec<&str> = node
        .get("required")
        .and_then(Value::as_array)
        .map(|r| r.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    for (name, prop) in props {
        let key = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}.{name}")
        };
        let body = resolve(root, prop);
        let description = {
            let own = text(prop.get("description"));
            if own.is_empty() {
                text(body.get("description"))
            } else {
                own
            }
        };
        if prop.get("const").is_some() {
            continue; // the tag itself: named in `when`
        }
        let item = body.get("items").map(|i| resolve(root, i));
        let table_items =
            item.filter(|i| i.get("properties").is_some() || i.get("oneOf").is_some());
        if body.get("properties").is_some() || body.get("oneOf").is_some() || table_items.is_some()
        {
            let (inner, path, ty) = match table_items {
                Some(i) => (i, format!("{key}[]"), "array of tables"),
                None => (body, key.clone(), "table"),
            };
            out.push(KeyDoc {
                key: path.clone(),
                when: when.to_string(),
                ty: ty.into(),
                unit: None,
                range: String::new(),
                default: String::new(),
                description,
                is_table: true,
            });
            if let Some(tag) = tag_key(root, inner, &path, prop.get("default")) {
                out.push(tag);
            }
            walk(root, inner, &path, when, out);
            continue;
        }
        let default = match prop.get("default").or_else(|| body.get("default")) {
            Some(d) => toml_text(d),
            None if required.contains(&name.as_str()) => "required".into(),
            None => "unset".into(),
        };
        out.push(KeyDoc {
            key,
            when: when.to_string(),
            ty: type_text(root, body),
            unit: prop
                .get("x-unit")
                .or_else(|| body.get("x-unit"))
                .and_then(Value::as_str)
                .map(str::to_string),
            range: range_text(root, body),
            default,
            description,
            is_table: false,
        });
    }
}

/// The tag of a tagged enum (`setpoints.kind`): which variant the table is, its values and
/// what each means.
fn tag_key(root: &Value, node: &Value, path: &str, default: Option<&Value>) -> Option<KeyDoc> {
    let variants = node.get("oneOf")?.as_array()?;
    let mut tag = None;
    let mut values = Vec::new();
    let mut meanings = Vec::new();
    for v in variants {
        let v = resolve(root, v);
        let (name, value) = v
            .get("properties")?
            .as_object()?
            .iter()
            .find_map(|(k, p)| Some((k.clone(), p.get("const")?.as_str()?.to_string())))?;
        tag = Some(name);
        meanings.push(format!("`{value}`: {}", text(v.get("description"))));
        values.push(format!("`{value}`"));
    }
    let tag = tag?;
    Some(KeyDoc {
        key: format!("{path}.{tag}"),
        when: String::new(),
        ty: "string".into(),
        unit: None,
        range: format!("one of {}", values.join(", ")),
        default: default
            .and_then(|d| d.get(&tag))
            .map_or_else(|| "required".into(), toml_text),
        description: format!(
            "Which kind of table this is; its keys follow. {}",
            meanings.join(" ")
        ),
        is_table: false,
    })
}

/// A JSON value as TOML would write it.
fn toml_text(v: &Value) -> String {
    match v {
        Value::Null => "unset".into(),
        Value::String(s) => format!("{s:?}"),
        Value::Array(a) => format!(
            "[{}]",
            a.iter().map(toml_text).collect::<Vec<_>>().join(", ")
        ),
        Value::Number(n) => match n.as_f64() {
            Some(f) if n.is_f64() && f.fract() == 0.0 && f.abs() < 1e15 => format!("{f:.1}"),
            _ => n.to_string(),
        },
        other => other.to_string(),
    }
}

fn types(node: &Value) -> Vec<&str> {
    match node.get("type") {
        Some(Value::String(t)) => vec![t.as_str()],
        Some(Value::Array(ts)) => ts.iter().filter_map(Value::as_str).collect(),
        _ => Vec::new(),
    }
}

fn type_text(root: &Value, node: &Value) -> String {
    if node.get("x-per-axis").is_some() {
        return "number or [x, y]".into();
    }
    if node.get("enum").is_some() {
        return "string".into();
    }
    let ts: Vec<&str> = types(node).into_iter().filter(|t| *t != "null").collect();
    match ts.as_slice() {
        ["number"] => "number".into(),
        ["integer"] => "integer".into(),
        ["string"] => "string".into(),
        ["boolean"] => "bool".into(),
        ["array"] => {
            let item = node.get("items").map(|i| resolve(root, i));
            let inner = item.map_or("value".into(), |i| type_text(root, i));
            match node.get("maxItems").and_then(Value::as_u64) {
                Some(n) if node.get("minItems").and_then(Value::as_u64) == Some(n) => {
                    format!("[{inner}; {n}]")
                }
                _ => format!("array of {inner}"),
            }
        }
        [] => "any".into(),
        more => more.join(" or "),
    }
}

fn number(v: &Value) -> String {
    match v.as_f64() {
        Some(f) if (f - std::f64::consts::FRAC_PI_2).abs() < 1e-12 => "π/2".into(),
        Some(f) if (f + std::f64::consts::FRAC_PI_2).abs() < 1e-12 => "−π/2".into(),
        _ => v.to_string(),
    }
}

/// The range of a value (of each element, for an array) as text.
fn range_text(root: &Value, node: &Value) -> String {
    if let Some(values) = node.get("enum").and_then(Value::as_array) {
        let names: Vec<String> = values
            .iter()
            .map(|v| format!("`{}`", text(Some(v))))
            .collect();
        return format!("one of {}", names.join(", "));
    }
    if types(node).contains(&"array") && node.get("x-per-axis").is_none() {
        let item = node.get("items").map(|i| resolve(root, i));
        let inner = item.map_or(String::new(), |i| range_text(root, i));
        let length = match (node.get("minItems"), node.get("maxItems")) {
            (Some(lo), None) => format!("at least {lo} values"),
            _ => String::new(),
        };
        return [length, inner]
            .into_iter()
            .filter(|s| !s.is_empty())
            .collect::<Vec<_>>()
            .join(", each ");
    }
    let is_number = types(node)
        .iter()
        .any(|t| *t == "number" || *t == "integer")
        || node.get("x-per-axis").is_some();
    if !is_number {
        return String::new();
    }
    let lo = node
        .get("exclusiveMinimum")
        .map(|v| ("(", number(v)))
        .or_else(|| node.get("minimum").map(|v| ("[", number(v))));
    let hi = node
        .get("exclusiveMaximum")
        .map(|v| (")", number(v)))
        .or_else(|| node.get("maximum").map(|v| ("]", number(v))));
    match (lo, hi) {
        (Some((a, lo)), Some((b, hi))) => format!("{a}{lo}, {hi}{b}"),
        (Some(("(", lo)), None) => format!("> {lo}"),
        (Some((_, lo)), None) => format!("≥ {lo}"),
        (None, Some((")", hi))) => format!("< {hi}"),
        (None, Some((_, hi))) => format!("≤ {hi}"),
        (None, None) => "any finite".into(),
    }
}
