//! The journal of a calibration: `DIR/calibration.journal.jsonl`, appended as the work is
//! done, so that a calibration stopped anywhere (Ctrl-C, SIGTERM, SIGKILL, power loss) goes on
//! from where it was when it is run again with the same file, settings and build.
//!
//! What it keeps is what an evaluation costs: per candidate plant, its objective on each
//! panel-noise seed (a *seed line*; a file with recorded trajectories, whose cost couples the
//! seeds, keeps the objective over all of them), and per plant of the intervals' profile, the
//! scores the intervals read off its runs (an *interval line*). The optimiser's state is not
//! written: the searches are deterministic given the objective's values, so a resumed search
//! replays its history with every value it already had read from here, in no time, and reaches
//! the state where it was stopped, bit for bit; the same holds for the profile. The resumed
//! report is therefore the uninterrupted one, byte for byte.
//!
//! Every line carries a check over the journal's identity and its own text, so a line cut
//! short by a crash (only the last can be) is dropped and costs that one evaluation; a journal
//! of another calibration, seed, `--at` plant or build is refused in one line, never mixed in.
//! Numbers are written as the bits of their f64, so what is read back is what was computed.

use crate::metric::Measured;
use ballplate_lab::sweep::manifest::sha256_hex;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The journal's file name in the output directory.
pub const FILE_NAME: &str = "calibration.journal.jsonl";

/// Format of the lines; a journal of another format is refused.
const VERSION: u32 = 1;

/// What a journal was written for: a calibration, searched from a seed or assessed at given
/// values, by one build.
#[derive(Clone, Debug, PartialEq, Eq, Deserialize, Serialize)]
pub struct Identity {
    /// The line format.
    pub version: u32,
    /// Hash of the calibration as loaded (every scene, target, bound and option).
    pub calibration: String,
    /// The search's seed (`None`: an assessment at given values).
    pub seed: Option<u64>,
    /// Hash of the given values of an assessment (`--at`).
    pub at: Option<String>,
    /// Hash of the program that computes the evaluations.
    pub build: String,
}

impl Identity {
    /// The identity of `cal` searched from `seed` (or assessed at `at`) by the program whose
    /// hash is `build` ([`ballplate_lab::sweep::journal::build_id`]).
    pub fn new(
        cal: &crate::Calibration,
        seed: Option<u64>,
        at: Option<&[f64]>,
        build: String,
    ) -> Identity {
        Identity {
            version: VERSION,
            calibration: fingerprint(cal),
            seed,
            at: at.map(|v| sha256_hex(format!("{:?}", bits(v)).as_bytes())[..16].to_string()),
            build,
        }
    }

    fn id(&self) -> String {
        format!(
            "{} {} {:?} {:?} {}",
            self.version, self.calibration, self.seed, self.at, self.build
        )
    }
}

/// Hash of everything in a loaded calibration that decides what an evaluation computes or
/// which plants the search and the profile visit, and nothing about where the file was read
/// from.
fn fingerprint(cal: &crate::Calibration) -> String {
    let text = format!(
        "{:?} {:?}",
        (
            &cal.description,
            cal.method,
            cal.weights,
            cal.particles,
            cal.iterations,
            &cal.start,
            cal.step,
            cal.seeds,
            cal.search_twin,
        ),
        (
            &cal.fit,
            &cal.scenes,
            &cal.targets,
            &cal.trajectories,
            &cal.candidates,
            &cal.predictions,
            &cal.base,
        )
    );
    sha256_hex(text.as_bytes())[..16].to_string()
}

/// A plant's values as the bits of their f64: the journal's key.
fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// What the intervals read off one plant's runs ([`crate::interval`]).
#[derive(Clone, Debug, PartialEq)]
pub struct IntervalScores {
    /// Its objective against the rig over the intervals' seeds.
    pub rig: f64,
    /// Its objective against pseudo-rig p (the fit's run on seed p), on the other seeds.
    pub pseudo: Vec<f64>,
    /// Per target, per seed: what the run measured.
    pub measured: Vec<Vec<Measured>>,
}

/// One line's content.
#[derive(Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
enum Line {
    /// The objective of plant `x` on seed `seed` alone (`None`: over every seed at once), on
    /// the search's twin when `search_twin` (`[optimiser.search_twin]`).
    Seed {
        x: Vec<u64>,
        seed: Option<usize>,
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        search_twin: bool,
        j: u64,
    },
    /// An interval plant's scores.
    Interval {
        x: Vec<u64>,
        rig: u64,
        pseudo: Vec<u64>,
        measured: Vec<Vec<String>>,
    },
}

fn measured_text(m: Measured) -> String {
    match m {
        Measured::Number(Some(v)) => format!("{:x}", v.to_bits()),
        Measured::Number(None) => "none".into(),
        Measured::Flag(b) => b.to_string(),
    }
}

fn measured_of(s: &str) -> Option<Measured> {
    Some(match s {
        "none" => Measured::Number(None),
        "true" => Measured::Flag(true),
        "false" => Measured::Flag(false),
        hex => Measured::Number(Some(f64::from_bits(u64::from_str_radix(hex, 16).ok()?))),
    })
}

/// A seed line's key: the plant's bits, the seed (`None`: all seeds at once) and whether it
/// ran on the search's twin.
type SeedKey = (Vec<u64>, Option<usize>, bool);

/// The values a calibration computed, kept in memory and, when the journal has a file,
/// appended to it as they come.
pub struct Journal {
    path: Option<PathBuf>,
    id: String,
    file: Mutex<Option<std::fs::File>>,
    seeds: Mutex<HashMap<SeedKey, f64>>,
    intervals: Mutex<HashMap<Vec<u64>, IntervalScores>>,
    /// Lines read back when the journal was opened.
    pub resumed: usize,
    /// Lines dropped when it was opened (cut short by a crash).
    pub dropped: usize,
}

impl Journal {
    /// A journal without a file: values are remembered for this calibration only.
    pub fn in_memory() -> Journal {
        Journal {
            path: None,
            id: String::new(),
            file: Mutex::new(None),
            seeds: Mutex::new(HashMap::new()),
            intervals: Mutex::new(HashMap::new()),
            resumed: 0,
            dropped: 0,
        }
    }

    /// The journal of `cal` in the output folder `out` ([`FILE_NAME`]), searched from `seed`
    /// or assessed at `at` by the program whose hash is `build`: [`Journal::open`].
    pub fn open_in(
        out: &Path,
        cal: &crate::Calibration,
        seed: u64,
        at: Option<&[f64]>,
        build: String,
        fresh: bool,
    ) -> Result<Journal, String> {
        let identity = Identity::new(cal, at.is_none().then_some(seed), at, build);
        Journal::open(&out.join(FILE_NAME), &identity, fresh)
    }

    /// Opens the journal at `path` for `identity`: reads back what it holds (dropping a line
    /// cut short), or starts it anew when there is none or `fresh` is set. A journal written
    /// for another identity is refused, naming what differs.
    pub fn open(path: &Path, identity: &Identity, fresh: bool) -> Result<Journal, String> {
        let mut journal = Journal {
            path: Some(path.to_path_buf()),
            id: identity.id(),
            ..Journal::in_memory()
        };
        let header = serde_json::to_string(identity).map_err(|e| e.to_string())? + "\n";
        let text = match std::fs::read(path) {
            Ok(_) if fresh => None,
            Ok(bytes) => Some(String::from_utf8_lossy(&bytes).into_owned()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            Err(e) => return Err(format!("{}: cannot read the journal: {e}", path.display())),
        };
        let Some(text) = text else {
            ballplate_lab::files::write_file(path, header.as_bytes()).map_err(|e| e.message)?;
            return Ok(journal);
        };
        let (first, rest) = text.split_once('\n').unwrap_or((&text, ""));
        let written: Identity = serde_json::from_str(first).map_err(|_| {
            format!(
                "{}: not a calibration journal of this version: remove it or run with --fresh",
                path.display()
            )
        })?;
        if let Some(why) = mismatch(&written, identity) {
            return Err(format!(
                "{}: {why}; run with --fresh to start over",
                path.display()
            ));
        }
        // Only the piece after the last newline can have been cut short by a crash.
        let complete = rest.rsplit_once('\n').map_or("", |(c, _)| c);
        journal.dropped = usize::from(!rest.ends_with('\n') && !rest.is_empty());
        let mut kept = header.clone();
        for raw in complete.lines() {
            match journal.read_line(raw) {
                Some(()) => {
                    journal.resumed += 1;
                    kept.push_str(raw);
                    kept.push('\n');
                }
                None => journal.dropped += 1,
            }
        }
        if journal.dropped > 0 {
            // Without the bad lines, so that appending starts on a fresh line.
            ballplate_lab::files::write_file(path, kept.as_bytes()).map_err(|e| e.message)?;
        }
        Ok(journal)
    }

    fn check(&self, body: &str) -> String {
        sha256_hex(format!("{}\n{body}", self.id).as_bytes())[..16].to_string()
    }

    /// Reads one line into memory; `None` when it fails its check or does not parse.
    fn read_line(&self, raw: &str) -> Option<()> {
        let (check, body) = raw.split_once(' ')?;
        if check != self.check(body) {
            return None;
        }
        match serde_json::from_str::<Line>(body).ok()? {
            Line::Seed {
                x,
                seed,
                search_twin,
                j,
            } => {
                self.seeds
                    .lock()
                    .ok()?
                    .insert((x, seed, search_twin), f64::from_bits(j));
            }
            Line::Interval {
                x,
                rig,
                pseudo,
                measured,
            } => {
                let measured = measured
                    .iter()
                    .map(|per_seed| per_seed.iter().map(|s| measured_of(s)).collect())
                    .collect::<Option<Vec<Vec<Measured>>>>()?;
                let scores = IntervalScores {
                    rig: f64::from_bits(rig),
                    pseudo: pseudo.into_iter().map(f64::from_bits).collect(),
                    measured,
                };
                self.intervals.lock().ok()?.insert(x, scores);
            }
        }
        Some(())
    }

    /// Appends one line in a single write, synced to the disk: a line either is there whole
    /// after a power loss or fails its check.
    fn append(&self, line: &Line) -> Result<(), String> {
        let Some(path) = &self.path else {
            return Ok(());
        };
        let body = serde_json::to_string(line).map_err(|e| e.to_string())?;
        let text = format!("{} {body}\n", self.check(&body));
        let err = |e: std::io::Error| format!("{}: cannot write the journal: {e}", path.display());
        let mut file = self
            .file
            .lock()
            .map_err(|_| "the journal's lock is poisoned")?;
        if file.is_none() {
            *file = Some(
                std::fs::OpenOptions::new()
                    .append(true)
                    .open(path)
                    .map_err(err)?,
            );
        }
        if let Some(f) = file.as_mut() {
            f.write_all(text.as_bytes()).map_err(err)?;
            f.sync_data().map_err(err)?;
        }
        Ok(())
    }

    /// The objective of plant `x` on seed `seed` (`None`: over all seeds), on the search's
    /// twin when `search_twin`, if computed.
    pub fn seed_objective(&self, x: &[f64], seed: Option<usize>, search_twin: bool) -> Option<f64> {
        self.seeds
            .lock()
            .ok()?
            .get(&(bits(x), seed, search_twin))
            .copied()
    }

    /// Keeps the objective of plant `x` on seed `seed` (on the search's twin when
    /// `search_twin`).
    pub fn keep_seed_objective(
        &self,
        x: &[f64],
        seed: Option<usize>,
        search_twin: bool,
        j: f64,
    ) -> Result<(), String> {
        let x = bits(x);
        if let Ok(mut m) = self.seeds.lock() {
            m.insert((x.clone(), seed, search_twin), j);
        }
        self.append(&Line::Seed {
            x,
            seed,
            search_twin,
            j: j.to_bits(),
        })
    }

    /// What the intervals read off plant `x`'s runs, if computed.
    pub fn interval_scores(&self, x: &[f64]) -> Option<IntervalScores> {
        self.intervals.lock().ok()?.get(&bits(x)).cloned()
    }

    /// Keeps what the intervals read off plant `x`'s runs.
    pub fn keep_interval_scores(&self, x: &[f64], s: &IntervalScores) -> Result<(), String> {
        let x = bits(x);
        if let Ok(mut m) = self.intervals.lock() {
            m.insert(x.clone(), s.clone());
        }
        self.append(&Line::Interval {
            x,
            rig: s.rig.to_bits(),
            pseudo: s.pseudo.iter().map(|v| v.to_bits()).collect(),
            measured: s
                .measured
                .iter()
                .map(|per_seed| per_seed.iter().map(|m| measured_text(*m)).collect())
                .collect(),
        })
    }

    /// Removes the journal's file once the report is written.
    pub fn remove(self) -> Result<(), String> {
        drop(self.file);
        match &self.path {
            Some(p) => match std::fs::remove_file(p) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    Err(format!("{}: cannot remove the journal: {e}", p.display()))
                }
                _ => Ok(()),
            },
            None => Ok(()),
        }
    }
}

/// Why a journal written for `written` cannot serve `now`, if it cannot.
fn mismatch(written: &Identity, now: &Identity) -> Option<String> {
    if written.version != now.version {
        Some(format!(
            "journal of format {} (this build writes {})",
            written.version, now.version
        ))
    } else if written.calibration != now.calibration {
        Some("journal of another calibration file or other settings (its scenes, targets, bounds, --plant or --set differ)".into())
    } else if written.seed != now.seed || written.at != now.at {
        Some(match (written.seed, now.seed) {
            (Some(a), Some(b)) => format!("journal of the search from --seed {a}, not {b}"),
            _ if written.at.is_some() || now.at.is_some() => {
                "journal of another --at plant (or of a search, not an assessment)".into()
            }
            _ => "journal of another run".into(),
        })
    } else if written.build != now.build {
        Some("journal written by another build of ballplate, whose physics may differ".into())
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn identity(seed: u64) -> Identity {
        Identity {
            version: VERSION,
            calibration: "abc".into(),
            seed: Some(seed),
            at: None,
            build: "b1".into(),
        }
    }

    #[test]
    fn values_come_back_bit_for_bit_and_a_cut_line_is_dropped() {
        let dir = ballplate_lab::scratch::Scratch::new("ballplate-calibration-journal");
        let path = dir.join(FILE_NAME);
        let x = [0.1, 1.0 / 3.0];
        let scores = IntervalScores {
            rig: 0.123_456_789_012_345_67,
            pseudo: vec![1e-300, f64::MIN_POSITIVE],
            measured: vec![vec![
                Measured::Number(Some(2.0_f64.sqrt())),
                Measured::Number(None),
                Measured::Flag(true),
            ]],
        };
        {
            let j = Journal::open(&path, &identity(1), false).unwrap();
            j.keep_seed_objective(&x, Some(2), false, std::f64::consts::PI / 7.0)
                .unwrap();
            // The same plant and seed on the search's twin: another value, kept apart.
            j.keep_seed_objective(&x, Some(2), true, 0.25).unwrap();
            j.keep_interval_scores(&x, &scores).unwrap();
        }
        // A third line cut off half way by a kill.
        let mut text = std::fs::read_to_string(&path).unwrap();
        text.push_str("0123 {\"kind\":\"seed\",\"x\":[1");
        std::fs::write(&path, &text).unwrap();
        let j = Journal::open(&path, &identity(1), false).unwrap();
        assert_eq!((j.resumed, j.dropped), (3, 1));
        assert_eq!(
            j.seed_objective(&x, Some(2), false).map(f64::to_bits),
            Some((std::f64::consts::PI / 7.0).to_bits())
        );
        assert_eq!(j.seed_objective(&x, Some(2), true), Some(0.25));
        assert_eq!(j.seed_objective(&x, Some(1), false), None);
        assert_eq!(j.interval_scores(&x), Some(scores));
        // The journal was rewritten without the cut line: appending goes on cleanly.
        j.keep_seed_objective(&x, None, false, 0.5).unwrap();
        drop(j);
        let j = Journal::open(&path, &identity(1), false).unwrap();
        assert_eq!((j.resumed, j.dropped), (4, 0));
    }

    #[test]
    fn a_journal_of_another_identity_is_refused_and_fresh_starts_over() {
        let dir = ballplate_lab::scratch::Scratch::new("ballplate-calibration-journal-other");
        let path = dir.join(FILE_NAME);
        Journal::open(&path, &identity(1), false)
            .unwrap()
            .keep_seed_objective(&[0.5], Some(0), false, 1.0)
            .unwrap();
        let e = Journal::open(&path, &identity(2), false).err().unwrap();
        assert!(
            e.contains("--seed 1, not 2") && e.contains("--fresh"),
            "{e}"
        );
        let other_build = Identity {
            build: "b2".into(),
            ..identity(1)
        };
        let e = Journal::open(&path, &other_build, false).err().unwrap();
        assert!(e.contains("another build"), "{e}");
        let other_file = Identity {
            calibration: "def".into(),
            ..identity(1)
        };
        let e = Journal::open(&path, &other_file, false).err().unwrap();
        assert!(e.contains("another calibration file"), "{e}");
        std::fs::write(&path, "not a journal\n").unwrap();
        let e = Journal::open(&path, &identity(1), false).err().unwrap();
        assert!(e.contains("not a calibration journal"), "{e}");
        // --fresh: the old journal is gone, nothing is resumed.
        let j = Journal::open(&path, &identity(2), true).unwrap();
        assert_eq!((j.resumed, j.dropped), (0, 0));
        assert_eq!(j.seed_objective(&[0.5], Some(0), false), None);
        // A line whose check fails (edited, or of another identity) is dropped, not read.
        let mut text = std::fs::read_to_string(&path).unwrap();
        text.push_str("0000000000000000 {\"kind\":\"seed\",\"x\":[1],\"seed\":0,\"j\":1}\n");
        std::fs::write(&path, text).unwrap();
        let j = Journal::open(&path, &identity(2), false).unwrap();
        assert_eq!((j.resumed, j.dropped), (0, 1));
    }
}
