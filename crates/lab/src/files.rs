//! Files appear complete or not at all: the bytes go to `<path>.partial`, are synced, and only
//! then renamed over `path`. A crash or an error mid-way leaves no file that looks good. And an
//! output place that cannot take a file is refused before any work ([`ready_dir`],
//! [`ready_file`]), so every verb that writes fails early, in one line.

use std::ffi::OsString;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::error::LabError;

/// `<path>.partial`, beside the destination so the final rename never crosses file systems.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = OsString::from(path.as_os_str());
    name.push(".partial");
    PathBuf::from(name)
}

/// Writes `bytes` to `path` through `<path>.partial`. On error the partial file is removed and
/// the error says what failed, in words.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let partial = partial_path(path);
    let result = write_and_rename(&partial, path, bytes);
    if result.is_err() {
        // Best effort: the partial may never have been created.
        let _ = fs::remove_file(&partial);
    }
    result
}

fn write_and_rename(partial: &Path, path: &Path, bytes: &[u8]) -> Result<(), String> {
    let mut file = fs::File::create(partial)
        .map_err(|e| format!("cannot create {}: {e}", partial.display()))?;
    file.write_all(bytes)
        .map_err(|e| format!("cannot write {}: {e}", partial.display()))?;
    // Synced before the rename so the new name never points at data still in flight.
    file.sync_all()
        .map_err(|e| format!("cannot sync {}: {e}", partial.display()))?;
    drop(file);
    fs::rename(partial, path).map_err(|e| format!("cannot rename {}: {e}", partial.display()))?;
    // The rename itself lives in the folder: synced too, so after a power cut the name is the
    // new file or the old one. Best effort: some file systems refuse to sync a folder.
    if let Ok(dir) = fs::File::open(folder_of(path)) {
        let _ = dir.sync_all();
    }
    Ok(())
}

/// The folder a path's file lives in (`.` for a bare file name).
pub fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Proves that `dir` takes a new file: a small one is created, written, synced and removed.
/// The error names what failed (a read-only file system, a full disk, missing permission), so
/// a command can refuse its output folder before it does any work.
pub fn probe_folder(dir: &Path) -> Result<(), std::io::Error> {
    // The process id keeps two commands probing one folder (shards of a sweep) apart.
    let probe = dir.join(format!(".ballplate-probe-{}", std::process::id()));
    let result = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
        .and_then(|mut f| {
            // A whole block of data, not an empty file: a full disk still creates empty files.
            f.write_all(&[0u8; 4096])?;
            f.sync_all()
        });
    match result {
        Ok(()) => fs::remove_file(&probe),
        Err(e) => {
            let _ = fs::remove_file(&probe);
            Err(e)
        }
    }
}

/// Creates the output folder if need be and proves it takes a file (not read-only, not full),
/// so a bad output folder is refused before any physics runs.
pub fn ready_dir(dir: &Path) -> Result<(), LabError> {
    fs::create_dir_all(dir).map_err(|e| {
        LabError::input(format!(
            "{}: cannot create the output folder: {e}",
            dir.display()
        ))
    })?;
    probe_folder(dir).map_err(|e| {
        LabError::input(format!(
            "{}: cannot write into the output folder: {e}",
            dir.display()
        ))
    })
}

/// Proves an output file can be written: not a folder, in an existing folder that takes a
/// file (the file itself is written later, atomically).
pub fn ready_file(path: &Path) -> Result<(), LabError> {
    if path.is_dir() {
        return Err(LabError::input(format!(
            "{}: is a folder, not a file",
            path.display()
        )));
    }
    let dir = folder_of(path);
    probe_folder(dir).map_err(|e| {
        LabError::input(format!(
            "{}: cannot write into {}: {e}",
            path.display(),
            dir.display()
        ))
    })
}

/// [`write_atomically`] with the error as bad input naming the file (the place was probed
/// before the work; a failure now is the disk's).
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), LabError> {
    write_atomically(path, bytes)
        .map_err(|e| LabError::input(format!("{}: cannot write the file: {e}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::scratch::Scratch;

    fn scratch(name: &str) -> Scratch {
        Scratch::new(&format!("ballplate-atomic-{name}"))
    }

    #[test]
    fn a_written_file_has_its_bytes_and_no_partial_beside_it() {
        let dir = scratch("write");
        let path = dir.join("a.csv");
        fs::write(&path, b"old").unwrap();
        write_atomically(&path, b"new bytes").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"new bytes");
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["a.csv"]);
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_partial() {
        let dir = scratch("fail");
        let path = dir.join("a.csv");
        fs::write(&path, b"old").unwrap();
        // A folder where the partial would go: its creation fails.
        fs::create_dir(partial_path(&path)).unwrap();
        let e = write_atomically(&path, b"new").unwrap_err();
        assert!(e.contains("a.csv.partial"), "{e}");
        assert_eq!(fs::read(&path).unwrap(), b"old");
    }

    #[test]
    fn the_probe_leaves_nothing_and_names_why_it_fails() {
        let dir = scratch("probe");
        probe_folder(&dir).unwrap();
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 0);
        // A folder under a regular file cannot exist (even for root).
        let file = dir.join("file");
        fs::write(&file, b"").unwrap();
        let e = probe_folder(&file.join("sub")).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::NotADirectory, "{e}");
    }
}
