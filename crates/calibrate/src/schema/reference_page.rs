//! The reference page of every file key (`scenes/README.md`), written from the schemas: one
//! table per TOML table, each key with its type, unit, default, range and meaning.

use super::{FileKind, schema};
use ballplate_lab::schema::{KeyDoc, keys};

/// How a user writes a file, before the tables.
const INTRODUCTION: &str = r#"# Scene files: every key

This page is written by `ballplate scene --reference > scenes/README.md` from the code that
reads the files — each key's doc comment, unit and range — and a test fails when the two
differ. The same source gives the JSON Schemas in `scenes/schema/` and
`ballplate scene --defaults`.

## Writing a scene

A scene needs one key; every other key has a default, the paper's lab:

```toml
#:schema ../schema/scene.schema.json
[controller]
preset = "mpc3"
```

- `ballplate scene --defaults` prints the whole default scene, every key commented with its
  unit, range and where its value comes from; copy what you change.
- `ballplate scene my.toml` prints your scene as it will run (defaults filled in, `--set` and
  `--plant` applied): the text every recording of it carries.
- `ballplate check my.toml` validates it without running; `ballplate run my.toml` runs it.
- The first line `#:schema PATH` names the file's schema (relative to the file) for editors
  that read JSON Schema for TOML (taplo, Even Better TOML): they then complete and check keys
  as you type. Sweeps use `sweep.schema.json`, calibrations `calibration.schema.json`, plant
  fragments (`--plant`, what `calibrate` writes) `plant.schema.json`, plausible-rig sets
  (`compare --rigs`, what `ballplate rigs` writes) `rigs.schema.json`.

Units: the key's name says the unit (`_mm`, `_deg`, `_us`, `_s`); the unit column says it
always. `1` means dimensionless. Ranges: `[a, b]` includes its ends, `(a, b)` excludes them,
"any finite" is any number but NaN and ±inf; an array's range holds for each element. A few
keys are also bound to another key (for example `plant.servo.travel_min_rad` <
`travel_max_rad`); their meaning says so, and `check` enforces it. "unset" means the key has
no value of its own unless written (the meaning says what applies then).
"#;

/// The whole page.
pub fn reference_page() -> String {
    let mut out = String::from(INTRODUCTION);
    for kind in FileKind::ALL {
        let s = schema(kind);
        let title = s.get("title").and_then(|t| t.as_str()).unwrap_or_default();
        out.push_str(&format!(
            "\n## {} files (`scenes/schema/{}`)\n\n",
            capitalise(title.trim_start_matches("ballplate ")),
            kind.schema_file()
        ));
        if let Some(d) = s.get("description").and_then(|d| d.as_str()) {
            out.push_str(&format!("{}\n", d.replace('\n', " ")));
        }
        if kind == FileKind::Plant {
            out.push_str("\nThe keys of a scene's `[plant.*]` tables (above), and nothing else.\n");
            continue;
        }
        tables(&keys(&s), &mut out);
    }
    out
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

/// One Markdown table per TOML table, top-level keys first.
fn tables(docs: &[KeyDoc], out: &mut String) {
    let mut groups: Vec<(String, String, Vec<&KeyDoc>)> =
        vec![("top level".into(), String::new(), Vec::new())];
    for d in docs {
        if d.is_table {
            let heading = if d.ty == "array of tables" {
                format!("`[[{}]]`", d.key.trim_end_matches("[]"))
            } else {
                format!("`[{}]`", d.key)
            };
            groups.push((heading, d.description.clone(), Vec::new()));
        } else if let Some(g) = groups.iter_mut().rev().find(|g| {
            let parent = d.key.rsplit_once('.').map_or("", |(p, _)| p);
            let table = g.0.trim_matches(['`', '[', ']']);
            let table = if table == "top level" { "" } else { table };
            parent == table || parent == format!("{table}[]")
        }) {
            g.2.push(d);
        }
    }
    for (heading, description, keys) in groups {
        if keys.is_empty() {
            continue;
        }
        out.push_str(&format!("\n### {heading}\n\n"));
        if !description.is_empty() {
            out.push_str(&format!("{description}\n\n"));
        }
        out.push_str("| key | type | unit | default | range | meaning |\n");
        out.push_str("|---|---|---|---|---|---|\n");
        for d in keys {
            let name = d.key.rsplit('.').next().unwrap_or(&d.key);
            let name = if d.when.is_empty() {
                format!("`{name}`")
            } else {
                format!("`{name}` (with `{}`)", d.when)
            };
            out.push_str(&format!(
                "| {name} | {} | {} | {} | {} | {} |\n",
                d.ty,
                d.unit.as_deref().unwrap_or(""),
                code(&d.default),
                d.range,
                d.description.replace('|', "\\|")
            ));
        }
    }
}

fn code(v: &str) -> String {
    match v {
        "" | "unset" | "required" => v.into(),
        _ => format!("`{v}`"),
    }
}
