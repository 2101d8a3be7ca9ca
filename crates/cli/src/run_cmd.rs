//! `ballplate run <scene.toml> [--set KEY=VALUE]... [--rrd FILE] [--csv FILE] [--seed N]
//! [--rate control|physics] [--json] [--pil] [--connect [URL] | --serve [--port P]
//! [--web-viewer-port P] [--bind ADDR]]` and `ballplate check <scene.toml> [--set KEY=VALUE]...`.

use crate::output::ready_file;
use crate::{Failure, interrupt};
use ballplate_lab::overrides::{Override, load_scene};
use ballplate_lab::{Backend, End, RunOptions, RunResult, Scene};
use ballplate_record::{Live, Watched};
use serde_json::Value;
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

/// What `run` writes: the recording (at the control or the physics rate) and the table, and
/// the viewer it streams the recording to.
pub struct Outputs<'a> {
    pub rrd: Option<&'a Path>,
    pub csv: Option<&'a Path>,
    pub physics_rate: bool,
    pub live: Option<Live>,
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
    // So is a viewer that is not there, or a port already taken.
    if let Some(live) = &outputs.live {
        ballplate_record::live::probe(live).map_err(|e| Failure::input(e.message))?;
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
    let watched = match &outputs.live {
        Some(live) => Some(
            ballplate_record::write_run_files_live(&scene, &result, outputs.rrd, outputs.csv, live)
                .map_err(record_failure)?,
        ),
        None => {
            write_outputs(&scene, &result, outputs.rrd, outputs.csv)?;
            None
        }
    };
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&run_json(&result)).unwrap_or_default()
        );
    } else {
        print_summary(&result);
    }
    if let (Some(Live::Serve { .. }), Some(watched)) = (&outputs.live, watched) {
        serve_until_stopped(&watched);
    }
    Ok(())
}

/// Keeps the servers of `--serve` up until SIGINT or SIGTERM; the run and its files are
/// complete by then, so the stop is the normal end (exit 0).
fn serve_until_stopped(watched: &Watched) {
    eprintln!(
        "ballplate: serving the run: web viewer at {}, gRPC at {}; Ctrl-C to stop",
        watched.web_page().unwrap_or("-"),
        watched.grpc_url()
    );
    while !interrupt::requested() {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    eprintln!("ballplate: stopped serving");
}

/// A recording's failure as an exit code: a viewer's refusal is bad input (2), the rest 1.
fn record_failure(e: ballplate_record::RecordError) -> Failure {
    if e.is_input() {
        Failure::input(e.to_string())
    } else {
        Failure::other(e.to_string())
    }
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
    ballplate_record::write_run_files(scene, result, rrd, csv)
        .map_err(|e| Failure::other(e.to_string()))
}

/// The `run --json` object (DESIGN.md's contract, plus the rest of the metrics).
pub fn run_json(r: &RunResult) -> Value {
    r.to_json()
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
