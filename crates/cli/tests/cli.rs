//! The command-line contract of DESIGN.md: exit codes, one-line errors, JSON fields,
//! determinism, and the recordings `run` and `replay` write.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;

use common::{assert_bad_input, ballplate, repo, scratch};

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

/// A scene that is the paper's fig05 with `extra` appended, written to a scratch file.
fn scene_with(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn design_lqr2_json_prints_the_paper_gain() {
    let v = json(&ballplate(&["design", "lqr2", "--json"]));
    let k = v["k"].as_array().unwrap();
    let paper = [[2.4966, 2.2137, 0.0, 0.0], [0.0, 0.0, 2.4813, 1.9963]];
    for (row, prow) in k.iter().zip(paper) {
        for (x, p) in row.as_array().unwrap().iter().zip(prow) {
            // The paper prints 4 decimals.
            assert!((x.as_f64().unwrap() - p).abs() < 5e-5, "{x} vs {p}");
        }
    }
    assert_eq!(v["preset"], "lqr2");
    assert_eq!(v["ts"], 0.05);
    assert_eq!(v["model"]["a"].as_array().unwrap().len(), 4);
    assert!(!v["closed_loop_poles"].as_array().unwrap().is_empty());
}

#[test]
fn design_mpc3_json_prints_k_nu_2_by_80() {
    let v = json(&ballplate(&["design", "mpc3", "--json"]));
    let k_nu = v["k_nu"].as_array().unwrap();
    assert_eq!(k_nu.len(), 2);
    assert!(k_nu.iter().all(|r| r.as_array().unwrap().len() == 80));
    assert_eq!(v["n"], 40);
    assert_eq!(v["nu"], 5);
    assert_eq!(v["lambda"], serde_json::json!([0.8, 5.0]));
}

#[test]
fn design_mpc3_with_the_qp_solver_prints_its_hessians_and_moves() {
    let v = json(&ballplate(&["design", "mpc3", "--solver", "qp", "--json"]));
    assert_eq!(v["solver"], "qp");
    let c = &v["constrained_mpc"];
    assert_eq!(c["n_u"], 5);
    assert_eq!(c["moves"].as_array().unwrap().len(), 5);
    for axis in ["hessian_x", "hessian_y"] {
        let h: Vec<Vec<f64>> = serde_json::from_value(c[axis].clone()).unwrap();
        assert_eq!(h.len(), 5);
        for (i, row) in h.iter().enumerate() {
            assert!(row[i] > 0.0, "{axis}: {h:?}");
            for (j, x) in row.iter().enumerate() {
                assert!(
                    (x - h[j][i]).abs() <= 1e-6 * x.abs().max(1.0),
                    "{axis} not symmetric"
                );
            }
        }
    }
    assert_eq!(v["n"], 40);
    assert!(
        json(&ballplate(&["design", "mpc3", "--json"]))
            .get("constrained_mpc")
            .is_none()
    );
    assert_bad_input(
        &ballplate(&["design", "lqr2", "--solver", "qp"]),
        &["lqr2", "--solver qp"],
    );
}

#[test]
fn design_unknown_preset_is_bad_input() {
    assert_bad_input(&ballplate(&["design", "mpc9"]), &["mpc9"]);
}

#[test]
fn emit_rust_writes_a_file() {
    let dir = scratch("emit");
    let f = dir.join("gains.rs");
    let out = ballplate(&["design", "lqr2", "--emit-rust", f.to_str().unwrap()]);
    assert!(out.status.success());
    let text = std::fs::read_to_string(&f).unwrap();
    assert!(text.contains("LOOP_CONFIG"), "{text}");
    // K_2[0][0] = 2.4966 (eq. 41), written with full f32 precision.
    assert!(text.contains("2.49656"), "the LQR2 gain is not in the file");
}

#[test]
fn run_json_has_the_contract_fields_and_is_deterministic() {
    let dir = scratch("run");
    let a = dir.join("a.csv");
    let b = dir.join("b.csv");
    let scene = "scenes/paper/fig11_lqr2.toml";
    let va = json(&ballplate(&[
        "run",
        scene,
        "--json",
        "--seed",
        "7",
        "--csv",
        a.to_str().unwrap(),
    ]));
    let vb = json(&ballplate(&[
        "run",
        scene,
        "--json",
        "--seed",
        "7",
        "--csv",
        b.to_str().unwrap(),
    ]));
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
        assert!(va.get(key).is_some(), "run --json lacks {key}");
    }
    assert_eq!(va["end"], "completed");
    assert_eq!(va["physics_steps"], 60_000);
    assert!(va["ise"]["x"].as_f64().unwrap() > 0.0);
    // Same scene and seed: identical metrics (wall time aside) and byte-identical CSV.
    let strip = |mut v: serde_json::Value| {
        v.as_object_mut().unwrap().remove("wall_s");
        v
    };
    assert_eq!(strip(va), strip(vb));
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    // Another seed draws other panel errors.
    let c = dir.join("c.csv");
    let _ = json(&ballplate(&[
        "run",
        scene,
        "--json",
        "--seed",
        "8",
        "--csv",
        c.to_str().unwrap(),
    ]));
    assert_ne!(std::fs::read(&a).unwrap(), std::fs::read(&c).unwrap());
}

#[test]
fn run_writes_an_rrd_that_reads_back_at_20_hz() {
    let dir = scratch("rrd");
    let dir_s = dir.to_str().unwrap();
    let scene = scene_with(
        &dir,
        "short.toml",
        "duration_s = 3.0\n[controller]\npreset = \"mpc3\"\n",
    );
    let rrd = dir.join("short.rrd");
    let out = ballplate(&[
        "run",
        scene.to_str().unwrap(),
        "--rrd",
        rrd.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = ballplate_record::read_rrd_summary(&rrd).unwrap();
    // 3 s at the 20 Hz control rate = 60 samples of every plotted series.
    for path in [
        "plots/x/setpoint",
        "plots/y/setpoint",
        "plots/x/true",
        "plots/x/filtered",
        "plots/x/kalman",
        "plots/u1/commanded",
        "plots/u2/actual",
        "world/ball",
        "world/plate",
    ] {
        assert_eq!(summary.sim_time_rows(path), 60, "{path} in {dir_s}");
    }
    assert!(summary.has_blueprint);
    assert!(!dir.join("short.rrd.partial").exists());
}

#[test]
fn check_accepts_every_shipped_scene() {
    for dir in ["scenes/paper", "scenes/studies"] {
        for entry in std::fs::read_dir(repo().join(dir)).unwrap() {
            let p = entry.unwrap().path();
            if p.extension().is_some_and(|e| e == "toml") {
                let out = ballplate(&["check", p.to_str().unwrap()]);
                assert!(
                    out.status.success(),
                    "{}: {}",
                    p.display(),
                    String::from_utf8_lossy(&out.stderr)
                );
            }
        }
    }
}

#[test]
fn check_rejects_bad_scenes_with_one_line() {
    let dir = scratch("check");
    let base = "[controller]\npreset = \"mpc3\"\n";
    let cases: [(&str, String, &[&str]); 8] = [
        (
            "typo.toml",
            format!("{base}[plant.ball]\nmas_kg = 0.1\n"),
            &["typo.toml", "mas_kg"],
        ),
        (
            "negative.toml",
            format!("{base}[plant.ball]\nmass_kg = -0.1\n"),
            &["negative.toml", "mass_kg"],
        ),
        (
            "nan.toml",
            format!("duration_s = nan\n{base}"),
            &["nan.toml", "duration_s"],
        ),
        (
            "preset.toml",
            "[controller]\npreset = \"mpc7\"\n".into(),
            &["preset.toml", "mpc7"],
        ),
        (
            "syntax.toml",
            format!("{base}duration_s = = 3\n"),
            &["syntax.toml:3"],
        ),
        (
            "type.toml",
            format!("duration_s = \"long\"\n{base}"),
            &["type.toml:1"],
        ),
        (
            "horizon.toml",
            "[controller]\npreset = \"mpc3\"\nn = 3\nnu = 5\n".into(),
            &["horizon.toml"],
        ),
        (
            "dt.toml",
            format!("{base}[plant.physics]\ndt_s = 0.003\n"),
            &["dt.toml", "dt_s"],
        ),
    ];
    for (name, text, must) in cases {
        let p = scene_with(&dir, name, &text);
        assert_bad_input(&ballplate(&["check", p.to_str().unwrap()]), must);
        assert_bad_input(&ballplate(&["run", p.to_str().unwrap()]), must);
    }
    let missing = dir.join("missing.toml");
    assert_bad_input(
        &ballplate(&["check", missing.to_str().unwrap()]),
        &["missing.toml"],
    );
}

#[test]
fn bad_arguments_exit_2_with_one_line() {
    assert_bad_input(&ballplate(&["run"]), &["<SCENE>"]);
    assert_bad_input(&ballplate(&["frobnicate"]), &["frobnicate"]);
    assert_bad_input(
        &ballplate(&["run", "x.toml", "--seed", "many"]),
        &["--seed", "many"],
    );
    let help = ballplate(&["--help"]);
    assert!(help.status.success() && String::from_utf8_lossy(&help.stdout).contains("replay"));
}

#[test]
fn replay_writes_nine_recordings_and_both_tables() {
    let dir = scratch("replay");
    let out = ballplate(&["replay", "--out", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("Table 3") && text.contains("Table 4"),
        "{text}"
    );
    // The paper's own numbers are printed beside the twin's, and the scores against them.
    assert!(text.contains("373.7") && text.contains("2.17"), "{text}");
    assert!(text.contains("Spearman ρ of Table 3"), "{text}");
    // The ledger: every claim with its section and threshold, and MPC3's arms and overshoot.
    let ledger = text
        .split("The paper's ledger")
        .nth(1)
        .expect("the ledger is printed");
    let claims = ledger
        .lines()
        .filter(|l| l.starts_with("  yes ") || l.starts_with("  NO  "))
        .count();
    assert!(claims >= 18, "{claims} claims: {ledger}");
    assert_eq!(ledger.matches("threshold: ").count(), claims, "{ledger}");
    assert!(
        ledger.contains("§4.1") && ledger.contains("§5, Fig. 5"),
        "{ledger}"
    );
    assert!(text.contains("MPC3: settled RMS Δu "), "{text}");
    let mut rrd = 0;
    let mut csv = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        match p.extension().and_then(|e| e.to_str()) {
            Some("rrd") => rrd += 1,
            Some("csv") => csv += 1,
            other => panic!("unexpected file {} ({other:?})", p.display()),
        }
    }
    assert_eq!((rrd, csv), (9, 9));
}

#[test]
fn sweep_runs_the_grid_and_shards_split_it() {
    let dir = scratch("sweep");
    scene_with(
        &dir,
        "base.toml",
        "duration_s = 2.0\n[controller]\npreset = \"lqr2\"\n",
    );
    let sweep = scene_with(
        &dir,
        "s.toml",
        "scene = \"base.toml\"\nseeds = [1, 2]\n[[vary]]\nkey = \"plant.ball.mass_kg\"\nvalues = [0.08, 0.1, 0.12]\n",
    );
    let s = sweep.to_str().unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    let v = json(&ballplate(&["sweep", s, "--out", o, "--json"]));
    assert_eq!(v.as_array().unwrap().len(), 6);
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 7, "{csv}");
    assert!(
        csv.starts_with("index,plant.ball.mass_kg,seed,end,ise_x"),
        "{csv}"
    );
    // Shards 0/2 and 1/2 together hold the whole grid, and their rows equal the full run's.
    let mut rows: Vec<String> = Vec::new();
    for shard in ["0/2", "1/2"] {
        let out = ballplate(&["sweep", s, "--out", o, "--shard", shard]);
        assert!(out.status.success());
        let name = format!("sweep_{}_of_2.csv", &shard[..1]);
        let text = std::fs::read_to_string(dir.join("out").join(name)).unwrap();
        rows.extend(text.lines().skip(1).map(String::from));
    }
    rows.sort();
    let mut full: Vec<String> = csv.lines().skip(1).map(String::from).collect();
    full.sort();
    assert_eq!(rows, full);
    // A bad shard and a typo'd key are bad input.
    assert_bad_input(
        &ballplate(&["sweep", s, "--out", o, "--shard", "2/2"]),
        &["2/2"],
    );
    let typo = scene_with(
        &dir,
        "t.toml",
        "scene = \"base.toml\"\n[[vary]]\nkey = \"plant.ball.mas_kg\"\nvalues = [0.1]\n",
    );
    assert_bad_input(
        &ballplate(&["sweep", typo.to_str().unwrap(), "--out", o]),
        &["mas_kg"],
    );
}

#[test]
fn run_set_is_the_same_as_the_line_in_the_scene_file() {
    let dir = scratch("set");
    let base = std::fs::read_to_string(repo().join("scenes/paper/fig04_mpc2.toml")).unwrap();
    // The same scene with its rolling-resistance line changed.
    assert!(base.contains("\nrolling_resistance = "), "{base}");
    let text: Vec<&str> = base
        .lines()
        .map(|l| {
            if l.starts_with("rolling_resistance = ") {
                "rolling_resistance = 0.0"
            } else {
                l
            }
        })
        .collect();
    let edited = scene_with(&dir, "edited.toml", &(text.join("\n") + "\n"));
    let csv = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let by_file = json(&ballplate(&[
        "run",
        edited.to_str().unwrap(),
        "--json",
        "--csv",
        &csv("file.csv"),
    ]));
    let by_set = json(&ballplate(&[
        "run",
        "scenes/paper/fig04_mpc2.toml",
        "--set",
        "plant.ball.rolling_resistance=0",
        "--json",
        "--csv",
        &csv("set.csv"),
        "--rrd",
        &csv("set.rrd"),
    ]));
    // The recording carries the scene as run, override included.
    let summary = ballplate_record::read_rrd_summary(&dir.join("set.rrd")).unwrap();
    let scene_toml = summary
        .entities
        .values()
        .flat_map(|e| &e.static_texts)
        .find(|t| t.contains("[plant.ball]"))
        .expect("the recording holds the scene");
    assert!(
        scene_toml.contains("rolling_resistance = 0.0"),
        "{scene_toml}"
    );
    let _ = json(&ballplate(&[
        "run",
        "scenes/paper/fig04_mpc2.toml",
        "--json",
        "--csv",
        &csv("default.csv"),
    ]));
    let read = |name: &str| std::fs::read(dir.join(name)).unwrap();
    assert_eq!(read("file.csv"), read("set.csv"));
    assert_ne!(read("set.csv"), read("default.csv"));
    assert_eq!(by_file["ise"], by_set["ise"]);
}

#[test]
fn replay_set_changes_the_shared_lab_and_keeps_the_controllers() {
    // Without rolling resistance and dead band MPC2 no longer stalls, in every figure's plant.
    let dir = scratch("replay-set");
    let v = json(&ballplate(&[
        "replay",
        "--out",
        dir.to_str().unwrap(),
        "--json",
        "--plant",
        "scenes/labs/ideal_lab.toml",
        "--set",
        "plant.ball.rolling_resistance=0.0",
        "--set",
        "plant.servo.deadband_us=0.0",
    ]));
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 9);
    assert_eq!(v["scores"]["claims"]["of"], 9);
    assert_eq!(v["scores"]["settling_pattern"]["of"], 9);
    let rho = v["scores"]["spearman_ise"].as_f64().unwrap();
    assert!((-1.0..=1.0).contains(&rho), "{rho}");
    // The plant file's keys come first, then the --set ones (which win).
    let overrides = v["overrides"].as_array().unwrap();
    assert_eq!(
        overrides[overrides.len() - 2..],
        [
            serde_json::json!("plant.ball.rolling_resistance=0.0"),
            serde_json::json!("plant.servo.deadband_us=0.0")
        ]
    );
    let mpc2 = runs.iter().find(|r| r["controller"] == "mpc2").unwrap();
    assert_eq!(mpc2["stalls"], 0, "{mpc2}");
    let verdict = v["verdicts"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["controller"] == "mpc2")
        .unwrap();
    assert_eq!(verdict["holds"], false);
    // The ledger: the nine table-level claims and the signal and variant ones, each whole.
    let ledger = v["ledger"].as_array().unwrap();
    assert!(ledger.len() >= 18, "{}", ledger.len());
    for e in ledger {
        for key in ["section", "claim", "metric", "threshold", "measured"] {
            assert!(!e[key].as_str().unwrap().is_empty(), "{key}: {e}");
        }
        assert!(e["holds"].is_boolean() && e["signal"].is_boolean(), "{e}");
    }
    let table = ledger
        .iter()
        .filter(|e| e["signal"] == false && e["runs"] == "figures");
    assert_eq!(table.count(), 9);
    assert!(ledger.iter().filter(|e| e["signal"] == true).count() >= 8);
    assert_eq!(v["ledger_runs"].as_array().unwrap().len(), 9);
    assert_eq!(v["scores"]["ledger"]["of"], ledger.len());

    let controller = ballplate(&["replay", "--set", "controller.preset=lqr2"]);
    assert_bad_input(&controller, &["controller.preset", "own controller"]);
    let typo = ballplate(&["replay", "--set", "plant.ball.mas_kg=0.1"]);
    assert_bad_input(&typo, &["mas_kg", "plant.ball.mas_kg=0.1"]);
    let malformed = ballplate(&["run", "scenes/paper/fig05_mpc3.toml", "--set", "lag"]);
    assert_bad_input(&malformed, &["KEY=VALUE"]);
}

#[test]
fn the_pids_derivative_is_on_the_estimate_or_the_measurement_and_only_for_a_pid() {
    let scene = "scenes/paper/fig09_pid.toml";
    let typo = ballplate(&["run", scene, "--set", "controller.derivative=speed"]);
    assert_bad_input(
        &typo,
        &["controller.derivative", "\"measurement\"", "speed"],
    );
    let mpc = ballplate(&[
        "run",
        "scenes/paper/fig05_mpc3.toml",
        "--set",
        "controller.derivative=measurement",
    ]);
    assert_bad_input(&mpc, &["controller.derivative", "mpc3"]);
    // The key runs, and the measurement's derivative is another run than the estimate's.
    let short = "duration_s=5";
    let run = |d: &str| {
        let d = format!("controller.derivative={d}");
        json(&ballplate(&[
            "run", scene, "--json", "--set", short, "--set", &d,
        ]))
    };
    let (est, meas) = (run("estimate"), run("measurement"));
    let default = json(&ballplate(&["run", scene, "--json", "--set", short]));
    assert_eq!(est["ise"], default["ise"]);
    assert_ne!(meas["ise"], est["ise"]);
}

#[test]
fn replay_says_a_ranking_of_ties_is_undefined() {
    // A ball too light for the panel to register: no reading in any run, nine equal ISE sums,
    // so Table 3's ordering has nothing to compare. That is said, never printed as NaN.
    let dir = scratch("replay-ties");
    let args = [
        "replay",
        "--out",
        dir.to_str().unwrap(),
        "--set",
        "plant.physics.gravity_m_s2=3.5",
        "--set",
        "duration_s=3",
    ];
    let out = ballplate(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("Spearman ρ of Table 3's ISE sums undefined (all values tie)"),
        "{text}"
    );
    assert!(!text.contains("NaN"), "{text}");
    let v = json(&ballplate(&[&args[..], &["--json"]].concat()));
    assert!(v["scores"]["spearman_ise"].is_null(), "{}", v["scores"]);
    assert_eq!(v["scores"]["spearman_ise_undefined"], "all values tie");
}
