//! The committed calibrations are what the code measures: every observation of a report,
//! re-measured on the paper scenes with the committed plant, gives the report's value, and so
//! do its claims. They are the calibrated rig (`scenes/calibrated/paper_rig.toml`, fitted on
//! Tables 3 and 4 with the panel's slow read noise), the rig before it (`paper_tables.toml`,
//! and `paper_tables_seed0.toml` from another swarm seed), `paper_tables_wide_bounds.toml`
//! (that rig refitted with its pinned bounds widened), and `paper_table3.toml` with the
//! model-selection fits beside it (`paper_table3_dead_time`, `_gain`, `_servo_speed`,
//! `_panel`, `_servo_loop`, `_slow_noise`, `_combined`), fitted on Table 3 alone, with their
//! reports. A change of physics that moves a calibrated rig fails here until the calibration
//! is run again.

use ballplate_calibrate::metric::Metric;
use ballplate_lab::overrides::{load_plant_file, load_scene};
use ballplate_lab::verdict::verdicts;
use std::collections::HashMap;

#[test]
fn the_committed_calibration_reports_are_what_the_code_measures() {
    for name in [
        "paper_rig",
        "paper_tables",
        "paper_tables_seed0",
        "paper_table3",
        "paper_table3_dead_time",
        "paper_table3_gain",
        "paper_table3_servo_speed",
        "paper_table3_panel",
        "paper_table3_servo_loop",
        "paper_table3_slow_noise",
        "paper_table3_combined",
        "paper_tables_wide_bounds",
    ] {
        check_report(name);
    }
}

fn check_report(name: &str) {
    let plant = load_plant_file(&ballplate_tests::repo_path(&format!(
        "scenes/calibrated/{name}.toml"
    )))
    .unwrap();
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(ballplate_tests::repo_path(&format!(
            "scenes/calibrated/{name}_report.json"
        )))
        .unwrap(),
    )
    .unwrap();
    let targets = report["targets"].as_array().unwrap();
    let mut scenes: Vec<String> = targets
        .iter()
        .map(|t| t["scene"].as_str().unwrap().to_string())
        .collect();
    scenes.dedup();
    let runs: HashMap<String, ballplate_lab::RunResult> = std::thread::scope(|s| {
        let handles: Vec<_> = scenes
            .iter()
            .map(|scene| {
                let plant = &plant;
                s.spawn(move || {
                    let path = ballplate_tests::repo_path(&format!("scenes/paper/{scene}.toml"));
                    let scene_file = load_scene(&path, plant).unwrap();
                    (
                        scene.clone(),
                        ballplate_lab::run(&scene_file, None).unwrap(),
                    )
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for t in targets {
        let run = &runs[t["scene"].as_str().unwrap()];
        let metric = Metric::parse(t["metric"].as_str().unwrap()).unwrap();
        let measured = metric.measure(&run.metrics).json();
        let reported = &t["measured"];
        match (measured.as_f64(), reported.as_f64()) {
            // 1e-6 relative: the reports were measured before the filters averaged in ADC
            // counts, which moves the filtered position by < 5e-8 m (the control crate's
            // `counts_match_the_chain_in_metres`) and a metric by ~1e-8 relative; a change of
            // plant or controller moves them by far more.
            (Some(a), Some(b)) => assert!(
                (a - b).abs() <= 1e-6 * b.abs().max(1.0),
                "{name}: {t}: measured {a}"
            ),
            _ => assert_eq!(&measured, reported, "{name}: {t}"),
        }
    }
    // On every committed fit the PI fades (its claim holds), unlike on the ideal lab.
    let named: Vec<_> = runs
        .values()
        .map(|r| (r.controller.clone(), r.metrics.clone()))
        .collect();
    let pi = verdicts(&named)
        .into_iter()
        .find(|v| v.controller == "pi")
        .unwrap();
    assert!(pi.holds, "{name}: {}", pi.measured);
    let holds = verdicts(&named).iter().filter(|v| v.holds).count();
    assert_eq!(
        holds,
        report["claims"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["holds"] == true)
            .count(),
        "{name}"
    );
}

/// Every paper, fault and policy scene carries the calibrated rig's plant, exactly.
#[test]
fn every_paper_fault_and_policy_scene_runs_on_the_calibrated_rig() {
    let plant = load_plant_file(&ballplate_tests::repo_path(
        "scenes/calibrated/paper_rig.toml",
    ))
    .unwrap();
    for (folder, scenes) in [
        ("scenes/paper", 10),
        ("scenes/faults", 33),
        ("scenes/policies", 4),
    ] {
        let mut n = 0;
        for entry in std::fs::read_dir(ballplate_tests::repo_path(folder)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let plain = ballplate_lab::Scene::load(&path).unwrap();
                let calibrated = load_scene(&path, &plant).unwrap();
                assert_eq!(plain.plant, calibrated.plant, "{}", path.display());
                n += 1;
            }
        }
        assert_eq!(n, scenes, "{folder}");
    }
}
