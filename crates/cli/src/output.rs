//! Writing result files so that a half-written file is never presented as good, and refusing
//! an output place that cannot take them before any work is done.

use crate::Failure;
use ballplate_record::{folder_of, probe_folder};
use std::path::Path;

/// Writes `bytes` to `<path>.partial`, syncs it, then renames it to `path`.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    ballplate_record::write_atomically(path, bytes)
        .map_err(|e| Failure::input(format!("{}: cannot write the file: {e}", path.display())))
}

/// Creates the output folder if need be and proves it takes a file (not read-only, not full),
/// so a bad `--out` is refused before any physics runs.
pub fn ready_dir(dir: &Path) -> Result<(), Failure> {
    std::fs::create_dir_all(dir).map_err(|e| {
        Failure::input(format!(
            "{}: cannot create the output folder: {e}",
            dir.display()
        ))
    })?;
    probe_folder(dir).map_err(|e| {
        Failure::input(format!(
            "{}: cannot write into the output folder: {e}",
            dir.display()
        ))
    })
}

/// Proves an output file can be written: not a folder, in an existing folder that takes a
/// file (the file itself is written later, atomically).
pub fn ready_file(path: &Path) -> Result<(), Failure> {
    if path.is_dir() {
        return Err(Failure::input(format!(
            "{}: is a folder, not a file",
            path.display()
        )));
    }
    let dir = folder_of(path);
    probe_folder(dir).map_err(|e| {
        Failure::input(format!(
            "{}: cannot write into {}: {e}",
            path.display(),
            dir.display()
        ))
    })
}
