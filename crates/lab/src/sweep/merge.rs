//! Joining the shard tables of one sweep (`sweep_I_of_N.csv` with their manifests) found in
//! some folders into `sweep.csv`, byte for byte the table an unsharded run writes. Refused: shards of different sweeps (their hashes differ), of different shard
//! counts, a shard given twice or missing, a table that no longer matches its manifest.

use super::manifest::{Manifest, sha256_hex, write_table};
use crate::error::LabError;
use std::path::{Path, PathBuf};

/// One shard as found: its manifest, the manifest's path and the table's text.
struct Shard {
    manifest: Manifest,
    path: PathBuf,
    csv: String,
}

/// What a merge wrote.
#[derive(Clone, Debug)]
pub struct Merged {
    /// Shards joined.
    pub shards: usize,
    /// Rows (runs) in the table.
    pub points: usize,
    /// The table written (`OUT/sweep.csv`, its manifest beside it).
    pub file: PathBuf,
}

/// Joins the shards found in `dirs` into `out/sweep.csv` (and its manifest).
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Merged, LabError> {
    let mut shards = Vec::new();
    for dir in dirs {
        let found = find_shards(dir)?;
        if found.is_empty() {
            return Err(LabError::input(format!(
                "{}: no shard (sweep_I_of_N.manifest.json) in this folder",
                dir.display()
            )));
        }
        shards.extend(found);
    }
    let first = &shards[0];
    let count = first.manifest.shard_count;
    let mut by_index: Vec<Option<&Shard>> = vec![None; count];
    for s in &shards {
        let m = &s.manifest;
        if m.sweep != first.manifest.sweep || m.points != first.manifest.points {
            return Err(LabError::input(format!(
                "{}: a shard of another sweep than {} (the hashes of the expanded sweeps differ)",
                s.path.display(),
                first.path.display()
            )));
        }
        if m.shard_count != count || m.shard_index >= count {
            return Err(LabError::input(format!(
                "{}: shard {}/{}, but {} is one of {count} shards",
                s.path.display(),
                m.shard_index,
                m.shard_count,
                first.path.display()
            )));
        }
        if let Some(other) = by_index[m.shard_index] {
            return Err(LabError::input(format!(
                "{}: shard {}/{count} given twice (also {})",
                s.path.display(),
                m.shard_index,
                other.path.display()
            )));
        }
        by_index[m.shard_index] = Some(s);
    }
    let missing: Vec<String> = (0..count)
        .filter(|&i| by_index[i].is_none())
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(LabError::input(format!(
            "{}: shard(s) {} of this sweep missing",
            first.path.display(),
            missing.join(", ")
        )));
    }

    let points = first.manifest.points;
    let mut rows: Vec<Option<&str>> = vec![None; points];
    let header = first.csv.lines().next().unwrap_or_default();
    for s in by_index.iter().flatten() {
        let mut lines = s.csv.lines();
        if lines.next() != Some(header) {
            return Err(LabError::input(format!(
                "{}: its table's columns differ from {}'s",
                s.path.display(),
                first.path.display()
            )));
        }
        for line in lines {
            let index = line
                .split(',')
                .next()
                .and_then(|i| i.parse::<usize>().ok())
                .filter(|&i| i < points && i % count == s.manifest.shard_index);
            match index {
                Some(i) if rows[i].is_none() => rows[i] = Some(line),
                _ => {
                    return Err(LabError::input(format!(
                        "{}: row {line:?} is not one of this shard's points",
                        s.path.display()
                    )));
                }
            }
        }
    }
    let mut csv = format!("{header}\n");
    for (i, row) in rows.iter().enumerate() {
        let row = row.ok_or_else(|| {
            LabError::input(format!(
                "{}: point {i} has no row in its shard's table",
                first.path.display()
            ))
        })?;
        csv.push_str(row);
        csv.push('\n');
    }
    crate::files::ready_dir(out)?;
    let file = write_table(out, &first.manifest.sweep, (0, 1), points, points, &csv)?;
    Ok(Merged {
        shards: count,
        points,
        file,
    })
}

/// The shards in `dir`: every `sweep_I_of_N.manifest.json` with its table, checked against
/// the manifest's hash. (`sweep.manifest.json`, a whole table, is not a shard.)
fn find_shards(dir: &Path) -> Result<Vec<Shard>, LabError> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| LabError::input(format!("{}: cannot read the folder: {e}", dir.display())))?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("sweep_") && n.ends_with(".manifest.json"))
        })
        .collect();
    paths.sort();
    let mut shards = Vec::new();
    for path in paths {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            LabError::input(format!("{}: cannot read the manifest: {e}", path.display()))
        })?;
        let manifest: Manifest = serde_json::from_str(&text).map_err(|e| {
            LabError::input(format!("{}: not a sweep manifest: {e}", path.display()))
        })?;
        let table = dir.join(&manifest.csv);
        let bytes = std::fs::read(&table).map_err(|e| {
            LabError::input(format!("{}: cannot read the table: {e}", table.display()))
        })?;
        if sha256_hex(&bytes) != manifest.csv_sha256 {
            return Err(LabError::input(format!(
                "{}: the table no longer matches its manifest {} (changed or cut)",
                table.display(),
                path.display()
            )));
        }
        let csv = String::from_utf8(bytes).map_err(|_| {
            LabError::input(format!("{}: the table is not UTF-8 text", table.display()))
        })?;
        shards.push(Shard {
            manifest,
            path,
            csv,
        });
    }
    Ok(shards)
}
