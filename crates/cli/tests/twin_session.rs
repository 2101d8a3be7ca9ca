//! The steppable twin driven from outside, the way a user's program drives it: the scene's
//! preset loop (`ControlLoop`, the firmware's tick) built from the scene's design, ticked
//! through the `Controller` trait, its compare values sent with `Command::Compare`. The CSV
//! must be byte-identical and the metrics equal to `ballplate run` of the same scene and seed,
//! faults included.

mod common;

use ballplate_control::{ControlLoop, Controller};
use ballplate_lab::controller::plan;
use ballplate_lab::overrides::{load_scene, parse};
use ballplate_lab::session::{Command, Twin};
use common::{ballplate, repo, scratch};

/// Runs `scene` for 15 s from outside the library's loop; returns its CSV bytes and run JSON.
fn driven_from_outside(scene: &str, seed: u64) -> (Vec<u8>, String) {
    let overrides = [parse("duration_s=15").unwrap()];
    let scene = load_scene(&repo().join(scene), &overrides).unwrap();
    let mut twin = Twin::new(&scene, Some(seed)).unwrap();
    let mut control = ControlLoop::new(plan(&scene).unwrap().loop_config);
    while !twin.is_done() {
        let period = twin.period();
        if period.reset_controller {
            Controller::reset(&mut control);
        }
        let setpoint = period.setpoint.map(|v| v as f32);
        let out = Controller::tick(&mut control, period.raw, setpoint);
        twin.step(Command::Compare(out.compare), Some(&out));
    }
    let result = twin.result();
    let dir = scratch(&format!("outside-{}", result.scene));
    let csv = dir.join("run.csv");
    ballplate_record::write_csv(&csv, &result.trace).unwrap();
    let json = serde_json::to_string_pretty(&result.to_json()).unwrap();
    (std::fs::read(csv).unwrap(), json)
}

/// `ballplate run SCENE --seed SEED --csv … --json` for 15 s.
fn ballplate_run(scene: &str, seed: u64) -> (Vec<u8>, String) {
    let dir = scratch(&format!("run-{}", scene.replace('/', "_")));
    let csv = dir.join("run.csv");
    let out = ballplate(&[
        "run",
        scene,
        "--set",
        "duration_s=15",
        "--seed",
        &seed.to_string(),
        "--csv",
        csv.to_str().unwrap(),
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json = String::from_utf8(out.stdout).unwrap();
    (std::fs::read(csv).unwrap(), json)
}

/// The JSON text without its wall time (compared as text: parsing floats back is not exact).
fn without_wall(text: &str) -> String {
    text.trim_end()
        .lines()
        .filter(|l| !l.trim_start().starts_with("\"wall_s\""))
        .map(|l| l.trim_end_matches(','))
        .collect::<Vec<_>>()
        .join("\n")
}

fn same(scene: &str, seed: u64) {
    let (csv_a, json_a) = driven_from_outside(scene, seed);
    let (csv_b, json_b) = ballplate_run(scene, seed);
    assert!(csv_a == csv_b, "{scene}: the CSVs differ");
    assert_eq!(without_wall(&json_a), without_wall(&json_b), "{scene}");
}

#[test]
fn the_twin_driven_from_outside_equals_ballplate_run_for_mpc3_pid_and_lqr2() {
    same("scenes/paper/fig05_mpc3.toml", 4);
    same("scenes/paper/fig09_pid.toml", 0);
    same("scenes/paper/fig11_lqr2.toml", 7);
}

#[test]
fn the_twin_driven_from_outside_equals_ballplate_run_with_faults() {
    // A controller reset (the loop starts again mid-run), a panel fault and a servo fault.
    same("scenes/faults/mpc3_controller_reset.toml", 1);
    same("scenes/faults/pid_panel_nan_storm.toml", 2);
    same("scenes/faults/mpc3_servo_stuck.toml", 3);
}
