//! The LQI beside LQR2 over a sweep file's grid (`scenes/studies/sweeps/lqi_lean.toml`: the
//! lean of the plate): every point run with both controllers, in parallel, into a table
//! (`lqi_lean.csv`, the columns of a sweep table with the controller as one more grid key)
//! and a plot of the steady-state error on y against the lean (`lqi_lean_steady_error.png`).
//!
//! ```sh
//! cargo run --release --example lean_sweep -- scenes/studies/sweeps/lqi_lean.toml \
//!     --out scenes/studies/figures
//! ```

use ballplate_lab::controller::design_options;
use ballplate_lab::sweep::{SweepPoint, load};
use ballplate_lab::{RunResult, Twin, drive, run};
use ballplate_lqi::Lqi;
use ballplate_lqi::design::{WEIGHTS, design_lqi};
use ballplate_plot::{SweepPlot, plot_sweep};
use clap::Parser;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

/// Runs the LQI and LQR2 over a sweep file's grid.
#[derive(Parser)]
struct Args {
    /// The sweep file (TOML); its base scene's preset is the comparison (LQR2).
    sweep: PathBuf,
    /// The folder for the table and the plot.
    #[arg(long, default_value = ".")]
    out: PathBuf,
}

fn main() -> ExitCode {
    let args = Args::parse();
    match sweep(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{e}");
            ExitCode::from(2)
        }
    }
}

/// One point with one controller.
fn run_point(point: &SweepPoint, lqi: bool) -> Result<RunResult, String> {
    if !lqi {
        return run(&point.scene, Some(point.seed));
    }
    let d = design_lqi(&design_options(&point.scene), &WEIGHTS).map_err(|e| e.to_string())?;
    let mut controller = Lqi::new(&d.loop_config, d.gains);
    let mut twin = Twin::new(&point.scene, Some(point.seed))?;
    twin.set_controller_name("lqi");
    drive(&mut twin, &mut controller, None)
}

fn sweep(args: &Args) -> Result<(), String> {
    let points = load(&args.sweep, (0, 1), &[]).map_err(|e| e.0)?;
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let jobs: Vec<(&SweepPoint, bool)> = points
        .iter()
        .flat_map(|p| [(p, false), (p, true)])
        .collect();
    let results: Vec<RunResult> = jobs
        .par_iter()
        .map(|(p, lqi)| run_point(p, *lqi))
        .collect::<Result<_, _>>()?;

    let keys: Vec<&str> = points[0].values.iter().map(|(k, _)| k.as_str()).collect();
    let mut csv = format!(
        "index,controller,{},seed,end,steady_error_x_mm,steady_error_y_mm,ise_x,ise_y\n",
        keys.join(",")
    );
    for (i, ((p, _), r)) in jobs.iter().zip(&results).enumerate() {
        let values: Vec<&str> = p.values.iter().map(|(_, v)| v.as_str()).collect();
        let m = &r.metrics;
        let _ = writeln!(
            csv,
            "{i},{},{},{},{},{:.4},{:.4},{:.2},{:.2}",
            r.controller,
            values.join(","),
            p.seed,
            r.end.as_str(),
            m.steady_error_mm.x,
            m.steady_error_mm.y,
            m.ise.x,
            m.ise.y
        );
    }
    let table = args.out.join("lqi_lean.csv");
    std::fs::write(&table, &csv).map_err(|e| format!("{}: {e}", table.display()))?;
    print!("{csv}");
    let png = args.out.join("lqi_lean_steady_error.png");
    plot_sweep(&SweepPlot {
        csv: &table,
        x: keys.first().copied().unwrap_or("controller"),
        y: None,
        metric: "steady_error_y_mm",
        per_seed: false,
        out: &png,
    })
    .map_err(|e| e.to_string())?;
    eprintln!("wrote {} and {}", table.display(), png.display());
    Ok(())
}
