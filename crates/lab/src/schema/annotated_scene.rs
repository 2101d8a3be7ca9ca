//! A scene as TOML with every key commented: its unit, its valid range and its description
//! (where the default comes from), in the order of the scene file. What `ballplate scene
//! --defaults` prints; the values are exactly [`Scene::to_toml`]'s, so the text reads back as
//! the same scene.

use super::{KeyDoc, keys, scene_schema};
use crate::{Scene, SceneError};
use std::collections::BTreeSet;

/// Width the comments wrap at.
const WIDTH: usize = 96;

/// `scene` as commented TOML, headed by `title` (comment lines).
pub fn annotated_scene(scene: &Scene, title: &str) -> Result<String, SceneError> {
    let body = scene.to_toml()?;
    let docs = keys(&scene_schema());
    let find = |key: &str| docs.iter().find(|d| d.key == key);
    let mut out = String::new();
    comment(title, &mut out);
    let mut table = String::new();
    let mut seen: BTreeSet<String> = BTreeSet::new();
    for line in body.lines() {
        let trimmed = line.trim();
        if let Some(name) = header(trimmed) {
            unset_keys(&docs, &table, &seen, &mut out);
            // A table met first through a sub-table (`[plant.ball]` opens `plant`).
            let mut parents: Vec<&str> = name.match_indices('.').map(|(i, _)| &name[..i]).collect();
            parents.retain(|p| !seen.contains(*p));
            for p in parents {
                seen.insert(p.to_string());
                if let Some(d) = find(p) {
                    out.push('\n');
                    comment(&d.description, &mut out);
                }
            }
            table = name;
            if seen.insert(table.clone())
                && let Some(d) = find(&table)
            {
                out.push('\n');
                comment(&d.description, &mut out);
            }
            out.push_str(line);
            out.push('\n');
            continue;
        }
        if let Some((key, _)) = trimmed.split_once(" = ") {
            let full = if table.is_empty() {
                key.to_string()
            } else {
                format!("{table}.{key}")
            };
            if seen.insert(full.clone())
                && let Some(d) = find(&full).or_else(|| find(&format!("{full}[]")))
            {
                describe(d, &mut out);
            }
        }
        if !trimmed.is_empty() {
            out.push_str(line);
            out.push('\n');
        }
    }
    unset_keys(&docs, &table, &seen, &mut out);
    // Tables with no value set at all (every key unset): their keys, commented out.
    for d in docs.iter().filter(|d| d.is_table && d.when.is_empty()) {
        if !seen.contains(&d.key) && !d.key.contains("[]") {
            out.push('\n');
            comment(&d.description, &mut out);
            out.push_str(&format!("# [{}]\n", d.key));
            unset_keys(&docs, &d.key, &seen, &mut out);
        }
    }
    Ok(out)
}

/// `[a.b]` → `a.b`, `[[a.b]]` → `a.b[]`.
fn header(line: &str) -> Option<String> {
    if let Some(inner) = line.strip_prefix("[[").and_then(|l| l.strip_suffix("]]")) {
        return Some(format!("{}[]", inner.trim()));
    }
    let inner = line.strip_prefix('[')?.strip_suffix(']')?;
    Some(inner.trim().to_string())
}

/// The keys of `table` that the text does not set (options left unset), commented out.
fn unset_keys(docs: &[KeyDoc], table: &str, seen: &BTreeSet<String>, out: &mut String) {
    for d in docs {
        let parent = d.key.rsplit_once('.').map_or("", |(p, _)| p);
        if parent == table && !d.is_table && d.when.is_empty() && !seen.contains(&d.key) {
            describe(d, out);
            let name = d.key.rsplit('.').next().unwrap_or(&d.key);
            out.push_str(&format!("# {name} = …  ({}, unset by default)\n", d.ty));
        }
    }
}

/// The comment above a key: unit and range, then the description.
fn describe(d: &KeyDoc, out: &mut String) {
    let mut facts = Vec::new();
    if let Some(u) = &d.unit {
        facts.push(format!("unit: {u}"));
    }
    if !d.range.is_empty() {
        facts.push(format!("range: {}", d.range));
    }
    if !facts.is_empty() {
        out.push_str(&format!("# [{}]\n", facts.join("; ")));
    }
    comment(&d.description, out);
}

/// `text` as `# ` lines wrapped at [`WIDTH`].
fn comment(text: &str, out: &mut String) {
    let mut line = String::from("#");
    for word in text.split_whitespace() {
        if line.chars().count() + 1 + word.chars().count() > WIDTH && line.len() > 1 {
            out.push_str(&line);
            out.push('\n');
            line = String::from("#");
        }
        line.push(' ');
        line.push_str(word);
    }
    if line.len() > 1 {
        out.push_str(&line);
        out.push('\n');
    }
}
