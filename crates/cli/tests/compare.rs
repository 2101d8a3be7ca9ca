//! `ballplate rigs` and `ballplate compare` from the command line: a small set written from the
//! committed reports, two laws over it on a short Figure 5 scene, the same files whatever the
//! number of threads, the worst rig rerun by `ballplate run` bit for bit, and bad input as one
//! line with exit 2; shards run apart and merged, and a comparison killed (SIGKILL) and rerun,
//! each give the files of one uninterrupted run.

mod common;

use common::{assert_bad_input, ballplate, kill_once_journaled, scratch, stdout as ok};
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
        "--rule",
        "tables",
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
    assert_bad_input(
        &ballplate(&[
            "rigs",
            "scenes/calibrated/paper_table3_report.json",
            "--rule",
            "nope",
            "--out",
            out,
        ]),
        &["--rule", "nope", "ledger or tables"],
    );
    // A report whose calibration file is gone: the lab its model was fitted on is unknown.
    let report = std::fs::read_to_string(
        common::repo().join("scenes/calibrated/paper_table3_slow_noise_report.json"),
    )
    .unwrap();
    let mut report: serde_json::Value = serde_json::from_str(&report).unwrap();
    report["calibration"] = "scenes/calibration/gone.toml".into();
    let gone = write("gone_report.json", &report.to_string());
    assert_bad_input(
        &ballplate(&["rigs", &gone, "--out", out]),
        &["gone_report.json", "key calibration", "gone.toml"],
    );
}

/// The comparison's arguments over `set` into `out`, as one list.
fn compare_args<'a>(
    set: &'a str,
    out: &'a str,
    duration: &'a str,
    laws: &[&'a str],
) -> Vec<&'a str> {
    let mut args = vec![
        "compare", SCENE, "--rigs", set, "--set", duration, "--out", out,
    ];
    for l in laws {
        args.extend(["--law", *l]);
    }
    args
}

/// The files of a finished comparison in `dir`, the folder's name taken out.
fn outputs(dir: &Path) -> Vec<String> {
    let name = format!("/{}/", dir.file_name().unwrap().to_str().unwrap());
    ["compare.json", "runs.csv", "worst_law0_vs_law1.toml"]
        .iter()
        .map(|f| {
            std::fs::read_to_string(dir.join(f))
                .unwrap()
                .replace(&name, "/")
        })
        .collect()
}

#[test]
fn shards_run_as_separate_processes_merge_into_the_whole_comparison() {
    let dir = scratch("compare-shards");
    let set = small_set(&dir);
    let laws = ["mpc3", "pd"];
    let path = |n: &str| dir.join(n).to_string_lossy().into_owned();
    let whole = path("whole");
    ok(&compare_args(&set, &whole, "duration_s=6", &laws));
    let shards: Vec<String> = (0..3).map(|i| path(&format!("task{i}"))).collect();
    for (i, out) in shards.iter().enumerate() {
        let shard = format!("{i}/3");
        let mut args = compare_args(&set, out, "duration_s=6", &laws);
        args.extend(["--shard", &shard]);
        let printed = ok(&args);
        assert!(printed.contains(&format!("shard {i}/3: ")), "{printed}");
        assert!(!Path::new(out).join("compare.json").exists());
    }
    let merged = path("merged");
    let merge = |dirs: &[&String]| {
        let mut args = compare_args(&set, &merged, "duration_s=6", &laws);
        args.push("--merge");
        args.extend(dirs.iter().map(|d| d.as_str()));
        args.iter()
            .map(ToString::to_string)
            .collect::<Vec<String>>()
    };
    let run = |args: Vec<String>| {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        ballplate(&args)
    };
    let s = &shards;
    assert_bad_input(&run(merge(&[&s[0], &s[2]])), &["shard 1/3 is missing"]);
    let mut twice = std::fs::read_dir(&s[1])
        .unwrap()
        .flatten()
        .map(|e| e.path());
    let journal = twice
        .find(|p| p.to_string_lossy().ends_with(".journal.jsonl"))
        .unwrap();
    std::fs::copy(
        &journal,
        Path::new(&s[2]).join(journal.file_name().unwrap()),
    )
    .unwrap();
    assert_bad_input(
        &run(merge(&[&s[0], &s[1], &s[2]])),
        &["shard 1/3 is given twice"],
    );
    std::fs::remove_file(Path::new(&s[2]).join(journal.file_name().unwrap())).unwrap();
    // The shards of another comparison (other `--set` keys) are not mixed in.
    let mut other = compare_args(&set, &merged, "duration_s=5", &laws);
    other.extend(["--merge", &s[0], &s[1], &s[2]]);
    assert_bad_input(
        &ballplate(&other),
        &["compare_0_of_3.journal.jsonl", "another sweep"],
    );
    assert!(!Path::new(&merged).join("compare.json").exists());

    let out = run(merge(&[&s[0], &s[1], &s[2]]));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(outputs(Path::new(&merged)), outputs(Path::new(&whole)));
}

#[test]
fn a_comparison_killed_and_rerun_writes_the_files_of_an_uninterrupted_one() {
    let dir = scratch("compare-kill");
    let set = small_set(&dir);
    let laws = ["mpc3", "pd", "lqr2"];
    let path = |n: &str| dir.join(n).to_string_lossy().into_owned();
    let (whole, out) = (path("whole"), path("out"));
    ok(&compare_args(&set, &whole, "duration_s=20", &laws));

    let journal = Path::new(&out).join("compare.journal.jsonl");
    let mut args = compare_args(&set, &out, "duration_s=20", &laws);
    args.extend(["--jobs", "1"]);
    let kept = kill_once_journaled(&args, &journal, 2);
    assert!((2..12).contains(&kept), "{kept} journal lines");
    assert!(!Path::new(&out).join("compare.json").exists());

    // A line cut short, as a kill during its write leaves it, costs that run only.
    let mut text = std::fs::read_to_string(&journal).unwrap();
    let cut = text.lines().last().unwrap()[..40].to_string();
    text.push_str(&cut);
    std::fs::write(&journal, text).unwrap();
    let rerun = ballplate(&args);
    assert!(
        rerun.status.success(),
        "{}",
        String::from_utf8_lossy(&rerun.stderr)
    );
    let err = String::from_utf8_lossy(&rerun.stderr);
    assert!(
        err.contains(&format!("resuming: {kept} of 12 runs already done")),
        "{err}"
    );
    assert!(err.contains("1 incomplete line(s) dropped"), "{err}");
    assert!(!journal.exists());
    assert_eq!(outputs(Path::new(&out)), outputs(Path::new(&whole)));
}
