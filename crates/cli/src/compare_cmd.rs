//! `ballplate compare <scene.toml> --law L --law L2 … [--rigs FILE] [--out DIR] [--jobs N]
//! [--set K=V] [--json]` and `ballplate rigs REPORT.json… --out FILE`: arguments, progress,
//! the plots and printing around `ballplate_lab::compare`.

use crate::parallel::LazyProgress;
use crate::{Failure, interrupt, output};
use ballplate_lab::compare::write::worst_name;
use ballplate_lab::compare::{
    CompareInput, CompareOptions, Comparison, MakeRigs, compare, make_rigs, report,
};
use ballplate_lab::sweep::journal::this_build;
use std::path::{Path, PathBuf};

pub fn run(input: CompareInput<'_>, json: bool) -> Result<(), Failure> {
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
    let c = compare(&options);
    progress.finish();
    let c = c.map_err(Failure::from)?;
    let plots = plots(&c, input.out)?;
    if json {
        let text = std::fs::read_to_string(&c.files[0])
            .map_err(|e| Failure::other(format!("{}: {e}", c.files[0].display())))?;
        print!("{text}");
    } else {
        print!("{}", report::table(&c));
        println!(
            "\n{} runs; written: {}",
            c.rows.len(),
            c.files
                .iter()
                .chain(&plots)
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}

/// One picture per pair (A < B): A's ISE against B's on every case both complete.
fn plots(c: &Comparison, out: &Path) -> Result<Vec<PathBuf>, Failure> {
    let mut files = Vec::new();
    for v in c.verdicts.iter().filter(|v| v.a < v.b) {
        let points: Vec<(f64, f64)> = v
            .cases
            .iter()
            .enumerate()
            .filter_map(|(i, case)| {
                let s = i % c.seeds.len();
                Some((
                    c.row(v.a, case.rig, s).ise_sum()?,
                    c.row(v.b, case.rig, s).ise_sum()?,
                ))
            })
            .collect();
        if points.is_empty() {
            continue;
        }
        let name = worst_name(v)
            .replace("worst_", "compare_")
            .replace(".toml", ".png");
        let path = out.join(name);
        let (sa, sb) = (&c.laws[v.a].spec, &c.laws[v.b].spec);
        let title = format!("{sa} against {sb} over {} rigs", c.rigs.len());
        ballplate_plot::plot_pair(&ballplate_plot::PairPlot {
            title: &title,
            a: sa,
            b: sb,
            points: &points,
            out: &path,
        })
        .map_err(|e| match e {
            ballplate_plot::PlotError::Input(m) => Failure::input(m),
            ballplate_plot::PlotError::Write(m) => Failure::other(m),
        })?;
        files.push(path);
    }
    Ok(files)
}

/// `ballplate rigs`: the set the reports imply, written to `out`, the rule's table printed.
pub fn rigs(o: &MakeRigs, out: &Path) -> Result<(), Failure> {
    output::ready_file(out)?;
    let selection = make_rigs(o, ballplate_lab::files::folder_of(out)).map_err(Failure::from)?;
    let reports: Vec<String> = o.reports.iter().map(|p| p.display().to_string()).collect();
    let seeds: Vec<String> = o.seeds.iter().map(ToString::to_string).collect();
    let command = format!(
        "ballplate rigs {} --draws {} --seeds {} --seed {} --out {}",
        reports.join(" "),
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
