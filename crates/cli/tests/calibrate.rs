//! `ballplate calibrate` and `--plant` from the command line: bad calibration files are refused
//! in one line with exit 2 before anything runs; a small fit writes a plant file that `run`
//! and `check` accept, its JSON has the contract's fields, and the same seed gives
//! the same fit.

use std::path::Path;

mod common;

use common::{assert_bad_input, ballplate, scratch};

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

const SCENE: &str = "duration_s = 2.0\n[controller]\npreset = \"mpc3\"\n[setpoints]\nkind = \"steps\"\nsteps = [{ t_s = 0.0, x_mm = 20.0, y_mm = -10.0 }]\n";

/// A calibration file around `fit` and `obs` (TOML text), next to a 2 s scene.
fn calibration(dir: &Path, fit: &str, obs: &str) -> String {
    write(dir, "scene.toml", SCENE);
    write(
        dir,
        "cal.toml",
        &format!("[optimiser]\nparticles = 2\niterations = 1\n{fit}\n{obs}\n"),
    )
}

/// `ballplate calibrate CAL --out OUT --seed SEED --jobs 2 --json`, which must succeed: its JSON.
fn calibrate_json(cal: &str, out: &Path, seed: &str) -> serde_json::Value {
    let o = ballplate(&[
        "calibrate",
        cal,
        "--out",
        out.to_str().unwrap(),
        "--seed",
        seed,
        "--jobs",
        "2",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
}

/// The intervals' profile of one parameter: its coarsest level (a third of the bounds apart)
/// and its whole grid.
fn interval_grid() -> (u64, u64) {
    let grid = ballplate_calibrate::interval::GRID as u64;
    let coarsest = ballplate_calibrate::interval::LEVELS[0] as u64;
    (grid.div_ceil(coarsest), grid)
}

const FIT: &str = "[[fit]]\nkey = \"plant.ball.viscous_rolling_s\"\nmin = 0.0\nmax = 1.0\n";
/// The breakaway ratio μ_s/μ_r fitted from below its valid range.
const RATIO: &str = "[[fit]]\nkey = \"plant.ball.breakaway_ratio\"\nmin = 0.5\nmax = 4.0\n";
const TARGET: &str = "[[target]]\nscene = \"scene.toml\"\nmetric = \"ise.x\"\nvalue = 100.0\n";

#[test]
fn bad_calibration_files_fail_in_one_line_before_running() {
    let d = scratch("bad");
    let csv_bad = write(&d, "other.csv", "time,x,y\n0,1,2\n");
    // A scene that `check` refuses: a negative duration.
    write(
        &d,
        "bad_scene.toml",
        &SCENE.replace("duration_s = 2.0", "duration_s = -2.0"),
    );
    // Plant files for CMA-ES's start: one beyond the bounds, one without the fitted key.
    write(&d, "far.toml", "[plant.ball]\nviscous_rolling_s = 3.0\n");
    write(
        &d,
        "other_key.toml",
        "[plant.ball]\nrolling_resistance = 0.001\n",
    );
    let cases: Vec<(String, String, Vec<&str>)> = vec![
        (
            format!("start = \"far.toml\"\n{FIT}"),
            TARGET.into(),
            vec!["optimiser.start", "method = \"cmaes\""],
        ),
        (
            format!("method = \"cmaes\"\nstart = \"far.toml\"\n{FIT}"),
            TARGET.into(),
            vec![
                "optimiser.start",
                "viscous_rolling_s = 3",
                "outside its bounds",
            ],
        ),
        (
            format!("method = \"cmaes\"\nstart = \"other_key.toml\"\n{FIT}"),
            TARGET.into(),
            vec![
                "optimiser.start",
                "no value for plant.ball.viscous_rolling_s",
            ],
        ),
        (
            format!("method = \"cmaes\"\nstart = \"absent.toml\"\n{FIT}"),
            TARGET.into(),
            vec!["optimiser.start", "absent.toml"],
        ),
        (
            format!("method = \"cmaes\"\nstep = 0.0\n{FIT}"),
            TARGET.into(),
            vec!["optimiser.step", "(0, 1]", "got 0"],
        ),
        (
            FIT.replace("viscous_rolling_s", "viscous_rolling"),
            TARGET.into(),
            vec!["fit[0]", "viscous_rolling"],
        ),
        (
            FIT.replace("max = 1.0", "max = -1.0"),
            TARGET.into(),
            vec!["fit[0]", "min must be below max"],
        ),
        (
            FIT.replace("max = 1.0", "max = 500.0"),
            TARGET.into(),
            vec!["fit[0]", "max = 500", "viscous_rolling_s"],
        ),
        (
            FIT.replace("plant.ball.viscous_rolling_s", "controller.lambda"),
            TARGET.into(),
            vec!["fit[0]", "only plant.* keys"],
        ),
        (
            FIT.into(),
            TARGET.replace("100.0", "nan"),
            vec!["target[0]", "finite number"],
        ),
        (
            FIT.into(),
            TARGET.replace("ise.x", "ise.z"),
            vec!["target[0]", "ise.z"],
        ),
        (
            FIT.into(),
            TARGET.replace("ise.x", "settles").replace("100.0", "3.0"),
            vec!["target[0]", "true or false"],
        ),
        (
            FIT.into(),
            TARGET.replace("scene.toml", "missing.toml"),
            vec!["missing.toml", "cannot read"],
        ),
        (
            FIT.into(),
            "[[trajectory]]\nscene = \"scene.toml\"\ncsv = \"absent.csv\"\n".into(),
            vec!["trajectory[0]", "absent.csv", "cannot read"],
        ),
        (
            FIT.into(),
            "[[trajectory]]\nscene = \"scene.toml\"\ncsv = \"other.csv\"\n".into(),
            vec!["trajectory[0]", "other.csv", "schema"],
        ),
        (
            RATIO.into(),
            TARGET.into(),
            vec![
                "fit[0]",
                "plant.ball.breakaway_ratio",
                "min = 0.5",
                "between 1 and 10",
            ],
        ),
        (
            format!("method = \"nelder-mead\"\n{FIT}"),
            TARGET.into(),
            vec!["method", "nelder-mead", "swarm", "cmaes"],
        ),
        (
            format!("[objective]\nseeds = 0\n{FIT}"),
            TARGET.into(),
            vec!["objective.seeds", "1..=64", "got 0"],
        ),
        (
            FIT.into(),
            format!("{TARGET}[[prediction]]\nscene = \"absent.toml\"\nmetrics = [\"ise\"]\n"),
            vec!["prediction[0]", "absent.toml", "cannot read"],
        ),
        (
            FIT.into(),
            format!("{TARGET}[[prediction]]\nscene = \"bad_scene.toml\"\nmetrics = [\"ise\"]\n"),
            vec!["prediction[0]", "bad_scene.toml", "duration_s"],
        ),
        (
            FIT.into(),
            format!("{TARGET}[[prediction]]\nscene = \"scene.toml\"\nmetrics = [\"ise.z\"]\n"),
            vec!["prediction[0]", "ise.z"],
        ),
        (
            FIT.into(),
            format!("{TARGET}[[prediction]]\nscene = \"scene.toml\"\nmetrics = []\n"),
            vec!["prediction[0]", "at least one metric"],
        ),
        (String::new(), TARGET.into(), vec!["[[fit]]"]),
        (FIT.into(), String::new(), vec!["[[target]]"]),
        (
            FIT.into(),
            TARGET.replace("value = 100.0", "value = 100.0\nweight = 0.0"),
            vec!["held out"],
        ),
    ];
    assert!(Path::new(&csv_bad).exists());
    for (fit, obs, names) in cases {
        let cal = calibration(&d, &fit, &obs);
        let out_dir = d.join("out");
        let out = ballplate(&["calibrate", &cal, "--out", out_dir.to_str().unwrap()]);
        assert_bad_input(&out, &names);
        assert!(
            !out_dir.join("plant.toml").exists(),
            "wrote a fit for a bad file"
        );
    }
    // A plant file with a non-plant key.
    let bad_plant = write(&d, "bad_plant.toml", "[controller]\npreset = \"mpc1\"\n");
    let out = ballplate(&[
        "check",
        "scenes/paper/fig05_mpc3.toml",
        "--plant",
        &bad_plant,
    ]);
    assert_bad_input(&out, &["bad_plant.toml", "plant.*"]);
}

#[test]
fn a_small_fit_writes_a_plant_file_the_other_commands_accept() {
    let d = scratch("small");
    let cal = calibration(
        &d,
        &format!(
            "{FIT}\n[[fit]]\nkey = \"plant.plate.level_error_rad[1]\"\nmin = -0.002\nmax = 0.002\n"
        ),
        &format!(
            "{TARGET}\n[[target]]\nscene = \"scene.toml\"\nmetric = \"settles.x\"\nvalue = true\nweight = 0.0\n\
             [[prediction]]\nscene = \"scene.toml\"\nmetrics = [\"settles.x\", \"ise\"]\n"
        ),
    );
    let run = |seed: &str, out: &Path| calibrate_json(&cal, out, seed);
    let a = run("3", &d.join("a"));
    let b = run("3", &d.join("b"));
    for key in [
        "fitted",
        "objective",
        "evaluations",
        "targets",
        "sensitivity",
    ] {
        assert!(a.get(key).is_some(), "no {key} in {a}");
    }
    assert_eq!(a["fitted"], b["fitted"], "same seed, different fit");
    for file in ["plant.toml", "report.md", "report.json"] {
        assert_eq!(
            std::fs::read(d.join("a").join(file)).unwrap(),
            std::fs::read(d.join("b").join(file)).unwrap(),
            "{file} differs between two runs with the same seed"
        );
    }
    // 2 particles × (1 + 1) iterations + the best point again + the intervals' coarsest level
    // per parameter, and some of its finer values, and the fit (the sensitivity reads that
    // profile).
    let evaluations = a["evaluations"].as_u64().unwrap();
    let (coarse, grid) = interval_grid();
    let least = 4 + 1 + 2 * coarse + 1;
    let most = 4 + 1 + 2 * grid + 1;
    assert!(
        (least..=most).contains(&evaluations),
        "{evaluations} evaluations"
    );
    // Every fitted key has a 90 % interval within its bounds (around the profile's minimum,
    // which a swarm of two need not have found).
    for (key, (lo, hi)) in [
        ("plant.ball.viscous_rolling_s", (0.0, 1.0)),
        ("plant.plate.level_error_rad[1]", (-0.002, 0.002)),
    ] {
        let iv = &a["intervals"][key];
        let (l, h) = (iv[0].as_f64().unwrap(), iv[1].as_f64().unwrap());
        assert!(lo <= l && l < h && h <= hi, "{key}: {iv}");
    }
    let fitted = a["fitted"]["plant.ball.viscous_rolling_s"]
        .as_f64()
        .unwrap();
    assert!((0.0..=1.0).contains(&fitted));
    let lean = a["fitted"]["plant.plate.level_error_rad[1]"]
        .as_f64()
        .unwrap();
    assert!(a["targets"][1]["held_out"].as_bool().unwrap());
    // The held-out flag is predicted by the plausible plants: a share, and whether the
    // observation is inside it; the count of such observations is in the report.
    let predicted = &a["targets"][1]["predicted"];
    let share = predicted["share_true"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&share), "{predicted}");
    assert_eq!(
        predicted["holds_observed"].as_bool().unwrap(),
        share >= 0.1 - 1e-12,
        "{predicted}"
    );
    assert_eq!(a["held_out_inside_prediction"]["of"], 1);
    // A [[prediction]] scene runs on the same plausible plants and seeds: its settles.x is
    // the held-out target's prediction, share for share; it has no observation to hold.
    let scene_predictions = a["predictions"].as_array().unwrap();
    assert_eq!(scene_predictions.len(), 2, "{scene_predictions:?}");
    assert_eq!(scene_predictions[0]["metric"], "settles.x");
    assert_eq!(
        scene_predictions[0]["predicted"]["share_true"],
        predicted["share_true"]
    );
    assert_eq!(scene_predictions[0]["predicted"]["runs"], predicted["runs"]);
    assert!(
        scene_predictions[0]["predicted"]
            .get("holds_observed")
            .is_none()
    );
    let ise = &scene_predictions[1]["predicted"]["range"];
    assert!(
        ise[0].as_f64().unwrap() <= ise[1].as_f64().unwrap(),
        "{ise}"
    );
    assert!(a["sensitivity"]["plant.ball.viscous_rolling_s"].is_number());

    let plant = d.join("a").join("plant.toml");
    let text = std::fs::read_to_string(&plant).unwrap();
    assert!(text.contains("viscous_rolling_s") && text.contains("level_error_rad"));
    assert!(d.join("a").join("report.md").exists());
    // The fragment gives the fitted plant: a run with it equals a run with --set.
    let plant = plant.display().to_string();
    let scene = d.join("scene.toml").display().to_string();
    let with_plant = ballplate(&["run", &scene, "--plant", &plant, "--json"]);
    let with_set = ballplate(&[
        "run",
        &scene,
        "--set",
        &format!("plant.ball.viscous_rolling_s={fitted:?}"),
        "--set",
        &format!("plant.plate.level_error_rad=[0.0, {lean:?}]"),
        "--json",
    ]);
    assert!(with_plant.status.success() && with_set.status.success());
    let (p, s): (serde_json::Value, serde_json::Value) = (
        serde_json::from_slice(&with_plant.stdout).unwrap(),
        serde_json::from_slice(&with_set.stdout).unwrap(),
    );
    assert_eq!(p["ise"], s["ise"]);
    let out = ballplate(&["check", "scenes/paper/fig05_mpc3.toml", "--plant", &plant]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `ballplate calibrate CAL --at PLANT --out DIR/out --jobs 2 --json` at a viscous rolling of
/// 0.2 (no search), which must succeed: its JSON and the output folder.
fn assess_at_a_plant(d: &Path, cal: &str) -> (serde_json::Value, std::path::PathBuf) {
    let plant = write(d, "plant.toml", "[plant.ball]\nviscous_rolling_s = 0.2\n");
    let out_dir = d.join("out");
    let o = ballplate(&[
        "calibrate",
        cal,
        "--at",
        &plant,
        "--out",
        out_dir.to_str().unwrap(),
        "--jobs",
        "2",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (serde_json::from_slice(&o.stdout).unwrap(), out_dir)
}

#[test]
fn the_papers_claims_are_judged_only_with_all_nine_figures() {
    let d = scratch("one_figure");
    let paper = common::repo().join("scenes/paper/fig05_mpc3.toml");
    let cal = write(
        &d,
        "cal.toml",
        &format!(
            "{FIT}\n[[target]]\nscene = \"{}\"\nmetric = \"ise.x\"\nvalue = 373.7\n",
            paper.display()
        ),
    );
    let (report, out_dir) = assess_at_a_plant(&d, &cal);
    assert_eq!(report["paper_figures"], 1, "{report}");
    assert_eq!(report["claims"], serde_json::json!([]), "{report}");
    assert_eq!(report["ledger"], serde_json::json!([]), "{report}");
    let md = std::fs::read_to_string(out_dir.join("report.md")).unwrap();
    assert!(md.contains("not judged"), "{md}");
    assert!(!md.contains("claims that hold"), "{md}");
}

#[test]
fn with_all_nine_figures_the_report_judges_the_papers_ledger() {
    // Table 3's x ISE of every figure, one parameter, at given values: the assessment alone.
    let d = scratch("nine_figures");
    let mut targets = String::new();
    for (stem, ise) in [
        ("fig03_mpc1", 881.5),
        ("fig04_mpc2", 1274.5),
        ("fig05_mpc3", 373.7),
        ("fig07_pi", 7327.9),
        ("fig08_pd", 1662.7),
        ("fig09_pid", 483.9),
        ("fig10_lqr1", 692.3),
        ("fig11_lqr2", 684.3),
        ("fig12_lqr3", 676.0),
    ] {
        let scene = common::repo().join(format!("scenes/paper/{stem}.toml"));
        targets.push_str(&format!(
            "[[target]]\nscene = \"{}\"\nmetric = \"ise.x\"\nvalue = {ise}\n",
            scene.display()
        ));
    }
    let cal = write(&d, "cal.toml", &format!("{FIT}\n{targets}"));
    let (report, out_dir) = assess_at_a_plant(&d, &cal);
    assert_eq!(report["paper_figures"], 9, "{report}");
    let ledger = report["ledger"].as_array().unwrap();
    assert!(ledger.len() >= 18, "{} claims", ledger.len());
    for e in ledger {
        for field in ["section", "claim", "metric", "threshold", "measured"] {
            assert!(
                e[field].as_str().is_some_and(|s| !s.is_empty()),
                "{field} of {e}"
            );
        }
    }
    let signal = ledger.iter().filter(|e| e["signal"] == true).count();
    assert!(signal >= 8, "{signal} signal claims");
    // The variant runs were made on the fitted plant: the P sweep is judged.
    assert!(
        ledger
            .iter()
            .any(|e| e["controller"].as_str() == Some("P") && e["runs"] != "figures"),
        "{ledger:?}"
    );
    // The nine table-level claims are the report's `claims`, verdict for verdict.
    let claims = report["claims"].as_array().unwrap();
    let table: Vec<_> = ledger.iter().filter(|e| e["signal"] == false).collect();
    assert_eq!(
        claims.iter().filter(|c| c["holds"] == true).count(),
        table
            .iter()
            .take(claims.len())
            .filter(|e| e["holds"] == true)
            .count()
    );
    let md = std::fs::read_to_string(out_dir.join("report.md")).unwrap();
    assert!(
        md.contains("## The paper's ledger on the calibrated plant"),
        "{md}"
    );
    assert!(md.contains("signal claims"), "{md}");
}

#[test]
fn suggest_ranks_the_experiment_that_decides_the_widest_interval_first() {
    let d = scratch("suggest");
    // x ISE alone hardly sees a lean on y: its interval stays wide.
    write(
        &d,
        "lqr2_hold.toml",
        "duration_s = 4.0\n[controller]\npreset = \"lqr2\"\n[setpoints]\nkind = \"steps\"\nsteps = [{ t_s = 0.0, x_mm = 0.0, y_mm = 0.0 }]\n",
    );
    // Two periods (0.1 s): under a 2 mrad lean the ball rolls (5/7) g Φ t²/2 ≈ 0.02 mm, below
    // the filtered panel noise, so this run cannot tell the lean. (At 0.3 s it rolls 0.6 mm,
    // which the filtered positions do show: that run decides the lean about as well.)
    write(
        &d,
        "short.toml",
        "duration_s = 0.1\n[controller]\npreset = \"mpc3\"\n[setpoints]\nkind = \"steps\"\nsteps = [{ t_s = 0.0, x_mm = 0.0, y_mm = 0.0 }]\n",
    );
    let cal = calibration(
        &d,
        "[[fit]]\nkey = \"plant.plate.level_error_rad[1]\"\nmin = -0.002\nmax = 0.002\n",
        &format!(
            "{TARGET}\n[[candidate]]\nscene = \"short.toml\"\n[[candidate]]\nscene = \"lqr2_hold.toml\"\n"
        ),
    );
    let out_dir = d.join("out");
    let o = ballplate(&[
        "calibrate",
        &cal,
        "--suggest",
        "--out",
        out_dir.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let s = report["suggestions"].as_array().unwrap();
    assert_eq!(s.len(), 2, "{report}");
    assert!(
        s[0]["scene"].as_str().unwrap().ends_with("lqr2_hold.toml"),
        "{report}"
    );
    let (now, after) = (
        s[0]["width_now"].as_f64().unwrap(),
        s[0]["width_after"].as_f64().unwrap(),
    );
    assert!(now >= 0.2, "the lean's interval is not wide: {report}");
    assert!(
        after < 0.5 * now,
        "the LQR2 hold would not narrow it: {report}"
    );
    assert!(
        std::fs::read_to_string(out_dir.join("report.md"))
            .unwrap()
            .contains("## The next experiment")
    );
    // --suggest on a file without candidates, and a candidate that does not exist: exit 2.
    let none = calibration(&d, FIT, TARGET);
    assert_bad_input(
        &ballplate(&["calibrate", &none, "--suggest"]),
        &["[[candidate]]"],
    );
    let missing = calibration(
        &d,
        FIT,
        &format!("{TARGET}\n[[candidate]]\nscene = \"absent.toml\"\n"),
    );
    assert_bad_input(
        &ballplate(&["calibrate", &missing]),
        &["candidate[0]", "absent.toml", "cannot read"],
    );
}

#[test]
fn cmaes_fits_within_its_generations_and_repeats_itself() {
    let d = scratch("cmaes");
    write(&d, "scene.toml", SCENE);
    let cal = write(
        &d,
        "cal.toml",
        &format!(
            "[optimiser]\nmethod = \"cmaes\"\nparticles = 4\niterations = 2\n{FIT}\n{TARGET}\n"
        ),
    );
    let run = |out: &Path| calibrate_json(&cal, out, "2");
    let a = run(&d.join("a"));
    let b = run(&d.join("b"));
    assert_eq!(a["method"], "cmaes");
    assert_eq!(a["fitted"], b["fitted"], "same seed, different fit");
    let fitted = a["fitted"]["plant.ball.viscous_rolling_s"]
        .as_f64()
        .unwrap();
    assert!((0.0..=1.0).contains(&fitted), "{fitted}");
    // At most the start and 4 candidates × (1 + 2) generations, then the best point again, its one- or
    // two-sided profile, and the intervals' grid (coarse, and fine where it matters) and the fit.
    let evaluations = a["evaluations"].as_u64().unwrap();
    let (coarse, grid) = interval_grid();
    assert!(
        (1 + 1 + 1 + coarse + 1..=13 + 1 + 2 + grid + 1).contains(&evaluations),
        "{evaluations} evaluations"
    );
    let report = std::fs::read_to_string(d.join("a").join("report.md")).unwrap();
    assert!(report.contains("CMA-ES, seed 2"), "{report}");
    // The report says whether the observations decide the one parameter (its interval
    // narrower than 20 % of its bounds) or leave it open.
    let iv = &a["intervals"]["plant.ball.viscous_rolling_s"];
    let width = iv[1].as_f64().unwrap() - iv[0].as_f64().unwrap();
    let verdict = if width < 0.2 {
        "**The observations decide 1 of the 1 parameters** (`plant.ball.viscous_rolling_s`)."
    } else {
        "**The observations decide 0 of the 1 parameters**; they leave open \
         `plant.ball.viscous_rolling_s` (list `[[candidate]]`"
    };
    assert!(report.contains(verdict), "{verdict} not in {report}");
}

#[test]
fn a_search_twin_on_a_trajectory_fit_is_warned_of() {
    let d = scratch("twin-warning");
    write(&d, "scene.toml", SCENE);
    let csv = d.join("rig.csv");
    let made = ballplate(&[
        "run",
        d.join("scene.toml").to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    let twin = "[optimiser.search_twin]\ndt_s = 0.005\nsolver_iterations = 1\n";
    let trajectory = "[[trajectory]]\nscene = \"scene.toml\"\ncsv = \"rig.csv\"\n";
    let warned = |name: &str, optimiser: &str, obs: &str| -> bool {
        let cal = write(
            &d,
            name,
            &format!("[optimiser]\nparticles = 2\niterations = 1\n{optimiser}\n{FIT}\n{obs}\n"),
        );
        let out = d.join(name.replace(".toml", ""));
        let o = ballplate(&["calibrate", &cal, "--out", out.to_str().unwrap(), "--json"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).contains("search_twin] is not validated")
    };
    // Only the combination the twin is not validated for: trajectories searched on it.
    assert!(warned("both.toml", twin, trajectory));
    assert!(!warned("no_twin.toml", "", trajectory));
    assert!(!warned("targets.toml", twin, TARGET));
}
