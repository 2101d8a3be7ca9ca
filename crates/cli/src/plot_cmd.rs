//! `ballplate plot RUN.csv... [-o FILE]` and `ballplate plot SWEEP.csv --x KEY [--y KEY]
//! --metric NAME [--per-seed] [-o FILE]`: pictures in PNG or SVG (by the extension).

use crate::Failure;
use ballplate_plot::{PlotError, SweepPlot, plot_runs, plot_sweep};
use std::path::{Path, PathBuf};

pub struct PlotArgs {
    pub csv: Vec<PathBuf>,
    pub out: Option<PathBuf>,
    pub x: Option<String>,
    pub y: Option<String>,
    pub metric: Option<String>,
    pub per_seed: bool,
}

fn failure(e: PlotError) -> Failure {
    match e {
        PlotError::Input(m) => Failure::input(m),
        PlotError::Write(m) => Failure::other(m),
    }
}

pub fn run(a: &PlotArgs) -> Result<(), Failure> {
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| a.csv[0].with_extension("png"));
    let sweep = a.x.is_some() || a.y.is_some() || a.metric.is_some() || a.per_seed;
    if sweep {
        let (Some(x), Some(metric)) = (&a.x, &a.metric) else {
            return Err(Failure::input(
                "plot: a sweep plot needs both --x KEY and --metric NAME",
            ));
        };
        if a.csv.len() != 1 {
            return Err(Failure::input(format!(
                "plot: a sweep plot reads one sweep table, got {} files",
                a.csv.len()
            )));
        }
        plot_sweep(&SweepPlot {
            csv: &a.csv[0],
            x,
            y: a.y.as_deref(),
            metric,
            per_seed: a.per_seed,
            out: &out,
        })
        .map_err(failure)?;
    } else {
        let csvs: Vec<&Path> = a.csv.iter().map(PathBuf::as_path).collect();
        plot_runs(&csvs, &out).map_err(failure)?;
    }
    println!("{}", out.display());
    Ok(())
}
