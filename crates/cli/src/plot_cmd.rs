//! `ballplate plot RUN.csv... [-o FILE]` and `ballplate plot SWEEP.csv --x KEY [--y KEY]
//! --metric NAME [--per-seed] [-o FILE]`: pictures in PNG or SVG (by the extension).

use crate::Failure;
use ballplate_plot::{PlotError, Series, SweepPlot, plot_runs, plot_series, plot_sweep};
use std::path::{Path, PathBuf};

pub struct PlotArgs {
    pub csv: Vec<PathBuf>,
    pub out: Option<PathBuf>,
    pub x: Option<String>,
    pub y: Option<String>,
    pub metric: Option<String>,
    pub per_seed: bool,
    pub entity: Vec<String>,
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
    // A picture that cannot be written is refused before anything is read or drawn.
    crate::output::ready_file(&out)?;
    if !a.entity.is_empty() {
        return plot_recording(a, &out);
    }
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

/// `plot REC.rrd --entity PATH...`: scalar entities of one recording against `sim_time`.
fn plot_recording(a: &PlotArgs, out: &Path) -> Result<(), Failure> {
    let [rrd] = a.csv.as_slice() else {
        return Err(Failure::input(format!(
            "plot --entity reads one recording, got {} files",
            a.csv.len()
        )));
    };
    let mut series = Vec::new();
    for entity in &a.entity {
        let points = ballplate_record::read_rrd_scalars(rrd, entity)
            .map_err(|e| Failure::input(e.to_string()))?;
        if points.is_empty() {
            return Err(Failure::input(format!(
                "{}: no scalar values at entity {entity:?} (a high-rate series needs `run --rate physics`)",
                rrd.display()
            )));
        }
        series.push(Series {
            name: entity.clone(),
            points,
        });
    }
    let title = rrd
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    plot_series(&title, &series, out).map_err(failure)?;
    println!("{}", out.display());
    Ok(())
}
