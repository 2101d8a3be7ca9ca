//! Comparisons with known answers, on a short Figure 5 scene over a small set drawn from the
//! committed reports: a law against itself has no winner (every margin 0), a law against a
//! copy with its gains halved wins exactly where its own runs, made again one by one, have the
//! lower ISE, and the worst rig's plant file reruns its row bit for bit.

use ballplate_lab::compare::{
    CompareInput, CompareOptions, Comparison, MakeRigs, Rule, compare, make_rigs,
};
use ballplate_lab::overrides::{self, Override, load_plant_file};
use ballplate_lab::scratch::Scratch;
use ballplate_lab::{ErrorKind, LabError, run};
use std::path::{Path, PathBuf};

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

const SCENE: &str = "scenes/paper/fig05_mpc3.toml";

/// Two draws of each plausible model, two seeds: 4 rigs, 8 cases.
fn small_set(dir: &Path) -> PathBuf {
    let reports = ["slow_noise", "combined"]
        .map(|m| repo(&format!("scenes/calibrated/paper_table3_{m}_report.json")));
    let selection = make_rigs(
        &MakeRigs {
            rule: Rule::Tables,
            reports: reports.to_vec(),
            draws: 2,
            seeds: vec![0, 1],
            seed: 3,
        },
        dir,
    )
    .unwrap();
    let path = dir.join("rigs.toml");
    std::fs::write(&path, selection.to_file("test").unwrap()).unwrap();
    path
}

fn short() -> Vec<Override> {
    vec![overrides::parse("duration_s=6").unwrap()]
}

/// `laws` compared on the short scene over `rigs` into `dir/out`.
fn compare_over(dir: &Path, laws: &[&str], rigs: &Path) -> Result<Comparison, LabError> {
    let laws: Vec<String> = laws.iter().map(ToString::to_string).collect();
    compare_into(&dir.join("out"), &laws, rigs, None)
}

/// `laws` compared on the short scene over `rigs` into `out`, on the host or (`pil`) the M4.
fn compare_into(
    out: &Path,
    laws: &[String],
    rigs: &Path,
    pil: Option<&Path>,
) -> Result<Comparison, LabError> {
    let sets = short();
    compare(&CompareOptions {
        input: CompareInput {
            scene: &repo(SCENE),
            laws,
            rigs,
            sets: &sets,
            out,
            jobs: Some(2),
            pil,
            own_laws: &[],
        },
        stop: None,
        build: "test".into(),
        progress: &|_, _| {},
        notice: &|_| {},
    })
}

fn compare_laws(dir: &Path, laws: &[&str]) -> Comparison {
    compare_over(dir, laws, &small_set(dir)).unwrap()
}

/// The ISE (x + y) of one run made on its own: the scene, the rig's plant, the `--set` keys,
/// the law's keys, the seed.
fn ise_alone(c: &Comparison, plant: &[Override], law: usize, seed: u64) -> f64 {
    let mut keys = plant.to_vec();
    keys.extend(c.sets.iter().cloned());
    keys.extend(c.laws[law].overrides.iter().cloned());
    let scene = overrides::load_scene(&c.scene, &keys).unwrap();
    let r = run(&scene, Some(seed)).unwrap();
    r.metrics.ise.x + r.metrics.ise.y
}

#[test]
fn a_law_against_itself_has_no_winner() {
    let dir = Scratch::new("ballplate-compare-itself");
    let c = compare_laws(&dir, &["mpc3", "mpc3"]);
    assert_eq!(c.rows.len(), 16);
    for v in &c.verdicts {
        assert_eq!(v.cases.len(), 8);
        assert!(
            v.cases
                .iter()
                .all(|k| k.margin == Some(0.0) && !k.a_beats && !k.b_beats)
        );
        assert_eq!((v.a_beats, v.b_beats), (0.0, 0.0));
        assert_eq!(v.margin_median, Some(0.0));
        assert_eq!(v.margin_range, [Some(0.0), Some(0.0)]);
    }
}

#[test]
fn a_law_beats_its_halved_copy_exactly_where_its_runs_are_better() {
    let dir = Scratch::new("ballplate-compare-halved");
    // PD (Table 2: k = 0.09, 0.07 °/mm) against itself with both gains halved.
    let c = compare_laws(&dir, &["pd", "pd:k=[0.045, 0.035]"]);
    let v = c.verdicts.iter().find(|v| (v.a, v.b) == (0, 1)).unwrap();
    let mut won = 0.0;
    for (i, case) in v.cases.iter().enumerate() {
        let s = i % c.seeds.len();
        let plant = &c.rigs[case.rig].plant;
        let (a, b) = (
            ise_alone(&c, plant, 0, case.seed),
            ise_alone(&c, plant, 1, case.seed),
        );
        // The comparison's rows are those runs, bit for bit.
        assert_eq!(c.row(0, case.rig, s).ise_sum(), Some(a));
        assert_eq!(c.row(1, case.rig, s).ise_sum(), Some(b));
        assert_eq!(case.a_beats, a < b, "case {i}: {a} against {b}");
        assert_eq!(case.margin, Some(a / b - 1.0));
        if a < b {
            won += case.weight;
        }
    }
    assert!(
        (v.a_beats - won).abs() < 1e-12,
        "{} against {won}",
        v.a_beats
    );
    assert!(
        v.a_beats > 0.5,
        "the halved copy should lose most rigs: {}",
        v.a_beats
    );
    let [lo, hi] = v.a_beats_interval;
    assert!(lo <= v.a_beats && v.a_beats <= hi && hi <= 1.0);
}

#[test]
fn the_worst_rigs_plant_file_reruns_its_row_bit_for_bit() {
    let dir = Scratch::new("ballplate-compare-worst");
    let c = compare_laws(&dir, &["mpc3", "mpc3:solver=qp"]);
    let mut checked = 0;
    for v in &c.verdicts {
        let w = v.worst.as_ref().expect("a worst rig");
        // The worst is the largest margin.
        let largest = v
            .cases
            .iter()
            .filter_map(|k| k.margin)
            .fold(f64::MIN, f64::max);
        assert_eq!(w.margin, Some(largest));
        let file = dir
            .join("out")
            .join(format!("worst_law{}_vs_law{}.toml", v.a, v.b));
        let plant = load_plant_file(&file).unwrap();
        assert_eq!(Some(ise_alone(&c, &plant, v.a, w.seed)), w.a.ise_sum());
        assert_eq!(Some(ise_alone(&c, &plant, v.b, w.seed)), w.b.ise_sum());
        checked += 1;
    }
    assert_eq!(checked, 2);
}

#[test]
fn bad_laws_and_sets_are_bad_input_in_one_line() {
    let dir = Scratch::new("ballplate-compare-bad");
    let rigs = small_set(&dir);
    let out = dir.join("out");
    let try_compare = |laws: &[&str], rigs: &Path| compare_over(&dir, laws, rigs).unwrap_err();
    let bad = |e: LabError, names: &[&str]| {
        assert_eq!(e.kind, ErrorKind::Input, "{e}");
        assert!(!e.message.contains('\n'), "{e}");
        for n in names {
            assert!(e.message.contains(n), "{e} does not name {n}");
        }
    };
    bad(try_compare(&["mpc3", "mpc9"], &rigs), &["mpc9", "preset"]);
    bad(try_compare(&["mpc3", "mpc3:solvr=qp"], &rigs), &["solvr"]);
    bad(try_compare(&["mpc3"], &rigs), &["two laws"]);
    let text = std::fs::read_to_string(&rigs).unwrap();
    let write = |name: &str, t: &str| {
        let p = dir.join(name);
        std::fs::write(&p, t).unwrap();
        p
    };
    bad(
        try_compare(&["mpc3", "pd"], &write("empty.toml", "")),
        &["empty.toml", "seeds"],
    );
    bad(
        try_compare(&["mpc3", "pd"], &write("broken.toml", "seeds = [0\n")),
        &["broken.toml"],
    );
    // A draw's key the model has no interval for, and one outside its interval.
    let unknown = text.replacen(
        "[[model.draw]]\n\"plant.ball.rolling_resistance\"",
        "[[model.draw]]\n\"plant.ball.rolling_resistanc\"",
        1,
    );
    assert_ne!(unknown, text);
    bad(
        try_compare(&["mpc3", "pd"], &write("unknown.toml", &unknown)),
        &[
            "unknown.toml",
            "plant.ball.rolling_resistanc",
            "no interval",
        ],
    );
    let far = text.replacen(
        "[[model.draw]]\n\"plant.ball.rolling_resistance\" = ",
        "[[model.draw]]\n\"plant.ball.rolling_resistance\" = 0.5 #",
        1,
    );
    bad(
        try_compare(&["mpc3", "pd"], &write("far.toml", &far)),
        &["far.toml", "plant.ball.rolling_resistance", "outside"],
    );
    assert!(!out.join("compare.json").exists());
}

#[test]
fn the_ledger_rule_gives_none_to_a_dominated_model_and_keeps_the_others_draws() {
    let dir = Scratch::new("ballplate-compare-ledger-rule");
    let reports = ["slow_noise", "combined"]
        .map(|m| repo(&format!("scenes/calibrated/paper_table3_{m}_report.json")))
        .to_vec();
    let make = |rule| {
        make_rigs(
            &MakeRigs {
                rule,
                reports: reports.clone(),
                draws: 2,
                seeds: vec![0],
                seed: 3,
            },
            &dir,
        )
        .unwrap()
    };
    let (ledger, tables) = (make(Rule::Ledger), make(Rule::Tables));
    // On the table claims the two tie (5 of 9 each); on the ledger, judged on each fitted
    // plant, the combined model holds a strict subset of what the slow-noise model holds.
    assert_eq!(tables.set.models.len(), 2);
    assert_eq!(ledger.set.models.len(), 1);
    let kept = &ledger.set.models[0];
    assert_eq!(kept.name, "paper_table3_slow_noise");
    assert_eq!((kept.weight, ledger.scores[1].weight), (1.0, 0.0));
    let reason = ledger.scores[1].reason.as_deref().unwrap();
    assert!(
        reason.starts_with("dominated by paper_table3_slow_noise"),
        "{reason}"
    );
    assert_eq!(ledger.scores[0].claims_of, 24);
    assert!(ledger.scores[0].claims_held > ledger.scores[1].claims_held);
    // The rule changes weights only: the kept model's draws are its draws under the other.
    assert_eq!(kept.draws, tables.set.models[0].draws);
    // Its plant is the lab it was fitted on: what its calibration held fixed
    // (`before_slow_noise.toml`: the breakaway ratio 2.0), under the fitted keys (its own slow
    // noise, not that file's 0).
    let value = |k: &str| kept.plant[k].as_float().unwrap();
    assert_eq!(value("plant.ball.breakaway_ratio"), 2.0);
    assert!(value("plant.panel.slow_noise_counts") > 10.0);
}

#[test]
fn the_same_set_gives_the_same_draws() {
    let (a, b) = (
        Scratch::new("ballplate-compare-draws-a"),
        Scratch::new("ballplate-compare-draws-b"),
    );
    let text = |d: &Path| std::fs::read_to_string(small_set(d)).unwrap();
    assert_eq!(text(&a), text(&b));
}

#[test]
fn a_stopped_comparison_resumes_to_the_files_of_an_uninterrupted_one() {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicBool, Ordering};
    static STOP: AtomicBool = AtomicBool::new(false);
    let dir = Scratch::new("ballplate-compare-resume");
    let rigs = small_set(&dir);
    let laws: Vec<String> = ["mpc3", "pd"].map(String::from).to_vec();
    let sets = short();
    let notices = Mutex::new(Vec::new());
    let run_into = |out: &Path, stop_after: Option<usize>| {
        compare(&CompareOptions {
            input: CompareInput {
                scene: &repo(SCENE),
                laws: &laws,
                rigs: &rigs,
                sets: &sets,
                out,
                jobs: Some(1),
                pil: None,
                own_laws: &[],
            },
            stop: stop_after.map(|_| &STOP),
            build: "test".into(),
            progress: &|n, _| {
                if stop_after.is_some_and(|k| n >= k) {
                    STOP.store(true, Ordering::SeqCst);
                }
            },
            notice: &|l| notices.lock().unwrap().push(l.to_string()),
        })
    };
    let (whole, resumed) = (dir.join("whole"), dir.join("resumed"));
    run_into(&whole, None).unwrap();
    let e = run_into(&resumed, Some(3)).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Interrupted, "{e}");
    assert!(resumed.join("compare.journal.jsonl").is_file());
    assert!(!resumed.join("compare.json").exists());
    STOP.store(false, Ordering::SeqCst);
    run_into(&resumed, None).unwrap();
    assert!(
        notices
            .lock()
            .unwrap()
            .iter()
            .any(|l| l.starts_with("resuming: 3 of 16")),
        "{:?}",
        notices.lock().unwrap()
    );
    assert!(!resumed.join("compare.journal.jsonl").exists());
    for f in ["compare.json", "runs.csv", "worst_law0_vs_law1.toml"] {
        let read = |d: &Path| std::fs::read_to_string(d.join(f)).unwrap();
        assert_eq!(
            read(&whole).replace("/whole/", "/"),
            read(&resumed).replace("/resumed/", "/"),
            "{f}"
        );
    }
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware's PIL images; .ci/run runs it"]
fn a_comparison_flown_on_the_m4_is_the_hosts_run_for_run() {
    // The presets' image, the constrained MPC's and a learned policy's, over the small set:
    // every run's row equals the host's bit for bit, and so does the verdict.
    let laws = ["mpc3", "mpc3:solver=qp", "scenes/policies/ars_linear.json"];
    let laws: Vec<String> = laws
        .iter()
        .map(|l| l.replace("scenes/", &format!("{}/", repo("scenes").display())))
        .collect();
    let dir = Scratch::new("ballplate-compare-pil");
    let rigs = small_set(&dir);
    let elf = ballplate_lab::pil::default_elf();
    let sil = compare_into(&dir.join("sil"), &laws, &rigs, None).unwrap();
    let pil = compare_into(&dir.join("pil"), &laws, &rigs, Some(&elf)).unwrap();
    assert_eq!((sil.backend, pil.backend), ("sil", "pil"));
    assert_eq!(sil.rows.len(), pil.rows.len());
    for (a, b) in sil.rows.iter().zip(&pil.rows) {
        assert_eq!(a.to_journal(), b.to_journal(), "run {}", a.index);
    }
    assert_eq!(format!("{:?}", sil.verdicts), format!("{:?}", pil.verdicts));
}

#[test]
fn a_callers_own_law_runs_in_the_comparison_as_it_runs_alone() {
    // The caller's law here is MPC3 flown by the caller (`ballplate_lab::run` on the run's
    // scene and seed): it must tie with the preset on every case, and its rows must be the
    // runs the caller's function made.
    let dir = Scratch::new("ballplate-compare-own");
    let rigs = small_set(&dir);
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let mine = |s: &ballplate_lab::Scene, seed: u64| {
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        run(s, Some(seed)).map_err(|e| e.to_string())
    };
    let own = [ballplate_lab::compare::OwnLaw {
        name: "mine",
        run: &mine,
    }];
    let laws = ["mine".to_string(), "mpc3".to_string()];
    let sets = short();
    let c = compare(&CompareOptions {
        input: CompareInput {
            scene: &repo(SCENE),
            laws: &laws,
            rigs: &rigs,
            sets: &sets,
            out: &dir.join("out"),
            jobs: Some(2),
            pil: None,
            own_laws: &own,
        },
        stop: None,
        build: "test".into(),
        progress: &|_, _| {},
        notice: &|_| {},
    })
    .unwrap();
    assert_eq!(calls.into_inner(), c.rows.len() / 2);
    let v = &c.verdicts[0];
    assert_eq!((v.a, v.b), (0, 1));
    for case in &v.cases {
        assert_eq!(case.margin, Some(0.0), "{case:?}");
    }
    // An own law's name that is neither given nor a preset is refused as any unknown law.
    let e = compare_over(&dir, &["yours", "mpc3"], &rigs).unwrap_err();
    assert!(e.to_string().contains("law `yours`"), "{e}");
}
