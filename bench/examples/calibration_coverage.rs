//! Coverage study of the calibration's 90 % intervals (not run in CI).
//!
//! Each synthetic rig is Figure 5's MPC3 scene cut to 20 s on a plant whose servo lag and
//! rolling resistance are drawn at random within the calibration's bounds, recorded on a
//! panel-noise seed of its own (never one of the fit's). `calibrate` fits the two values from
//! that one recorded run with the noise-aware objective; the study counts how often each
//! parameter's interval holds the truth, and whether each value is within 10 % of its range
//! of the truth or has a wide interval (at least 20 % of the range).
//!
//! ```sh
//! cargo run --release --example calibration_coverage -- [RIGS] [SEED] [SEARCH_DT_S]
//! ```
//!
//! Default 20 rigs, seed 1, the search on the scenes' own twin; `SEARCH_DT_S` (e.g. 0.005)
//! has the search judge its candidates on a cheaper twin of that physics step and one solver
//! iteration (`[optimiser.search_twin]`), the intervals staying on the scenes' own.
//!
//! Prints one Markdown row per (rig, parameter) and the summary (`bench/README.md`).

use ballplate_calibrate::{self as calibrate, Calibration};
use ballplate_lab::overrides::{self, Override};
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use std::time::Instant;

/// (key, min, max): the bounds of `scenes/calibration/paper_tables.toml`.
const PARAMS: [(&str, f64, f64); 2] = [
    ("plant.servo.lag_s", 0.0, 0.08),
    ("plant.ball.rolling_resistance", 0.0002, 0.003),
];

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let rigs: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(20);
    let seed: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(1);
    let search_twin = match args.get(2) {
        Some(dt) => {
            let dt: f64 = dt.parse().expect("SEARCH_DT_S: a physics step in seconds");
            format!("[optimiser.search_twin]\ndt_s = {dt}\nsolver_iterations = 1\n")
        }
        None => String::new(),
    };
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let dir = std::env::temp_dir().join(format!("ballplate-coverage-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a scratch folder");
    let scene_path = dir.join("mpc3_20s.toml");
    let paper = std::fs::read_to_string(repo.join("scenes/paper/fig05_mpc3.toml"))
        .expect("scenes/paper/fig05_mpc3.toml");
    std::fs::write(&scene_path, format!("duration_s = 20.0\n{paper}")).expect("the scene");

    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut uniform = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    println!(
        "| rig | key | truth | fit | 90 % interval | width | holds the truth | within 10 % or wide |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let (mut held, mut judged, mut useful) = (0, 0, 0);
    let start = Instant::now();
    for r in 0..rigs {
        let truth: Vec<f64> = PARAMS
            .iter()
            .map(|(_, lo, hi)| lo + uniform() * (hi - lo))
            .collect();
        let rig_seed = 10_000 + r as u64;
        let o: Vec<Override> = PARAMS
            .iter()
            .zip(&truth)
            .map(|((k, _, _), v)| Override {
                key: k.to_string(),
                value: toml::Value::Float(*v),
            })
            .collect();
        let scene = overrides::load_scene(&scene_path, &o).expect("the rig's scene");
        let rig = ballplate_lab::run(&scene, Some(rig_seed)).expect("the rig's run");
        let csv = dir.join(format!("rig{r}.csv"));
        ballplate_record::write_csv(&csv, &rig.trace).expect("the rig's log");
        let mut text = format!(
            "[objective]\nseeds = 4\n[optimiser]\nparticles = 12\niterations = 10\n{search_twin}"
        );
        for (k, lo, hi) in PARAMS {
            text += &format!("[[fit]]\nkey = \"{k}\"\nmin = {lo}\nmax = {hi}\n");
        }
        text += &format!(
            "[[trajectory]]\nscene = {:?}\ncsv = {:?}\n",
            scene_path.display().to_string(),
            csv.display().to_string()
        );
        let cal = Calibration::parse(&text, &dir.join("cal.toml"), &[]).expect("the calibration");
        let fit = calibrate::calibrate(&cal, seed, None, &|_| {}).expect("the fit");
        for (i, (key, lo, hi)) in PARAMS.iter().enumerate() {
            let iv = &fit.intervals[i];
            let inside = iv.lo - 1e-12 <= truth[i] && truth[i] <= iv.hi + 1e-12;
            let close = (fit.values[i] - truth[i]).abs() / (hi - lo) <= 0.1;
            let ok = inside && (close || iv.width >= 0.2);
            judged += 1;
            held += usize::from(inside);
            useful += usize::from(ok);
            println!(
                "| {r} | `{key}` | {:.5} | {:.5} | {:.5} … {:.5} | {:.0} % | {} | {} |",
                truth[i],
                fit.values[i],
                iv.lo,
                iv.hi,
                100.0 * iv.width,
                if inside { "yes" } else { "**no**" },
                if close || iv.width >= 0.2 {
                    "yes"
                } else {
                    "**no**"
                },
            );
        }
    }
    println!(
        "\n{held} of {judged} intervals hold the truth ({:.0} %); {useful} of {judged} also meet \
         'within 10 % or at least 20 % wide'; {rigs} rigs in {:.0} s",
        100.0 * held as f64 / judged.max(1) as f64,
        start.elapsed().as_secs_f64()
    );
}
