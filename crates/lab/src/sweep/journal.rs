//! The journal of a sweep: `DIR/<stem>.journal.jsonl`, one JSON line per finished run, appended
//! as runs finish, so a sweep stopped by Ctrl-C or SIGTERM (both let it end cleanly), a kill
//! or a batch system's time limit loses no finished run. Each line carries the sweep's hash,
//! the build that wrote it, the point's index, its table row and JSON, and a check over all
//! of them: a line cut short by a kill fails its check and is run again. A journal of another
//! sweep or another build is refused, not mixed in. The journal is removed once the table is
//! written.

use super::manifest::sha256_hex;
use crate::error::LabError;
use crate::files::write_file as write_atomically;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::collections::BTreeSet;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// One finished point: what the table and `--json` show of it.
#[derive(Clone, Debug, PartialEq, Eq, Deserialize, Serialize)]
pub struct Entry {
    /// The point's position in the whole grid ([`super::SweepPoint::index`]).
    pub index: usize,
    /// How the run ended (`completed`, a plant end, or `error`).
    pub end: String,
    /// The table row, without its newline.
    pub csv: String,
    /// The run as pretty JSON (as `--json` prints it).
    pub json: String,
}

#[derive(Deserialize, Serialize)]
struct Line {
    sweep: String,
    build: String,
    #[serde(flatten)]
    entry: Entry,
    check: String,
}

impl Line {
    fn new(sweep: &str, build: &str, entry: Entry) -> Self {
        let check = check(sweep, build, &entry);
        Self {
            sweep: sweep.into(),
            build: build.into(),
            entry,
            check,
        }
    }
}

fn check(sweep: &str, build: &str, e: &Entry) -> String {
    let text = format!(
        "{sweep}\n{build}\n{}\n{}\n{}\n{}",
        e.index, e.end, e.csv, e.json
    );
    sha256_hex(text.as_bytes())[..16].to_string()
}

/// Which build of ballplate is running: a hash of the file that holds it (the `ballplate`
/// executable, the Python extension), so a journal written before a rebuild (other physics,
/// other metrics) is not mixed with new rows.
pub fn build_id(binary: &Path) -> String {
    std::fs::read(binary).map_or_else(|_| "unknown".into(), |b| sha256_hex(&b)[..16].to_string())
}

/// [`build_id`] of the running executable.
pub fn this_build() -> String {
    std::env::current_exe().map_or_else(|_| "unknown".into(), |p| build_id(&p))
}

/// The journal of one sweep, open for appending.
pub struct Journal {
    path: PathBuf,
    sweep: String,
    build: String,
    file: Mutex<Option<std::fs::File>>,
}

impl Journal {
    /// Opens the journal at `path` for `sweep` (its hash) and returns it with the entries it
    /// already holds for the points in `wanted`, and how many lines it dropped. Lines that fail
    /// their check (a run cut short) are dropped and the journal rewritten without them; a
    /// journal of another sweep or build is refused.
    pub fn open(
        path: &Path,
        sweep: &str,
        build: &str,
        wanted: &BTreeSet<usize>,
    ) -> Result<(Journal, BTreeMap<usize, Entry>, usize), LabError> {
        let journal = Journal {
            path: path.to_path_buf(),
            sweep: sweep.into(),
            build: build.into(),
            file: Mutex::new(None),
        };
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Ok((journal, BTreeMap::new(), 0));
            }
            Err(e) => {
                return Err(LabError::input(format!(
                    "{}: cannot read the journal: {e}",
                    path.display()
                )));
            }
        };
        let text = String::from_utf8_lossy(&bytes);
        let mut done = BTreeMap::new();
        let mut dropped = 0;
        // The piece after the last newline, if any, was being written when the run stopped.
        let complete = text.rsplit_once('\n').map_or("", |(c, _)| c);
        dropped += usize::from(!text.ends_with('\n') && !text.is_empty());
        for raw in complete.lines() {
            let Ok(line) = serde_json::from_str::<Line>(raw) else {
                dropped += 1;
                continue;
            };
            if line.check != check(&line.sweep, &line.build, &line.entry) {
                dropped += 1;
                continue;
            }
            if line.sweep != sweep {
                return Err(LabError::input(format!(
                    "{}: journal of another sweep (hash {}…, this sweep {}…): remove it or choose another --out",
                    path.display(),
                    &line.sweep[..12.min(line.sweep.len())],
                    &sweep[..12.min(sweep.len())]
                )));
            }
            if line.build != build {
                return Err(LabError::input(format!(
                    "{}: journal written by another build of ballplate: remove it to run the sweep again with this one",
                    path.display()
                )));
            }
            if wanted.contains(&line.entry.index) {
                done.entry(line.entry.index).or_insert(line.entry);
            } else {
                dropped += 1;
            }
        }
        if dropped > 0 {
            // Rewrite it with the good lines only, so appending starts on a fresh line.
            let mut kept = String::new();
            for e in done.values() {
                kept.push_str(&journal.line(e.clone())?);
            }
            write_atomically(path, kept.as_bytes())?;
        }
        Ok((journal, done, dropped))
    }

    /// [`Journal::open`], telling `notice` of dropped lines and of a resume (`runs` in all):
    /// what a verb that resumes says before it runs the rest.
    pub fn resume(
        path: &Path,
        sweep: &str,
        build: &str,
        wanted: &BTreeSet<usize>,
        notice: &(dyn Fn(&str) + Sync),
    ) -> Result<(Journal, BTreeMap<usize, Entry>), LabError> {
        let (journal, done, dropped) = Self::open(path, sweep, build, wanted)?;
        if dropped > 0 {
            notice(&format!(
                "{}: {dropped} incomplete line(s) dropped; those runs are done again",
                path.display()
            ));
        }
        if !done.is_empty() {
            notice(&format!(
                "resuming: {} of {} runs already done",
                done.len(),
                wanted.len()
            ));
        }
        Ok((journal, done))
    }

    fn line(&self, entry: Entry) -> Result<String, LabError> {
        let line = Line::new(&self.sweep, &self.build, entry);
        let mut text = serde_json::to_string(&line).map_err(|e| LabError::other(e.to_string()))?;
        text.push('\n');
        Ok(text)
    }

    /// Appends one finished point in a single write.
    pub fn append(&self, entry: &Entry) -> Result<(), LabError> {
        let text = self.line(entry.clone())?;
        let err = |e: std::io::Error| {
            LabError::other(format!(
                "{}: cannot write the journal: {e}",
                self.path.display()
            ))
        };
        let mut file = self
            .file
            .lock()
            .map_err(|_| LabError::other("the journal's lock is poisoned"))?;
        if file.is_none() {
            *file = Some(
                std::fs::OpenOptions::new()
                    .create(true)
                    .append(true)
                    .open(&self.path)
                    .map_err(err)?,
            );
        }
        match file.as_mut() {
            Some(f) => f.write_all(text.as_bytes()).map_err(err),
            None => Ok(()),
        }
    }

    /// Removes the journal once the table holds every row.
    pub fn remove(self) -> Result<(), LabError> {
        drop(self.file);
        match std::fs::remove_file(&self.path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(LabError::other(format!(
                "{}: cannot remove the journal: {e}",
                self.path.display()
            ))),
            _ => Ok(()),
        }
    }
}
