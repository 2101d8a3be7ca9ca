//! `ballplate run <scene.toml> [--set KEY=VALUE]... [--rrd FILE] [--csv FILE] [--seed N]
//! [--rate control|physics] [--json] [--pil]` and `ballplate check <scene.toml> [--set KEY=VALUE]...`.

use crate::output::ready_file;
use crate::{Failure, interrupt};
use ballplate_lab::overrides::{Override, load_scene};
use ballplate_lab::{Backend, End, RunOptions, RunResult, Scene};
use ballplate_record::{Geometry, RunMeta, write_csv, write_rrd_with_steps};
use serde_json::{Value, json};
use std::path::Path;

pub fn check(path: &Path, overrides: &[Override]) -> Result<(), Failure> {
    let scene = load_scene(path, overrides).map_err(|e| Failure::input(e.0))?;
    // A scene is only good if its controller can be designed too.
    ballplate_lab::controller::plan(&scene)
        .map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
    println!(
        "{}: ok ({}, {} s)",
        path.display(),
        scene.controller.preset,
        scene.duration_s
    );
    Ok(())
}

/// What `run` writes: the recording (at the control or the physics rate) and the table.
pub struct Outputs<'a> {
    pub rrd: Option<&'a Path>,
    pub csv: Option<&'a Path>,
    pub physics_rate: bool,
}

pub fn run(
    path: &Path,
    overrides: &[Override],
    outputs: &Outputs<'_>,
    seed: Option<u64>,
    json: bool,
    pil: bool,
) -> Result<(), Failure> {
    let scene = load_scene(path, overrides).map_err(|e| Failure::input(e.0))?;
    // An output that cannot be written is refused before the physics, not after it.
    let files: Vec<&Path> = [outputs.rrd, outputs.csv].into_iter().flatten().collect();
    for f in &files {
        ready_file(f)?;
    }
    let options = RunOptions {
        physics_rate: outputs.physics_rate,
        stop: Some(&interrupt::STOP),
    };
    let result = if pil {
        let elf = ballplate_lab::pil::default_elf();
        ballplate_lab::run_with(&scene, seed, Backend::Pil { elf: &elf }, options).map_err(|e| {
            // Ctrl-C on a terminal reaches QEMU too, which then ends the run with an error.
            if interrupt::requested() {
                interrupted(path, None, &files)
            } else {
                Failure::other(format!("{} --pil: {e}", path.display()))
            }
        })?
    } else {
        ballplate_lab::run_with(&scene, seed, Backend::Sil, options)
            .map_err(|e| Failure::input(format!("{}: {e}", path.display())))?
    };
    // A run cut short is not written: its files would look like a whole run's. A run that
    // ended before the stop is kept as usual.
    if result.end == End::Interrupted {
        let at = format!("{:.2} s of {} s", result.duration_s, scene.duration_s);
        return Err(interrupted(path, Some(&at), &files));
    }
    write_outputs(&scene, &result, outputs.rrd, outputs.csv)?;
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&run_json(&result)).unwrap_or_default()
        );
    } else {
        print_summary(&result);
    }
    Ok(())
}

/// The one line of a run stopped at `at` (simulated time), naming the files not written.
fn interrupted(path: &Path, at: Option<&str>, files: &[&Path]) -> Failure {
    let mut m = format!("{} stopped", path.display());
    if let Some(at) = at {
        m.push_str(&format!(" at {at}"));
    }
    if !files.is_empty() {
        let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
        m.push_str(&format!("; not written: {}", names.join(", ")));
    }
    interrupt::failure(m)
}

/// Writes the recording and the table of a run, if asked for.
pub fn write_outputs(
    scene: &Scene,
    result: &RunResult,
    rrd: Option<&Path>,
    csv: Option<&Path>,
) -> Result<(), Failure> {
    if let Some(p) = rrd {
        let meta = RunMeta {
            scene_name: result.scene.clone(),
            controller: result.controller.clone(),
            seed: result.seed,
            scene_toml: scene.to_toml().map_err(|e| Failure::other(e.0))?,
            geometry: geometry(scene),
        };
        write_rrd_with_steps(p, &meta, &result.trace, &result.steps)
            .map_err(|e| Failure::other(e.to_string()))?;
    }
    if let Some(p) = csv {
        write_csv(p, &result.trace).map_err(|e| Failure::other(e.to_string()))?;
    }
    Ok(())
}

fn geometry(scene: &Scene) -> Geometry {
    let p = &scene.plant;
    Geometry {
        plate_size_m: [p.plate.width_m, p.plate.height_m],
        plate_thickness_m: p.plate.thickness_m,
        ball_radius_m: p.ball.radius_m(),
        arm_length_m: p.linkage.arm_m,
        rod_attach_m: [p.linkage.rod_x_m, p.linkage.rod_y_m],
        ..Geometry::default()
    }
}

/// The `run --json` object (DESIGN.md's contract, plus the rest of the metrics).
pub fn run_json(r: &RunResult) -> Value {
    let m = &r.metrics;
    json!({
        "scene": r.scene,
        "controller": r.controller,
        "seed": r.seed,
        "end": r.end.as_str(),
        "duration_s": r.duration_s,
        "ise": m.ise,
        "settling_s": m.settling_s,
        "settling_each_s": m.settling_each_s,
        "overshoot_pct": m.overshoot_pct,
        "steady_error_mm": m.steady_error_mm,
        "stalls": m.stalls,
        "stalled_s": m.stalled_s,
        "panel_dropouts": m.panel_dropouts,
        "rejected_samples": m.rejected_samples,
        "control_effort_deg": m.control_effort_deg,
        "envelope_ratio": m.envelope_ratio,
        "physics_steps": r.physics_steps,
        "wall_s": r.wall_s,
    })
}

fn fmt_settling(s: Option<ballplate_lab::metrics::Settling>, changes: usize) -> String {
    match s {
        _ if changes == 0 => "no set-point steps".into(),
        Some(s) => format!(
            "avg {:.2} s, max {:.2} s over {changes} steps",
            s.avg, s.max
        ),
        None => "never settles".into(),
    }
}

fn print_summary(r: &RunResult) {
    let m = &r.metrics;
    println!(
        "{} ({}), seed {}: {} after {:.2} s",
        r.scene,
        r.controller,
        r.seed,
        r.end.as_str(),
        r.duration_s
    );
    println!(
        "  ISE [cm² per sample]  x {:.1}  y {:.1}  sum {:.1}",
        m.ise.x,
        m.ise.y,
        m.ise.x + m.ise.y
    );
    println!(
        "  settling x: {}",
        fmt_settling(m.settling_s.x, m.settling_each_s.x.len())
    );
    println!(
        "  settling y: {}",
        fmt_settling(m.settling_s.y, m.settling_each_s.y.len())
    );
    println!(
        "  overshoot  x {:.1} %  y {:.1} %",
        m.overshoot_pct.x, m.overshoot_pct.y
    );
    println!(
        "  steady-state error  x {:.2} mm  y {:.2} mm",
        m.steady_error_mm.x, m.steady_error_mm.y
    );
    println!(
        "  stalls {} ({:.1} s), panel dropouts {}, rejected samples {}",
        m.stalls, m.stalled_s, m.panel_dropouts, m.rejected_samples
    );
    println!(
        "  {} physics steps in {:.2} s wall ({:.0}× real time)",
        r.physics_steps,
        r.wall_s,
        r.duration_s / r.wall_s.max(1e-9)
    );
}
