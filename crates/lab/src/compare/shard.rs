//! Finding and checking the shards of one comparison (`compare_I_of_N.journal.jsonl`, kept by
//! `compare_shard`) in some folders, for `compare_merged`. Each is read as a journal is, so a
//! shard of another comparison or another build is refused, never mixed in.

use crate::error::LabError;
use crate::sweep::journal::{Entry, Journal};
use std::collections::BTreeSet;
use std::path::PathBuf;

/// `compare_I_of_N.journal.jsonl` → (I, N).
fn shard_of(name: &str) -> Option<(usize, usize)> {
    let rest = name
        .strip_prefix("compare_")?
        .strip_suffix(".journal.jsonl")?;
    let (i, n) = rest.split_once("_of_")?;
    Some((i.parse().ok()?, n.parse().ok()?))
}

/// Every run of the comparison `hash` (of `total` runs) from the shards found in `dirs`, in
/// index order, each with the file it came from. Errors name the folder or file: no shard,
/// shards of different counts, one given twice or missing, one missing runs.
pub fn read_shards(
    dirs: &[PathBuf],
    hash: &str,
    build: &str,
    total: usize,
) -> Result<Vec<(PathBuf, usize, Entry)>, LabError> {
    let mut found: Vec<((usize, usize), PathBuf)> = Vec::new();
    for dir in dirs {
        let entries = std::fs::read_dir(dir).map_err(|e| {
            LabError::input(format!("{}: cannot read the folder: {e}", dir.display()))
        })?;
        let mut here: Vec<((usize, usize), PathBuf)> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter_map(|p| Some((shard_of(p.file_name()?.to_str()?)?, p)))
            .collect();
        if here.is_empty() {
            return Err(LabError::input(format!(
                "{}: no shard of a comparison (compare_I_of_N.journal.jsonl) in it",
                dir.display()
            )));
        }
        found.append(&mut here);
    }
    found.sort();
    let count = found[0].0.1;
    let mut seen = BTreeSet::new();
    for ((i, n), path) in &found {
        if *n != count || *i >= *n {
            return Err(LabError::input(format!(
                "{}: shard {i}/{n} of a comparison in {count} shards",
                path.display()
            )));
        }
        if !seen.insert(*i) {
            return Err(LabError::input(format!(
                "{}: shard {i}/{n} is given twice",
                path.display()
            )));
        }
    }
    if let Some(i) = (0..count).find(|i| !seen.contains(i)) {
        return Err(LabError::input(format!(
            "shard {i}/{count} is missing from {}",
            folders(dirs)
        )));
    }
    let mut out = Vec::with_capacity(total);
    for ((i, n), path) in found {
        let wanted: BTreeSet<usize> = (0..total).filter(|k| k % n == i).collect();
        let (_, done, _) = Journal::open(&path, hash, build, &wanted)?;
        if done.len() < wanted.len() {
            return Err(LabError::input(format!(
                "{}: shard {i}/{n} has {} of its {} runs: run it again to finish it",
                path.display(),
                done.len(),
                wanted.len()
            )));
        }
        out.extend(done.into_iter().map(|(k, e)| (path.clone(), k, e)));
    }
    out.sort_by_key(|(_, k, _)| *k);
    Ok(out)
}

fn folders(dirs: &[PathBuf]) -> String {
    dirs.iter()
        .map(|d| d.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::shard_of;

    #[test]
    fn shard_names() {
        assert_eq!(shard_of("compare_3_of_10.journal.jsonl"), Some((3, 10)));
        assert_eq!(shard_of("compare.journal.jsonl"), None);
        assert_eq!(shard_of("compare_x_of_10.journal.jsonl"), None);
        assert_eq!(shard_of("sweep_0_of_2.journal.jsonl"), None);
    }
}
