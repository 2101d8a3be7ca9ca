//! Running a comparison: every run on a pool, each finished one appended to the sweep's
//! journal (`crate::sweep::journal`), so a comparison stopped by Ctrl-C, a kill or a time limit
//! runs only what is left when run again into the same folder; once every run is there the
//! verdicts are computed and the outputs written, each atomically, and the journal removed.
//! A comparison too big for one machine runs as shards (`compare_shard`, one job of a Slurm
//! array each) joined by `compare_merged` into the same outputs.

use super::case::{Place, cases, index};
use super::law::{Law, OwnLaw, parse_law};
use super::rig_set::{Rig, RigSet};
use super::row::{HEADER, Row};
use super::summary::{LawSummary, summary};
use super::verdict::{PairVerdict, verdict};
use super::write;
use crate::error::LabError;
use crate::overrides::{self, Override};
use crate::run_result::End;
use crate::sweep::journal::{Entry, Journal};
use crate::sweep::manifest::sweep_hash;
use crate::sweep::{SweepPoint, run_preset};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// What to compare.
#[derive(Clone, Copy)]
pub struct CompareInput<'a> {
    /// The scene every law runs.
    pub scene: &'a Path,
    /// The laws, as written (at least two).
    pub laws: &'a [String],
    /// The plausible-rig set file.
    pub rigs: &'a Path,
    /// `--set` keys applied to every run, after the rig's plant and before the law's keys.
    pub sets: &'a [Override],
    /// The output folder (journal, `compare.json`, `runs.csv`, the worst rigs' plant files).
    pub out: &'a Path,
    /// Parallel runs (default: one per core).
    pub jobs: Option<usize>,
    /// The caller's own laws, by name: a law of `laws` with one of these names runs through it.
    pub own_laws: &'a [OwnLaw<'a>],
    /// Fly every law on the emulated M4: the presets' PIL image (`pil::default_elf`), the
    /// image of each other law beside it. `None`: on the host.
    pub pil: Option<&'a Path>,
}

/// What to compare and how.
pub struct CompareOptions<'a> {
    /// What to compare.
    pub input: CompareInput<'a>,
    /// Raised from outside to stop (Ctrl-C); read by every run once a period.
    pub stop: Option<&'static AtomicBool>,
    /// The build writing the journal (`crate::sweep::journal::build_id`).
    pub build: String,
    /// Called after each finished run with (done, total).
    pub progress: &'a (dyn Fn(usize, usize) + Sync),
    /// Called with a line worth telling the user (a resume, a run that failed).
    pub notice: &'a (dyn Fn(&str) + Sync),
}

/// A finished comparison.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The scene file.
    pub scene: PathBuf,
    /// The rig set file.
    pub rig_set: PathBuf,
    /// Where the laws ran: `"sil"` (the host) or `"pil"` (the emulated M4).
    pub backend: &'static str,
    /// The laws.
    pub laws: Vec<Law>,
    /// The rigs that weigh.
    pub rigs: Vec<Rig>,
    /// The panel-noise seeds.
    pub seeds: Vec<u64>,
    /// The `--set` keys of every run.
    pub sets: Vec<Override>,
    /// Every run, in index order.
    pub rows: Vec<Row>,
    /// Each law over the set.
    pub summaries: Vec<LawSummary>,
    /// Every ordered pair of laws (A, B), A ≠ B.
    pub verdicts: Vec<PairVerdict>,
    /// Files written: `compare.json`, `runs.csv`, then the worst rigs', in verdict order.
    pub files: Vec<PathBuf>,
}

impl Comparison {
    /// The row of law `law` on rig `rig` with the seed at position `seed`.
    pub fn row(&self, law: usize, rig: usize, seed: usize) -> &Row {
        &self.rows[index(Place { law, rig, seed }, self.seeds.len(), self.laws.len())]
    }
}

/// What a comparison runs: its laws, set, rigs and every run's point.
struct Prepared {
    laws: Vec<Law>,
    set: RigSet,
    rigs: Vec<Rig>,
    points: Vec<SweepPoint>,
}

/// Loads everything and builds every run's scene; all bad input fails here, before any run.
fn prepare(o: &CompareInput<'_>) -> Result<Prepared, LabError> {
    if o.laws.len() < 2 {
        return Err(LabError::input(format!(
            "compare needs two laws or more (--law L --law L2), got {}",
            o.laws.len()
        )));
    }
    if o.pil.is_some() && !o.own_laws.is_empty() {
        return Err(LabError::input(
            "compare --pil: a caller's own law runs on the host only".to_string(),
        ));
    }
    let laws = o
        .laws
        .iter()
        .map(|l| match o.own_laws.iter().any(|own| own.name == l) {
            true => Ok(Law {
                spec: l.clone(),
                overrides: Vec::new(),
            }),
            false => parse_law(l),
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(LabError::input)?;
    let text = std::fs::read_to_string(o.scene).map_err(|e| {
        LabError::input(format!(
            "{}: cannot read the scene file: {e}",
            o.scene.display()
        ))
    })?;
    // Each law on the scene alone first, so a bad option is named in a short line; its
    // controller designed too (a policy file read), as `check` does, before any run.
    for law in &laws {
        let keys: Vec<Override> = o.sets.iter().chain(&law.overrides).cloned().collect();
        let err = |m: String| LabError::input(format!("law `{}`: {m}", law.spec));
        let scene = overrides::parse_scene(&text, o.scene, &keys).map_err(|e| err(e.0))?;
        crate::controller::plan(&scene).map_err(|e| err(format!("{}: {e}", o.scene.display())))?;
    }
    let set = RigSet::load(o.rigs)?;
    let rigs = set.rigs(o.rigs)?;
    let points = cases(&text, o.scene, &rigs, &set.seeds, &laws, o.sets)?;
    Ok(Prepared {
        laws,
        set,
        rigs,
        points,
    })
}

/// The journal's name for the comparison's part: `compare` whole, `compare_I_of_N` a shard.
fn stem(shard: (usize, usize)) -> String {
    match shard.1 {
        1 => "compare".to_string(),
        n => format!("compare_{}_of_{n}", shard.0),
    }
}

/// Everything a comparison knows before it runs: what it runs and its hash, the comparison's
/// name in journals and shard files.
struct Planned {
    prepared: Prepared,
    hash: String,
}

fn plan(input: &CompareInput<'_>) -> Result<Planned, LabError> {
    let prepared = prepare(input)?;
    crate::files::ready_dir(input.out)?;
    // A PIL comparison is its own: its journal is not a host comparison's.
    let backend = if input.pil.is_some() { " pil" } else { "" };
    let hash = sweep_hash(
        &prepared.points,
        &format!("ballplate compare 1{backend}\n{HEADER}"),
    )?;
    Ok(Planned { prepared, hash })
}

/// Runs the points of `shard` not yet in its journal, appending each as it finishes. Returns
/// the journal and the part's rows by index (`None` outside the part); errors with
/// [`LabError::interrupted`] when a stop cut it short.
fn run_part(
    o: &CompareOptions<'_>,
    planned: &Planned,
    shard: (usize, usize),
) -> Result<(Journal, Vec<Option<Row>>), LabError> {
    let Prepared {
        laws,
        set,
        rigs,
        points,
        ..
    } = &planned.prepared;
    let input = &o.input;
    let journal_path = input.out.join(format!("{}.journal.jsonl", stem(shard)));
    let wanted: BTreeSet<usize> = points
        .iter()
        .map(|p| p.index)
        .filter(|i| i % shard.1 == shard.0)
        .collect();
    let (journal, done) =
        Journal::resume(&journal_path, &planned.hash, &o.build, &wanted, o.notice)?;
    let mut rows: Vec<Option<Row>> = vec![None; points.len()];
    for (i, e) in &done {
        rows[*i] = Some(journal_row(&journal_path, *i, e)?);
    }
    let pending: Vec<&SweepPoint> = points
        .iter()
        .filter(|p| wanted.contains(&p.index) && rows[p.index].is_none())
        .collect();
    let seeds = set.seeds.len();
    let place = |i: usize| {
        let law = i % laws.len();
        let rig = i / laws.len() / seeds;
        (
            law,
            rig,
            rigs[rig].model_name.as_str(),
            rigs[rig].draw,
            points[i].seed,
        )
    };
    let finished =
        crate::parallel::map_until_stop(&pending, input.jobs, o.stop, o.progress, |p| {
            let own = input
                .own_laws
                .iter()
                .find(|own| own.name == laws[p.index % laws.len()].spec);
            let r = match (own, input.pil) {
                (Some(own), _) => (own.run)(&p.scene, p.seed),
                (None, None) => run_preset(p, o.stop),
                (None, Some(elf)) => {
                    let options = crate::RunOptions {
                        stop: o.stop,
                        ..crate::RunOptions::default()
                    };
                    crate::run_with(&p.scene, Some(p.seed), crate::Backend::Pil { elf }, options)
                }
            };
            // A run cut short by a stop is no result: not journaled, run again on resume.
            if matches!(&r, Ok(r) if r.end == End::Interrupted) {
                return Ok(None);
            }
            if let Err(e) = &r {
                (o.notice)(&format!(
                    "run {} ({}): {e}",
                    p.index,
                    laws[p.index % laws.len()].spec
                ));
            }
            let row = Row::new(p.index, place(p.index), &r);
            let entry = Entry {
                index: p.index,
                end: row.end.clone(),
                csv: row.csv(&laws[row.law].spec),
                json: row.to_journal(),
            };
            journal.append(&entry).map(|()| Some(row))
        })?;
    let (mut cut, mut not_started) = (0, 0);
    for r in finished {
        match r {
            None => not_started += 1,
            Some(r) => match r? {
                Some(row) => {
                    let i = row.index;
                    rows[i] = Some(row);
                }
                None => cut += 1,
            },
        }
    }
    if cut + not_started > 0 {
        let kept = rows.iter().filter(|r| r.is_some()).count();
        return Err(LabError::interrupted(format!(
            "kept {kept} of {} runs in {} ({cut} cut short, {not_started} not started); rerun the same command to finish",
            wanted.len(),
            journal_path.display()
        )));
    }
    Ok((journal, rows))
}

fn journal_row(path: &Path, i: usize, e: &Entry) -> Result<Row, LabError> {
    Row::from_journal(&e.json).ok_or_else(|| {
        LabError::input(format!(
            "{}: run {i}: not a comparison's run: remove it",
            path.display()
        ))
    })
}

/// Compares the laws on the scene over the rig set into `o.out`. Errors: bad input (scene,
/// laws, rig set, output folder, another comparison's journal), or
/// [`LabError::interrupted`] when a stop cut it short (the journal keeps what finished).
pub fn compare(o: &CompareOptions<'_>) -> Result<Comparison, LabError> {
    let planned = plan(&o.input)?;
    let (journal, rows) = run_part(o, &planned, (0, 1))?;
    let c = finish(
        &o.input,
        planned.prepared,
        rows.into_iter().flatten().collect(),
    )?;
    journal.remove()?;
    Ok(c)
}

/// One shard of a comparison done: its runs kept in its journal for [`compare_merged`].
#[derive(Clone, Debug)]
pub struct ShardDone {
    /// `OUT/compare_I_of_N.journal.jsonl`, every run of the shard in it.
    pub file: PathBuf,
    /// Runs in the shard.
    pub runs: usize,
    /// Runs in the whole comparison.
    pub total: usize,
}

/// Runs shard `shard` = (I, N) of the comparison, the runs whose index is I modulo N, into
/// `o.out`: journaled and resumed as a whole comparison is, the journal
/// (`compare_I_of_N.journal.jsonl`) kept once complete for [`compare_merged`]. No verdict:
/// that needs every run.
pub fn compare_shard(o: &CompareOptions<'_>, shard: (usize, usize)) -> Result<ShardDone, LabError> {
    if shard.1 < 2 || shard.0 >= shard.1 {
        return Err(LabError::input(format!(
            "shard {}/{}: need 0 ≤ I < N and N ≥ 2",
            shard.0, shard.1
        )));
    }
    let planned = plan(&o.input)?;
    let (_journal, rows) = run_part(o, &planned, shard)?;
    Ok(ShardDone {
        file: o.input.out.join(format!("{}.journal.jsonl", stem(shard))),
        runs: rows.iter().filter(|r| r.is_some()).count(),
        total: rows.len(),
    })
}

/// Joins the shards of this comparison found in `dirs` (the journals
/// `compare_I_of_N.journal.jsonl` [`compare_shard`] keeps) and writes the whole comparison into `o.out`, byte for byte
/// what [`compare`] writes; runs nothing. Refused: a shard of another comparison or build,
/// shards of different counts, a shard missing or given twice, a shard missing runs.
pub fn compare_merged(o: &CompareOptions<'_>, dirs: &[PathBuf]) -> Result<Comparison, LabError> {
    let planned = plan(&o.input)?;
    let total = planned.prepared.points.len();
    let entries = super::shard::read_shards(dirs, &planned.hash, &o.build, total)?;
    let rows = entries
        .iter()
        .map(|(path, i, e)| journal_row(path, *i, e))
        .collect::<Result<Vec<Row>, _>>()?;
    finish(&o.input, planned.prepared, rows)
}

/// The comparison of every run, in index order: judged and written.
fn finish(input: &CompareInput<'_>, p: Prepared, rows: Vec<Row>) -> Result<Comparison, LabError> {
    let mut c = Comparison {
        scene: input.scene.to_path_buf(),
        rig_set: input.rigs.to_path_buf(),
        backend: if input.pil.is_some() { "pil" } else { "sil" },
        laws: p.laws,
        rigs: p.rigs,
        seeds: p.set.seeds,
        sets: input.sets.to_vec(),
        rows,
        summaries: Vec::new(),
        verdicts: Vec::new(),
        files: Vec::new(),
    };
    judge(&mut c);
    c.files = write::outputs(&c, input.out)?;
    Ok(c)
}

/// Fills in the summaries and the verdicts of every ordered pair.
fn judge(c: &mut Comparison) {
    let n = c.laws.len();
    c.summaries = (0..n)
        .map(|l| {
            let runs: Vec<(&Row, &Rig)> = c
                .rows
                .iter()
                .filter(|r| r.law == l)
                .map(|r| (r, &c.rigs[r.rig]))
                .collect();
            summary(l, &c.laws[l].spec, &runs, c.seeds.len())
        })
        .collect();
    let mut verdicts = Vec::new();
    for a in 0..n {
        for b in (0..n).filter(|&b| b != a) {
            verdicts.push(verdict(a, b, &c.rigs, &c.seeds, |l, r, s| c.row(l, r, s)));
        }
    }
    c.verdicts = verdicts;
}
