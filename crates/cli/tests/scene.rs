//! `ballplate scene`: the default scene with every key explained, a scene as it runs, the
//! reference page and the schemas; bad input as `check` refuses it.

mod common;
use common::{assert_bad_input, ballplate, repo, scratch, stdout};

#[test]
fn defaults_are_a_scene_that_runs_as_the_minimal_one() {
    let text = stdout(&["scene", "--defaults"]);
    let dir = scratch("scene-defaults");
    let file = dir.join("defaults.toml");
    std::fs::write(&file, &text).unwrap();
    // The commented defaults, read back, are the scene a one-key file gives.
    let minimal = dir.join("minimal.toml");
    std::fs::write(
        &minimal,
        "name = \"defaults\"\n[controller]\npreset = \"mpc3\"\n",
    )
    .unwrap();
    let as_run = |p: &std::path::Path| stdout(&["scene", p.to_str().unwrap()]);
    assert_eq!(as_run(&file), as_run(&minimal));
    for key in [
        "mass_kg = 0.1",
        "unit: kg",
        "range: > 0",
        "§4.1",
        "# du_max_deg = …",
    ] {
        assert!(text.contains(key), "the defaults do not show {key:?}");
    }
}

#[test]
fn a_scene_prints_as_its_recording_carries_it() {
    let scene = "scenes/paper/fig05_mpc3.toml";
    let text = stdout(&["scene", scene, "--set", "plant.ball.mass_kg=0.12"]);
    assert!(text.contains("mass_kg = 0.12"), "{text}");
    let dir = scratch("scene-rrd");
    let rrd = dir.join("run.rrd");
    // The recording's scene_toml property is the same text (checked in the run's read-back).
    let out = ballplate(&[
        "run",
        scene,
        "--set",
        "duration_s=1",
        "--rrd",
        rrd.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let summary = ballplate_record::read_rrd_summary(&rrd).unwrap();
    let short = stdout(&["scene", scene, "--set", "duration_s=1"]);
    let carried = summary
        .entities
        .values()
        .flat_map(|e| &e.static_texts)
        .find(|t| t.contains("[plant.ball]"))
        .expect("the recording carries the scene");
    assert_eq!(carried, &short);
    let commented = stdout(&["scene", scene, "--comments"]);
    assert!(commented.contains("# [unit: kg; range: > 0]"));
}

#[test]
fn bad_files_and_kinds_are_refused_as_check_refuses_them() {
    let dir = scratch("scene-bad");
    let typo = dir.join("typo.toml");
    std::fs::write(
        &typo,
        "[controller]\npreset = \"mpc3\"\n[plant.ball]\nmas_kg = 0.1\n",
    )
    .unwrap();
    let t = typo.to_str().unwrap();
    assert_bad_input(&ballplate(&["scene", t]), &["typo.toml", "mas_kg"]);
    assert_bad_input(&ballplate(&["check", t]), &["typo.toml", "mas_kg"]);
    assert_bad_input(
        &ballplate(&["scene", "no/such/scene.toml"]),
        &["no/such/scene.toml"],
    );
    assert_bad_input(
        &ballplate(&["scene", "--schema", "nope"]),
        &["--schema", "nope"],
    );
    assert_bad_input(
        &ballplate(&["scene", "--defaults", "--set", "plant.ball.mass_kg=-1"]),
        &["mass_kg"],
    );
    assert_bad_input(&ballplate(&["scene"]), &[]);
}

#[test]
fn the_reference_and_schemas_are_the_committed_ones() {
    let page = std::fs::read_to_string(repo().join("scenes/README.md")).unwrap();
    assert_eq!(stdout(&["scene", "--reference"]), page);
    for kind in ["scene", "sweep", "calibration", "plant"] {
        let committed =
            std::fs::read_to_string(repo().join(format!("scenes/schema/{kind}.schema.json")))
                .unwrap();
        assert_eq!(stdout(&["scene", "--schema", kind]), committed, "{kind}");
    }
}
