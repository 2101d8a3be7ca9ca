//! The library's output checks and atomic writes (`ballplate_lab::files`), as failures with
//! exit codes.

use crate::Failure;
use std::path::Path;

/// Writes `bytes` to `<path>.partial`, syncs it, then renames it to `path`.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    ballplate_lab::files::write_file(path, bytes).map_err(Failure::from)
}

/// Creates the output folder if need be and proves it takes a file (not read-only, not full),
/// so a bad `--out` is refused before any physics runs.
pub fn ready_dir(dir: &Path) -> Result<(), Failure> {
    ballplate_lab::files::ready_dir(dir).map_err(Failure::from)
}

/// Proves an output file can be written before any work.
pub fn ready_file(path: &Path) -> Result<(), Failure> {
    ballplate_lab::files::ready_file(path).map_err(Failure::from)
}
