//! Your own control law compared with the paper's over the plausible rigs: the cascade and
//! the LQI of this crate, through `ballplate_lab::compare::OwnLaw` (a name and a function that
//! flies one run), beside presets named as `ballplate compare` names them.
//!
//! ```sh
//! cargo run --release --example compare_own_law -- scenes/paper/fig05_mpc3.toml \
//!     --law cascade --law mpc3 --rigs scenes/rigs/plausible.toml --out out/compare_cascade
//! ```
//!
//! Writes what `ballplate compare` writes (`compare.json`, `runs.csv`, the worst rigs' plant
//! files) and prints its table. Copy this file and add your law to `own_law`.

use ballplate_control::{ControlLoop, Controller};
use ballplate_lab::compare::{CompareInput, CompareOptions, OwnLaw, compare, report};
use ballplate_lab::controller::{design_options, loop_settings};
use ballplate_lab::sweep::journal::this_build;
use ballplate_lab::{RunResult, Scene, Twin, drive};
use ballplate_lqi::Lqi;
use ballplate_lqi::cascade::Cascade;
use ballplate_lqi::design::{WEIGHTS, design_lqi};
use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;

/// Compares laws (this crate's `cascade` and `lqi`, or any `ballplate compare` law) over a
/// plausible-rig set.
#[derive(Parser)]
struct Args {
    /// The scene file (TOML).
    scene: PathBuf,
    /// A law: `cascade`, `lqi`, or a law as `ballplate compare --law` takes it (at least two).
    #[arg(long = "law", required = true)]
    laws: Vec<String>,
    /// The plausible-rig set.
    #[arg(long, default_value = "scenes/rigs/plausible.toml")]
    rigs: PathBuf,
    /// Journal, compare.json, runs.csv and the worst rigs' plant files.
    #[arg(long, default_value = "out/compare_own")]
    out: PathBuf,
    /// Replace one scene key of every run, KEY=VALUE (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

/// One run of this crate's law `name` on `scene` (the rig's plant and the `--set` keys
/// applied) with the panel seed `seed`, in the scene's loop.
fn own_law(name: &str, scene: &Scene, seed: u64) -> Result<RunResult, String> {
    let mut controller: Box<dyn Controller> = match name {
        "cascade" => Box::new(ControlLoop::with_law(
            loop_settings(scene)?,
            Cascade { k_p: 2.0, k_v: 2.5 },
        )),
        _ => {
            let lqi = design_lqi(&design_options(scene), &WEIGHTS).map_err(|e| e.to_string())?;
            Box::new(Lqi::new(&lqi.loop_config, lqi.gains))
        }
    };
    let mut twin = Twin::new(scene, Some(seed))?;
    twin.set_controller_name(name);
    drive(&mut twin, controller.as_mut(), None)
}

fn main() -> ExitCode {
    let args = Args::parse();
    let mut sets = Vec::new();
    for s in &args.set {
        match ballplate_lab::overrides::parse(s) {
            Ok(o) => sets.push(o),
            Err(e) => {
                eprintln!("--set {e}");
                return ExitCode::from(2);
            }
        }
    }
    let cascade = |s: &Scene, seed: u64| own_law("cascade", s, seed);
    let lqi = |s: &Scene, seed: u64| own_law("lqi", s, seed);
    let own = [
        OwnLaw {
            name: "cascade",
            run: &cascade,
        },
        OwnLaw {
            name: "lqi",
            run: &lqi,
        },
    ];
    let result = compare(&CompareOptions {
        input: CompareInput {
            scene: &args.scene,
            laws: &args.laws,
            rigs: &args.rigs,
            sets: &sets,
            out: &args.out,
            jobs: None,
            own_laws: &own,
            pil: None,
        },
        stop: None,
        build: this_build(),
        progress: &|_, _| {},
        notice: &|line| eprintln!("compare: {line}"),
    });
    match result {
        Ok(c) => {
            print!("{}", report::table(&c));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{}", e.message);
            ExitCode::from(if e.kind == ballplate_lab::ErrorKind::Input {
                2
            } else {
                1
            })
        }
    }
}
