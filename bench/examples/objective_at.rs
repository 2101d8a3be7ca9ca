//! The calibration objective at given plants, seed by seed (not run in CI).
//!
//! Evaluates `FILE`'s objective, on its `[objective] seeds` (or `SEEDS`) common panel-noise
//! seeds, at the values each plant file gives the fitted keys, and prints one Markdown row per
//! plant: J per seed, the mean, and the mean paired difference to the first plant with its
//! standard error. Compares two fits on the same noise.
//!
//! ```sh
//! cargo run --release --example objective_at -- FILE SEEDS PLANT.toml [PLANT.toml ...]
//! ```

use ballplate_calibrate::{self as calibrate, Calibration};
use ballplate_lab::overrides;
use rayon::prelude::*;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let fail = |m: String| -> ! {
        eprintln!("objective_at: {m}");
        std::process::exit(2)
    };
    if args.len() < 3 {
        fail("usage: objective_at FILE SEEDS PLANT.toml [PLANT.toml ...]".into());
    }
    let mut cal = Calibration::load(Path::new(&args[0]), &[]).unwrap_or_else(|e| fail(e.0));
    cal.seeds = args[1]
        .parse()
        .unwrap_or_else(|_| fail(format!("SEEDS: not a count: {}", args[1])));
    let plants: Vec<Vec<f64>> = args[2..]
        .iter()
        .map(|p| {
            let o = overrides::load_plant_file(Path::new(p)).unwrap_or_else(|e| fail(e.0));
            calibrate::values_in(&cal, &o).unwrap_or_else(|e| fail(format!("{p}: {e}")))
        })
        .collect();
    let per_seed: Vec<Vec<f64>> = plants
        .par_iter()
        .map(|x| {
            calibrate::objective::evaluate(&cal, x)
                .unwrap_or_else(|e| fail(e))
                .per_seed
        })
        .collect();
    println!("| plant | J per seed | mean | paired difference to the first (standard error) |");
    println!("|---|---|---|---|");
    let k = cal.seeds as f64;
    for (p, j) in args[2..].iter().zip(&per_seed) {
        let mean = j.iter().sum::<f64>() / k;
        let d: Vec<f64> = j.iter().zip(&per_seed[0]).map(|(a, b)| a - b).collect();
        let dm = d.iter().sum::<f64>() / k;
        let se = (d.iter().map(|x| (x - dm).powi(2)).sum::<f64>() / (k - 1.0).max(1.0) / k).sqrt();
        let seeds: Vec<String> = j.iter().map(|v| format!("{v:.4}")).collect();
        println!(
            "| `{p}` | {} | {mean:.4} | {dm:+.4} ({se:.4}) |",
            seeds.join(" ")
        );
    }
}
