//! The committed calibration (`scenes/calibrated/paper_rig.toml` and its report) is what the
//! code measures: every observation of the report, re-measured on the paper scenes with the
//! committed plant, gives the report's value. A change of physics that moves the calibrated
//! rig fails here until the calibration is run again.

use ballplate_lab::calibrate::metric::{Measured, Metric};
use ballplate_lab::overrides::{load_plant_file, load_scene};
use ballplate_lab::verdict::verdicts;
use std::collections::HashMap;

#[test]
fn the_committed_calibration_report_is_what_the_code_measures() {
    let plant = load_plant_file(&ballplate_tests::repo_path(
        "scenes/calibrated/paper_rig.toml",
    ))
    .unwrap();
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(ballplate_tests::repo_path(
            "scenes/calibrated/paper_rig_report.json",
        ))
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
            .map(|name| {
                let plant = &plant;
                s.spawn(move || {
                    let path = ballplate_tests::repo_path(&format!("scenes/paper/{name}.toml"));
                    let scene = load_scene(&path, plant).unwrap();
                    (name.clone(), ballplate_lab::run(&scene, None).unwrap())
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for t in targets {
        let run = &runs[t["scene"].as_str().unwrap()];
        let metric = Metric::parse(t["metric"].as_str().unwrap()).unwrap();
        let measured = match metric.measure(&run.metrics) {
            Measured::Number(v) => v.map_or(serde_json::Value::Null, |v| serde_json::json!(v)),
            Measured::Flag(b) => serde_json::json!(b),
        };
        let reported = &t["measured"];
        match (measured.as_f64(), reported.as_f64()) {
            (Some(a), Some(b)) => assert!(
                (a - b).abs() <= 1e-9 * b.abs().max(1.0),
                "{t}: measured {a}"
            ),
            _ => assert_eq!(&measured, reported, "{t}"),
        }
    }
    // On the calibrated rig the PI fades (its claim holds), unlike on today's lab.
    let named: Vec<_> = runs
        .values()
        .map(|r| (r.controller.clone(), r.metrics.clone()))
        .collect();
    let pi = verdicts(&named)
        .into_iter()
        .find(|v| v.controller == "pi")
        .unwrap();
    assert!(pi.holds, "{}", pi.measured);
    let holds = verdicts(&named).iter().filter(|v| v.holds).count();
    assert_eq!(
        holds,
        report["claims"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["holds"] == true)
            .count()
    );
}
