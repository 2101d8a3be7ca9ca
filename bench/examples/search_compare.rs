//! The particle swarm against CMA-ES on one calibration file's objective (not run in CI).
//!
//! Runs each search alone (no intervals) from the same file, with the file's objective and
//! seeds, and prints the best objective found after every `STEP` evaluations: how soon each
//! search gets how low. The number of evaluations is what costs (each one runs every scene of
//! the file); both searches evaluate a generation in parallel.
//!
//! ```sh
//! cargo run --release --example search_compare -- FILE [SWARM_PARTICLES SWARM_ITERATIONS \
//!     CMAES_POPULATION CMAES_GENERATIONS SEED STEP]
//! ```

use ballplate_calibrate::{self as calibrate, Calibration, Method, Progress};
use std::sync::Mutex;
use std::time::Instant;

/// One search's outcome.
struct Searched {
    name: String,
    /// Best objective so far after each STEP evaluations.
    curve: Vec<f64>,
    values: Vec<f64>,
    wall_s: f64,
    evaluations: usize,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(file) = args.first() else {
        eprintln!("usage: search_compare FILE [SWARM_P SWARM_I CMAES_P CMAES_I SEED STEP]");
        std::process::exit(2);
    };
    let num = |i: usize, default: u64| -> u64 {
        args.get(i).and_then(|a| a.parse().ok()).unwrap_or(default)
    };
    let cal = Calibration::load(std::path::Path::new(file), &[]).unwrap_or_else(|e| {
        eprintln!("{}", e.0);
        std::process::exit(2);
    });
    let seed = num(5, 1);
    let step = num(6, 20) as usize;
    let mut rows: Vec<Searched> = Vec::new();
    for (method, particles, iterations) in [
        (Method::Swarm, num(1, 20), num(2, 24)),
        (Method::Cmaes, num(3, 10), num(4, 30)),
    ] {
        let mut c = cal.clone();
        c.method = method;
        c.particles = particles as usize;
        c.iterations = iterations;
        let trace: Mutex<Vec<(usize, f64)>> = Mutex::new(Vec::new());
        let start = Instant::now();
        let record = |p: Progress| {
            if let Ok(mut t) = trace.lock() {
                t.push((p.evaluations, p.best));
            }
        };
        let (values, best, evaluations) =
            calibrate::search(&c, seed, None, &record).expect("the search");
        let wall = start.elapsed().as_secs_f64();
        let mut t = trace.into_inner().unwrap_or_default();
        t.sort_by_key(|(e, _)| *e);
        // Best so far after each STEP evaluations.
        let mut curve = Vec::new();
        let mut best_so_far = f64::INFINITY;
        let mut next = step;
        for (e, b) in &t {
            best_so_far = best_so_far.min(*b);
            if *e >= next {
                curve.push(best_so_far);
                next += step;
            }
        }
        eprintln!(
            "{method:?}: {evaluations} evaluations, best {best:.4}, {wall:.0} s, values {values:?}"
        );
        rows.push(Searched {
            name: format!("{method:?}"),
            curve,
            values,
            wall_s: wall,
            evaluations,
        });
    }
    let longest = rows.iter().map(|r| r.curve.len()).max().unwrap_or(0);
    print!("| evaluations |");
    for r in &rows {
        print!(" {} |", r.name);
    }
    println!("\n|---|{}", "---|".repeat(rows.len()));
    for i in 0..longest {
        print!("| {} |", (i + 1) * step);
        for r in &rows {
            match r.curve.get(i) {
                Some(b) => print!(" {b:.4} |"),
                None => print!(" |"),
            }
        }
        println!();
    }
    for r in &rows {
        println!(
            "\n{}: {} evaluations in {:.0} s; fit {:?}",
            r.name, r.evaluations, r.wall_s, r.values
        );
    }
}
