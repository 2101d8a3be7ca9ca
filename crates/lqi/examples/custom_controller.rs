//! Your own control law on the twin: a law of this crate (the LQI, or the cascade) in the
//! paper's loop, on a scene's plant, set-points, faults and seed, recorded and measured exactly
//! as `ballplate run` records and measures the presets.
//!
//! ```sh
//! cargo run --release --example custom_controller -- scenes/paper/fig11_lqr2.toml \
//!     --set 'plant.plate.level_error_rad[1]=0.002' --json
//! cargo run --release --example custom_controller -- scenes/paper/fig05_mpc3.toml --law cascade
//! cargo run --release --example custom_controller -- scenes/paper/fig05_mpc3.toml --law mpc_qp \
//!     --set constraints.u_max_deg=5
//! ```
//!
//! Copy this file and swap the law for your own [`ballplate_control::ControlLaw`].

use ballplate_control::controllers::constrained_mpc::ConstrainedMpc;
use ballplate_control::{ControlLoop, Controller};
use ballplate_design::{Preset, constrained_mpc, design};
use ballplate_lab::controller::{design_options, loop_settings};
use ballplate_lab::overrides::{self, load_plant_file, load_scene};
use ballplate_lab::{Twin, drive};
use ballplate_lqi::Lqi;
use ballplate_lqi::cascade::Cascade;
use ballplate_lqi::design::{WEIGHTS, design_lqi};
use ballplate_record::{folder_of, probe_folder, write_run_files};
use clap::Parser;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Runs an example control law on a scene.
#[derive(Parser)]
struct Args {
    /// The scene file (TOML).
    scene: PathBuf,
    /// The law: `lqi` (LQR with integral action, designed for the scene's plant), `cascade`
    /// (v_ref = −2 (x − x_sp), u = −2.5 (ẋ − v_ref) per axis) or `mpc_qp` (the scene's MPC
    /// preset with its limits imposed on every move of the horizon, a QP solved each period).
    #[arg(long, default_value = "lqi", value_parser = ["lqi", "cascade", "mpc_qp"])]
    law: String,
    /// Replace one scene key, KEY=VALUE (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// A plant fragment (plant.* keys), applied before --set.
    #[arg(long)]
    plant: Option<PathBuf>,
    /// Seed of the panel noise and faults (default: the scene's).
    #[arg(long)]
    seed: Option<u64>,
    /// Print the run's metrics as the JSON object of `ballplate run --json`.
    #[arg(long)]
    json: bool,
    /// Write the Rerun recording here.
    #[arg(long)]
    rrd: Option<PathBuf>,
    /// Write the run's table here.
    #[arg(long)]
    csv: Option<PathBuf>,
}

/// Exit code 2 and one line: bad input. Exit code 1: anything else.
fn bad(message: impl ToString) -> (u8, String) {
    (2, message.to_string())
}

fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(a) => a,
        Err(e) if !e.use_stderr() => e.exit(), // --help
        // clap's message is several lines; its first says what was wrong.
        Err(e) => return fail(bad(e.to_string().lines().next().unwrap_or("bad arguments"))),
    };
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(e),
    }
}

fn fail((code, message): (u8, String)) -> ExitCode {
    eprintln!("{message}");
    ExitCode::from(code)
}

fn run(args: &Args) -> Result<(), (u8, String)> {
    // The scene as `ballplate run` reads it: --plant first, then every --set.
    let mut set = match &args.plant {
        Some(p) => load_plant_file(p).map_err(bad)?,
        None => Vec::new(),
    };
    for s in &args.set {
        set.push(overrides::parse(s).map_err(|e| bad(format!("--set {e}")))?);
    }
    let scene = load_scene(&args.scene, &set).map_err(bad)?;
    // Refuse an output place that cannot take the file before any physics runs.
    for out in [&args.rrd, &args.csv].into_iter().flatten() {
        writable(out)?;
    }

    // The law in the paper's loop, with the scene's filters, Kalman gain, limits and PWM.
    let in_scene = |e: String| bad(format!("{}: {e}", args.scene.display()));
    let mut controller: Box<dyn Controller> = match args.law.as_str() {
        "cascade" => Box::new(ControlLoop::with_law(
            loop_settings(&scene).map_err(in_scene)?,
            Cascade { k_p: 2.0, k_v: 2.5 },
        )),
        "mpc_qp" => {
            let preset = Preset::from_name(&scene.controller.preset)
                .map_err(|e| in_scene(format!("controller.preset: {e}")))?;
            let gains = design(preset, &design_options(&scene))
                .and_then(|d| constrained_mpc(&d))
                .map_err(|e| in_scene(format!("controller.preset: {e}")))?;
            Box::new(ControlLoop::with_law(
                loop_settings(&scene).map_err(in_scene)?,
                ConstrainedMpc::new(gains),
            ))
        }
        // Designed from the scene's own plant (linkage, T_s).
        _ => {
            let lqi = design_lqi(&design_options(&scene), &WEIGHTS)
                .map_err(|e| in_scene(e.to_string()))?;
            Box::new(Lqi::new(&lqi.loop_config, lqi.gains))
        }
    };

    let mut twin = Twin::new(&scene, args.seed).map_err(bad)?;
    twin.set_controller_name(&args.law);
    if args.rrd.is_some() {
        twin.record_physics_steps();
    }
    let result = drive(&mut twin, controller.as_mut(), None).map_err(|e| (1, e))?;
    write_run_files(&scene, &result, args.rrd.as_deref(), args.csv.as_deref())
        .map_err(|e| (1, e.to_string()))?;

    if args.json {
        println!("{}", result.to_json());
    } else {
        let m = &result.metrics;
        println!(
            "{} with {}: {} after {:.2} s",
            result.scene,
            args.law,
            result.end.as_str(),
            result.duration_s
        );
        println!("ISE x {:.1}  y {:.1}", m.ise.x, m.ise.y);
        println!(
            "steady-state error x {:.2} mm  y {:.2} mm",
            m.steady_error_mm.x, m.steady_error_mm.y
        );
    }
    Ok(())
}

fn writable(path: &Path) -> Result<(), (u8, String)> {
    if path.is_dir() {
        return Err(bad(format!("{}: is a folder, not a file", path.display())));
    }
    probe_folder(folder_of(path)).map_err(|e| {
        bad(format!(
            "{}: cannot write the file there: {e}",
            path.display()
        ))
    })
}
