//! `ballplate rigs` and `ballplate compare` from the command line: a small set written from the
//! committed reports, two laws over it on a short Figure 5 scene, the same files whatever the
//! number of threads, the worst rig rerun by `ballplate run` bit for bit, and bad input as one
//! line with exit 2.

mod common;

use common::{assert_bad_input, ballplate, scratch, stdout as ok};
use std::path::Path;

const SCENE: &str = "scenes/paper/fig05_mpc3.toml";

/// Two draws of the two plausible models, one seed.
fn small_set(dir: &Path) -> String {
    let set = dir.join("rigs.toml").to_string_lossy().into_owned();
    let printed = ok(&[
        "rigs",
        "scenes/calibrated/paper_table3_slow_noise_report.json",
        "scenes/calibrated/paper_table3_combined_report.json",
        "scenes/calibrated/paper_table3_report.json",
        "--draws",
        "2",
        "--seeds",
        "0",
        "--out",
        &set,
    ]);
    assert!(printed.contains("2 models, 4 rigs × 1 seeds"), "{printed}");
    assert!(
        printed.contains("paper_table3: ") && printed.contains("weight 0.000"),
        "{printed}"
    );
    set
}

fn compare(set: &str, out: &Path, jobs: &str) -> String {
    ok(&[
        "compare",
        SCENE,
        "--law",
        "mpc3",
        "--law",
        "mpc3:solver=qp",
        "--rigs",
        set,
        "--set",
        "duration_s=6",
        "--jobs",
        jobs,
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn compare_writes_its_files_the_same_on_any_threads_and_the_worst_rig_reruns() {
    let dir = scratch("compare");
    let set = small_set(&dir);
    let (one, two) = (dir.join("one"), dir.join("two"));
    let table = compare(&set, &one, "1");
    compare(&set, &two, "2");
    assert!(table.contains("| 0 vs 1 |"), "{table}");
    for f in [
        "compare.json",
        "runs.csv",
        "worst_law0_vs_law1.toml",
        "worst_law1_vs_law0.toml",
    ] {
        let (a, b) = (one.join(f), two.join(f));
        let (a, b) = (
            std::fs::read_to_string(a).unwrap(),
            std::fs::read_to_string(b).unwrap(),
        );
        // The files name their folder; otherwise the same bytes.
        assert_eq!(a.replace("/one/", "/"), b.replace("/two/", "/"), "{f}");
    }
    assert!(one.join("compare_law0_vs_law1.png").is_file());
    assert_eq!(
        std::fs::read_to_string(one.join("runs.csv"))
            .unwrap()
            .lines()
            .count(),
        1 + 8
    );

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(one.join("compare.json")).unwrap()).unwrap();
    for v in json["verdicts"].as_array().unwrap() {
        let a = v["a"].as_u64().unwrap() as usize;
        let worst = &v["worst"];
        let seed = worst["seed"].to_string();
        let mut args = vec![
            "run".to_string(),
            SCENE.into(),
            "--plant".into(),
            v["worst_file"].as_str().unwrap().into(),
            "--seed".into(),
            seed,
            "--json".into(),
            "--set".into(),
            "duration_s=6".into(),
        ];
        for k in json["laws"][a]["keys"].as_array().unwrap() {
            args.push("--set".into());
            args.push(k.as_str().unwrap().into());
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let run: serde_json::Value = serde_json::from_str(&ok(&args)).unwrap();
        assert_eq!(run["ise"]["x"], worst["a"]["ise"][0], "{args:?}");
        assert_eq!(run["ise"]["y"], worst["a"]["ise"][1], "{args:?}");
    }
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let dir = scratch("compare-bad");
    let set = small_set(&dir);
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    let run = |laws: &[&str], rigs: &str| {
        let mut args = vec!["compare", SCENE, "--rigs", rigs, "--out", out];
        for l in laws {
            args.extend(["--law", l]);
        }
        ballplate(&args)
    };
    assert_bad_input(&run(&["mpc3", "mpcx"], &set), &["mpcx", "neither a preset"]);
    assert_bad_input(
        &run(&["mpc3", "mpc3:solver=fast"], &set),
        &["solver", "fast"],
    );
    // A policy file that is not there is refused before any run, as `check` refuses it.
    assert_bad_input(
        &run(&["mpc3", "nothere.json"], &set),
        &["nothere.json", "policy"],
    );
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_string_lossy().into_owned()
    };
    assert_bad_input(
        &run(&["mpc3", "pd"], &write("empty.toml", "")),
        &["empty.toml", "seeds"],
    );
    assert_bad_input(
        &run(&["mpc3", "pd"], &write("broken.toml", "seeds = [0\n")),
        &["broken.toml"],
    );
    let text = std::fs::read_to_string(&set).unwrap();
    let unknown = text.replacen("[[model.draw]]\n\"plant.", "[[model.draw]]\n\"plant.x", 1);
    assert_bad_input(
        &run(&["mpc3", "pd"], &write("unknown.toml", &unknown)),
        &["unknown.toml", "plant.x", "no interval"],
    );
    let far = text.replacen(
        "[[model.draw]]\n\"plant.ball.rolling_resistance\" = ",
        "[[model.draw]]\n\"plant.ball.rolling_resistance\" = -1.0 #",
        1,
    );
    assert_bad_input(
        &run(&["mpc3", "pd"], &write("far.toml", &far)),
        &["far.toml", "rolling_resistance", "outside"],
    );
    assert!(!Path::new(out).join("compare.json").exists());
    assert_bad_input(
        &ballplate(&["rigs", "scenes/paper/fig05_mpc3.toml", "--out", out]),
        &["fig05_mpc3.toml", "calibration report"],
    );
}
