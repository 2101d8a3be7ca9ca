//! `ballplate compare <scene.toml> --law L --law L2 … [--rigs FILE] [--out DIR] [--jobs N]
//! [--set K=V] [--shard I/N | --merge DIR…] [--json]` and `ballplate rigs REPORT.json… --out FILE`: arguments, progress,
//! the plots and printing around `ballplate_lab::compare`.

use crate::parallel::LazyProgress;
use crate::{Failure, interrupt, output};
use ballplate_lab::compare::{
    CompareInput, CompareOptions, Comparison, MakeRigs, compare, compare_merged, compare_shard,
    make_rigs, report,
};
use ballplate_lab::sweep::journal::this_build;
use std::path::{Path, PathBuf};

/// Which part of the comparison this process does.
pub enum Part<'a> {
    /// Every run, then the verdicts.
    Whole,
    /// The runs of shard (I, N) only, kept for a merge.
    Shard((usize, usize)),
    /// No run: the shards in these folders joined, then the verdicts.
    Merge(&'a [PathBuf]),
}

pub fn run(input: CompareInput<'_>, part: Part<'_>, json: bool) -> Result<(), Failure> {
    let progress = LazyProgress::new("runs");
    let on_done = |n: usize, total: usize| progress.done(n, total);
    let notice = |line: &str| eprintln!("compare: {line}");
    let options = CompareOptions {
        input,
        stop: Some(&interrupt::STOP),
        build: this_build(),
        progress: &on_done,
        notice: &notice,
    };
    let c = match part {
        Part::Whole => compare(&options),
        Part::Merge(dirs) => compare_merged(&options, dirs),
        Part::Shard(shard) => {
            let done = compare_shard(&options, shard);
            progress.finish();
            let done = done.map_err(Failure::from)?;
            println!(
                "shard {}/{}: {} of the {} runs in {}; join the shards with the same command and --merge DIR…",
                shard.0,
                shard.1,
                done.runs,
                done.total,
                done.file.display()
            );
            return Ok(());
        }
    };
    progress.finish();
    let c = c.map_err(Failure::from)?;
    let plots = plots(&c, input.out)?;
    if json {
        let text = std::fs::read_to_string(&c.files[0])
            .map_err(|e| Failure::other(format!("{}: {e}", c.files[0].display())))?;
        print!("{text}");
    } else {
        print!("{}", report::table(&c));
        let worst = c.files.len().saturating_sub(2);
        println!(
            "\n{} runs; written to {}: compare.json, runs.csv, {worst} worst rigs' plant files (worst_lawA_vs_lawB.toml), {} pictures (compare_lawA_vs_lawB.png)",
            c.rows.len(),
            input.out.display(),
            plots.len()
        );
    }
    Ok(())
}

/// Every pair's picture (`ballplate_plot::plot_comparison`).
fn plots(c: &Comparison, out: &Path) -> Result<Vec<PathBuf>, Failure> {
    ballplate_plot::plot_comparison(c, out).map_err(|e| match e {
        ballplate_plot::PlotError::Input(m) => Failure::input(m),
        ballplate_plot::PlotError::Write(m) => Failure::other(m),
    })
}

/// `ballplate rigs`: the set the reports imply, written to `out`, the rule's table printed.
pub fn rigs(o: &MakeRigs, out: &Path) -> Result<(), Failure> {
    output::ready_file(out)?;
    let selection = make_rigs(o, ballplate_lab::files::folder_of(out)).map_err(Failure::from)?;
    let reports: Vec<String> = o.reports.iter().map(|p| p.display().to_string()).collect();
    let seeds: Vec<String> = o.seeds.iter().map(ToString::to_string).collect();
    let command = format!(
        "ballplate rigs {} --rule {} --draws {} --seeds {} --seed {} --out {}",
        reports.join(" "),
        o.rule.name(),
        o.draws,
        seeds.join(","),
        o.seed,
        out.display()
    );
    let text = selection.to_file(&command).map_err(Failure::from)?;
    output::write_atomically(out, text.as_bytes())?;
    for s in &selection.scores {
        println!("{}", s.line());
    }
    let rigs: usize = selection.set.models.iter().map(|m| m.draws.len()).sum();
    println!(
        "{} models, {rigs} rigs × {} seeds written to {}",
        selection.set.models.len(),
        o.seeds.len(),
        out.display()
    );
    Ok(())
}
