//! What identifies a sweep's output: the hash of the expanded sweep (every point of the whole
//! grid, scene and seed, whichever shard runs) and a manifest beside each table naming that
//! hash, the shard and the table's own hash. `sweep-merge` joins shards only when their
//! manifests agree; a journal resumes only the sweep whose hash it carries.

use super::SweepPoint;
use crate::error::LabError;
use crate::files::write_file as write_atomically;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::Path;

/// Beside every `sweep*.csv`, as `sweep*.manifest.json`.
#[derive(Clone, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// [`sweep_hash`] of the whole grid.
    pub sweep: String,
    /// This table holds the points whose index is `shard_index` modulo `shard_count`.
    pub shard_index: usize,
    /// Shards the grid was split into (1: not sharded).
    pub shard_count: usize,
    /// Points in the whole grid.
    pub points: usize,
    /// Rows in this table.
    pub rows: usize,
    /// The table's file name, in the same folder.
    pub csv: String,
    /// SHA-256 of the table's bytes: a table changed or cut after the fact is refused.
    pub csv_sha256: String,
}

/// SHA-256 of `bytes`, in hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The hash of the expanded sweep: the table's columns and, for every point of the whole grid,
/// its index, grid values, seed and full scene (so a change of the base scene, a `--plant`
/// file or a `--set` changes it as surely as a change of the sweep file).
pub fn sweep_hash(all: &[SweepPoint], header: &str) -> Result<String, LabError> {
    let mut h = Sha256::new();
    h.update(format!("ballplate sweep 1\n{header}\n").as_bytes());
    for p in all {
        let scene = serde_json::to_string(&p.scene)
            .map_err(|e| LabError::other(format!("cannot write point {}: {e}", p.index)))?;
        h.update(format!("{} {} {:?}\n{scene}\n", p.index, p.seed, p.values).as_bytes());
    }
    Ok(hex(&h.finalize()))
}

/// File stem of a shard's outputs: `sweep` for the whole grid, `sweep_I_of_N` for a shard.
pub fn stem(shard: (usize, usize)) -> String {
    if shard.1 == 1 {
        "sweep".to_string()
    } else {
        format!("sweep_{}_of_{}", shard.0, shard.1)
    }
}

/// Writes `DIR/<stem>.csv` and then its manifest, each atomically: a manifest exists only
/// beside a complete table.
pub fn write_table(
    dir: &Path,
    sweep: &str,
    shard: (usize, usize),
    points: usize,
    rows: usize,
    csv: &str,
) -> Result<std::path::PathBuf, LabError> {
    let stem = stem(shard);
    let file = dir.join(format!("{stem}.csv"));
    write_atomically(&file, csv.as_bytes())?;
    let manifest = Manifest {
        sweep: sweep.to_string(),
        shard_index: shard.0,
        shard_count: shard.1,
        points,
        rows,
        csv: format!("{stem}.csv"),
        csv_sha256: sha256_hex(csv.as_bytes()),
    };
    let text =
        serde_json::to_string_pretty(&manifest).map_err(|e| LabError::other(e.to_string()))?;
    write_atomically(
        &dir.join(format!("{stem}.manifest.json")),
        format!("{text}\n").as_bytes(),
    )?;
    Ok(file)
}
