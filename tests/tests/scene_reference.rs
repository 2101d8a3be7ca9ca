//! The scene reference (`scenes/README.md`), the JSON Schemas (`scenes/schema/`) and
//! `ballplate scene --defaults` come from the code that reads the files. These tests keep the
//! committed copies in step with it, hold the schemas' ranges against the validation, and
//! check every committed file against its schema.

use ballplate_calibrate::schema::{FileKind, reference_page, schema, schema_text};
use ballplate_lab::overrides::{Override, load_plant_file, parse, parse_scene};
use ballplate_lab::schema::{KeyDoc, annotated_scene, keys};
use ballplate_tests::repo_path;
use serde_json::Value;
use std::path::{Path, PathBuf};

const MINIMAL: &str = "[controller]\npreset = \"mpc3\"\n";

fn regenerate_hint(what: &str) -> String {
    format!(
        "{what} differs from the code; regenerate it with `cargo run --release -p ballplate -- scene --reference > scenes/README.md` and, per KIND, `scene --schema KIND > scenes/schema/KIND.schema.json`"
    )
}

#[test]
fn the_committed_reference_page_is_the_generated_one() {
    let committed = std::fs::read_to_string(repo_path("scenes/README.md")).unwrap_or_default();
    assert!(
        committed == reference_page(),
        "{}",
        regenerate_hint("scenes/README.md")
    );
}

#[test]
fn the_committed_schemas_are_the_generated_ones() {
    for kind in FileKind::ALL {
        let path = format!("scenes/schema/{}", kind.schema_file());
        let committed = std::fs::read_to_string(repo_path(&path)).unwrap_or_default();
        assert!(committed == schema_text(kind), "{}", regenerate_hint(&path));
    }
}

fn is_numeric(d: &KeyDoc) -> bool {
    d.ty.contains("number") || d.ty.contains("integer")
}

#[test]
fn every_numeric_key_states_a_unit_and_a_range() {
    for kind in FileKind::ALL {
        for d in keys(&schema(kind)).iter().filter(|d| is_numeric(d)) {
            assert!(d.unit.is_some(), "{}: {} has no unit", kind.name(), d.key);
            assert!(
                !d.range.is_empty(),
                "{}: {} has no range",
                kind.name(),
                d.key
            );
            assert!(
                !d.description.is_empty(),
                "{}: {} has no description",
                kind.name(),
                d.key
            );
        }
    }
}

/// A bound and whether it is included.
type Bound = Option<(f64, bool)>;

/// A scene key's numeric bounds from its schema node, lower and upper.
fn bounds(node: &Value) -> (Bound, Bound) {
    let get = |k: &str| node.get(k).and_then(Value::as_f64);
    let lo = get("exclusiveMinimum")
        .map(|v| (v, false))
        .or(get("minimum").map(|v| (v, true)));
    let hi = get("exclusiveMaximum")
        .map(|v| (v, false))
        .or(get("maximum").map(|v| (v, true)));
    (lo, hi)
}

/// The schema node of a dotted scene key, following `$ref`s.
fn node<'a>(root: &'a Value, key: &str) -> Option<&'a Value> {
    let resolve = |v: &'a Value| -> &'a Value {
        let r = v
            .get("$ref")
            .or_else(|| v.get("allOf")?.get(0)?.get("$ref"))
            .and_then(Value::as_str)
            .and_then(|r| r.strip_prefix("#/definitions/"));
        r.and_then(|name| root.get("definitions")?.get(name))
            .unwrap_or(v)
    };
    key.split('.')
        .try_fold(root, |v, part| resolve(v).get("properties")?.get(part))
        .map(resolve)
}

/// A number just past a bound.
fn outside(bound: f64, inclusive: bool, below: bool) -> f64 {
    let step = if inclusive {
        1e-6 * bound.abs().max(1.0)
    } else {
        0.0
    };
    if below { bound - step } else { bound + step }
}

fn scene_with(o: &[Override]) -> Result<ballplate_lab::Scene, String> {
    parse_scene(MINIMAL, Path::new("bounds.toml"), o).map_err(|e| e.0)
}

#[test]
fn the_schemas_ranges_are_the_ones_check_enforces() {
    let root = schema(FileKind::Scene);
    let mut tested = 0;
    for d in keys(&root)
        .iter()
        .filter(|d| is_numeric(d) && d.when.is_empty() && !d.key.contains("[]"))
    {
        let Some(n) = node(&root, &d.key) else {
            panic!("{} has no schema node", d.key)
        };
        let element = n
            .get("items")
            .filter(|_| d.ty.starts_with('['))
            .unwrap_or(n);
        let (lo, hi) = bounds(element);
        // One component for an array key, the key itself otherwise.
        let key = if d.ty.starts_with('[') {
            format!("{}[0]", d.key)
        } else {
            d.key.clone()
        };
        let is_integer = d.ty.contains("integer");
        let value = |v: f64| {
            let text = if is_integer {
                format!("{}", v.round() as i64)
            } else {
                format!("{v:e}")
            };
            parse(&format!("{key}={text}")).unwrap()
        };
        for (bound, below) in [(lo, true), (hi, false)] {
            let Some((b, inclusive)) = bound else {
                continue;
            };
            let past = if is_integer {
                if below { b - 1.0 } else { b + 1.0 }
            } else {
                outside(b, inclusive, below)
            };
            let refused = scene_with(&[value(past)]);
            assert!(
                refused.is_err(),
                "{key} = {past} is outside the schema's range {} but check accepts it",
                d.range
            );
            let msg = refused.unwrap_err();
            let name = d.key.rsplit('.').next().unwrap();
            assert!(
                msg.contains(name) && !msg.contains('\n'),
                "{key} = {past}: the error must name the key on one line: {msg}"
            );
            tested += 1;
        }
    }
    assert!(tested > 40, "only {tested} bounds were tested");
}

/// The schema a committed file names on its first line (`#:schema PATH`).
fn named_schema(path: &Path, text: &str) -> FileKind {
    let first = text.lines().next().unwrap_or_default();
    let rel = first.strip_prefix("#:schema ").unwrap_or_else(|| {
        panic!(
            "{}: the first line must name the file's schema (#:schema ../schema/scene.schema.json)",
            path.display()
        )
    });
    let target = path.parent().unwrap().join(rel.trim());
    let target = std::fs::canonicalize(&target)
        .unwrap_or_else(|e| panic!("{}: {}: {e}", path.display(), target.display()));
    assert_eq!(
        target.parent(),
        std::fs::canonicalize(repo_path("scenes/schema"))
            .ok()
            .as_deref(),
        "{}",
        path.display()
    );
    let name = target.file_name().unwrap().to_string_lossy();
    FileKind::from_name(name.trim_end_matches(".schema.json"))
        .unwrap_or_else(|| panic!("{}: unknown schema {name}", path.display()))
}

fn toml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            toml_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "toml") {
            out.push(p);
        }
    }
}

fn as_json(text: &str, path: &Path) -> Value {
    let table: toml::Table =
        toml::from_str(text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::to_value(table).unwrap()
}

/// The loader of each kind accepts the file (what `check`, `sweep`, `calibrate`, `--plant` do).
fn loads(kind: FileKind, path: &Path) -> Result<(), String> {
    match kind {
        FileKind::Scene => ballplate_lab::Scene::load(path).map(|_| ()),
        FileKind::Sweep => ballplate_lab::sweep::load(path, (0, 1), &[]).map(|_| ()),
        FileKind::Calibration => ballplate_calibrate::Calibration::load(path, &[]).map(|_| ()),
        FileKind::Plant => load_plant_file(path).map(|_| ()),
        FileKind::Rigs => {
            return ballplate_lab::compare::RigSet::load(path)
                .and_then(|s| s.rigs(path))
                .map(|_| ())
                .map_err(|e| e.message);
        }
    }
    .map_err(|e| e.0)
}

#[test]
fn every_committed_file_names_its_schema_and_matches_it() {
    let validators: Vec<_> = FileKind::ALL
        .iter()
        .map(|k| {
            (
                *k,
                jsonschema::validator_for(&schema(*k)).expect("a valid JSON Schema"),
            )
        })
        .collect();
    let mut files = Vec::new();
    toml_files(&repo_path("scenes"), &mut files);
    assert!(files.len() > 30, "found only {} files", files.len());
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let kind = named_schema(&path, &text);
        let validator = &validators.iter().find(|(k, _)| *k == kind).unwrap().1;
        let errors: Vec<String> = validator
            .iter_errors(&as_json(&text, &path))
            .map(|e| e.to_string())
            .collect();
        assert!(
            errors.is_empty(),
            "{} against {}: {errors:?}",
            path.display(),
            kind.name()
        );
        loads(kind, &path).unwrap_or_else(|e| {
            panic!(
                "{} matches its schema but does not load: {e}",
                path.display()
            )
        });
    }
}

#[test]
fn a_typo_fails_the_schema_as_it_fails_check() {
    let validator = jsonschema::validator_for(&schema(FileKind::Scene)).unwrap();
    let path = repo_path("scenes/paper/fig05_mpc3.toml");
    let good = std::fs::read_to_string(&path).unwrap();
    assert!(validator.is_valid(&as_json(&good, &path)));
    for (table, typo) in [
        ("", "duraton_s = 10.0"),
        ("[controller]", "lamda = [1.0, 1.0]"),
        ("[plant.ball]", "mas_kg = 0.1"),
        ("[filters]", "averaging_ = \"mean\""),
    ] {
        let text = if table.is_empty() {
            format!("{typo}\n{good}")
        } else if good.contains(table) {
            good.replacen(table, &format!("{table}\n{typo}"), 1)
        } else {
            format!("{good}\n{table}\n{typo}\n")
        };
        assert!(
            !validator.is_valid(&as_json(&text, &path)),
            "the schema accepts {typo} in {table}"
        );
        let e = ballplate_lab::Scene::parse(&text, &path).unwrap_err().0;
        let name = typo.split(' ').next().unwrap();
        assert!(e.contains(name), "check must name {name}: {e}");
    }
    // A value out of range fails both too.
    let text = good.replacen(
        "[controller]",
        "[constraints]\nu_max_deg = 90.0\n\n[controller]",
        1,
    );
    assert!(!validator.is_valid(&as_json(&text, &path)));
    assert!(ballplate_lab::Scene::parse(&text, &path).is_err());
}

#[test]
fn the_commented_defaults_read_back_as_the_default_scene() {
    let scene = parse_scene(MINIMAL, Path::new("defaults.toml"), &[]).unwrap();
    let text = annotated_scene(&scene, "title").unwrap();
    let back = parse_scene(&text, Path::new("defaults.toml"), &[]).unwrap();
    assert_eq!(back, scene);
    // Every key is explained, set or (for an unset option) commented out.
    for d in keys(&schema(FileKind::Scene))
        .iter()
        .filter(|d| !d.is_table && d.when.is_empty() && !d.key.contains("[]"))
    {
        let name = d.key.rsplit('.').next().unwrap();
        assert!(
            text.lines()
                .any(|l| l.starts_with(&format!("{name} = "))
                    || l.starts_with(&format!("# {name} = "))),
            "{} is missing from the commented defaults",
            d.key
        );
        if let Some(u) = &d.unit {
            assert!(
                text.contains(&format!("unit: {u}")),
                "{}: unit {u} not stated",
                d.key
            );
        }
    }
}
