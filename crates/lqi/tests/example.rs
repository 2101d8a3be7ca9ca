//! The `custom_controller` example as a user runs it: `--json` prints the object of
//! `ballplate run --json`, and bad input is one line on stderr with exit code 2.
//!
//! Cargo builds a package's examples before its integration tests, into `examples/` beside
//! the tests' own `deps/` folder; the test runs that binary.

use std::path::PathBuf;
use std::process::{Command, Output};

fn example() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    // target/<profile>/deps/example-<hash> → target/<profile>/examples/custom_controller
    let profile = exe.parent().and_then(|d| d.parent()).unwrap();
    profile
        .join("examples")
        .join(format!("custom_controller{}", std::env::consts::EXE_SUFFIX))
}

fn run(args: &[&str]) -> Output {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let bin = example();
    assert!(bin.is_file(), "{} is not built", bin.display());
    Command::new(bin)
        .args(args)
        .current_dir(root)
        .output()
        .unwrap()
}

#[test]
fn json_has_the_keys_of_ballplate_run() {
    let out = run(&[
        "scenes/paper/fig11_lqr2.toml",
        "--set",
        "duration_s=12",
        "--seed",
        "3",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // The keys DESIGN.md's command-line contract gives `run --json`, and the same object as
    // the library's own `RunResult::to_json` (no key more, none less).
    for key in [
        "scene",
        "controller",
        "end",
        "duration_s",
        "ise",
        "settling_s",
        "overshoot_pct",
        "stalls",
        "panel_dropouts",
        "physics_steps",
        "wall_s",
    ] {
        assert!(v.get(key).is_some(), "no {key} in {v}");
    }
    let scene = ballplate_lab::Scene::load(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper/fig11_lqr2.toml"),
    )
    .unwrap();
    let mut twin = ballplate_lab::Twin::new(&scene, None).unwrap();
    twin.step(ballplate_lab::Command::ServoAngles([0.0; 2]), None);
    let reference = twin.result().to_json();
    let keys = |o: &serde_json::Value| {
        let mut k: Vec<String> = o.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    assert_eq!(keys(&v), keys(&reference));
    assert_eq!(v["controller"], "lqi");
    assert_eq!(v["seed"], 3);
    assert_eq!(v["end"], "completed");
}

#[test]
fn a_bad_set_is_one_line_and_exit_code_2() {
    for args in [
        &[
            "scenes/paper/fig11_lqr2.toml",
            "--set",
            "plant.ball.mass_kg",
        ][..],
        &[
            "scenes/paper/fig11_lqr2.toml",
            "--set",
            "plant.no_such_key=1",
        ][..],
        &["scenes/no_such_scene.toml"][..],
        &["scenes/paper/fig11_lqr2.toml", "--seed", "many"][..],
    ] {
        let out = run(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}

#[test]
fn an_output_place_that_cannot_be_written_is_refused_before_the_run() {
    let out = run(&[
        "scenes/paper/fig11_lqr2.toml",
        "--csv",
        "/nonexistent-folder/run.csv",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("/nonexistent-folder/run.csv"), "{stderr}");
}
