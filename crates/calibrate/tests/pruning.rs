//! Skipping the runs that cannot change the search (`ballplate_calibrate::generation`) changes
//! nothing the calibration reports: the swarm and standard CMA-ES, each fitted with and
//! without it from the same seed, give the same fitted values, objective, intervals and
//! predictions, bit for bit, and reports that differ only in their count of skipped runs;
//! and the seed-by-seed objective is the whole evaluation's, bit for bit.

use ballplate_calibrate::{
    Calibration, Fit, Method, Weights, generation, objective, report::Report,
};

/// Four targets on two short scenes, two parameters, `seeds` noise seeds: across the bounds
/// the objective varies manyfold (a slow ball does not settle in time, a wrong flag), so some
/// candidates are decided before their last seed.
fn calibration(optimiser: &str, seeds: usize) -> Calibration {
    // A folder of its own per call: the tests run at once in one process.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = ballplate_lab::scratch::Scratch::new(&format!("ballplate-pruning-{n}"));
    let scene = |preset: &str, x: f64| {
        format!(
            "duration_s = 2.5\nseed = 3\n[controller]\npreset = \"{preset}\"\n[setpoints]\n\
             kind = \"steps\"\nsteps = [{{ t_s = 0.0, x_mm = {x}, y_mm = -15.0 }}]\n"
        )
    };
    std::fs::write(dir.join("mpc3.toml"), scene("mpc3", 30.0)).unwrap();
    std::fs::write(dir.join("lqr2.toml"), scene("lqr2", -25.0)).unwrap();
    let text = format!(
        "[objective]\nseeds = {seeds}\n[optimiser]\n{optimiser}\n\
         [[fit]]\nkey = \"plant.ball.rolling_resistance\"\nmin = 0.0002\nmax = 0.003\n\
         [[fit]]\nkey = \"plant.ball.viscous_rolling_s\"\nmin = 0.0\nmax = 1.0\n\
         [[target]]\nscene = \"mpc3.toml\"\nmetric = \"ise.x\"\nvalue = 150.0\n\
         [[target]]\nscene = \"mpc3.toml\"\nmetric = \"overshoot_pct.x\"\nvalue = 5.0\n\
         [[target]]\nscene = \"lqr2.toml\"\nmetric = \"ise.x\"\nvalue = 120.0\n\
         [[target]]\nscene = \"mpc3.toml\"\nmetric = \"settles.x\"\nvalue = true\n"
    );
    Calibration::parse(&text, &dir.join("cal.toml"), &[]).unwrap()
}

fn fit(cal: &Calibration, prune: bool) -> Fit {
    let mut cal = cal.clone();
    cal.prune = prune;
    ballplate_calibrate::calibrate(&cal, 4, Some(2), &|_| {}).unwrap()
}

/// The report's JSON without the count of what was skipped.
fn report_without_skips(cal: &Calibration, fit: &Fit) -> serde_json::Value {
    let mut json = Report::new(cal, fit).unwrap().to_json().unwrap();
    let obj = json.as_object_mut().unwrap();
    obj.remove("pruned").unwrap();
    obj.remove("skipped_runs").unwrap();
    json
}

fn assert_same_fit(cal: &Calibration) {
    let pruned = fit(cal, true);
    let full = fit(cal, false);
    assert!(
        pruned.pruned > 0 && pruned.skipped_runs > 0,
        "nothing was decided early: {} evaluations",
        pruned.evaluations
    );
    assert_eq!((full.pruned, full.skipped_runs), (0, 0));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
    assert_eq!(bits(&pruned.values), bits(&full.values));
    assert_eq!(pruned.objective.to_bits(), full.objective.to_bits());
    assert_eq!(pruned.evaluations, full.evaluations);
    assert_eq!(
        format!("{:?}", pruned.intervals),
        format!("{:?}", full.intervals)
    );
    assert_eq!(
        format!("{:?}", pruned.predictions),
        format!("{:?}", full.predictions)
    );
    assert_eq!(
        report_without_skips(cal, &pruned),
        report_without_skips(cal, &full)
    );
    // The count of skipped runs is in the report: seeds left × the scenes a seed runs.
    let json = Report::new(cal, &pruned).unwrap().to_json().unwrap();
    assert_eq!(json["skipped_runs"], pruned.skipped_runs);
    assert_eq!(pruned.skipped_runs % objective::runs_per_seed(cal), 0);
}

#[test]
fn the_swarm_fits_the_same_with_and_without_pruning() {
    // A particle is decided once its first seed's cost passes K times its best: with two
    // seeds, the particles that overshoot into the costly corner early on.
    let cal = calibration("method = \"swarm\"\nparticles = 8\niterations = 5", 2);
    assert_eq!(cal.method, Method::Swarm);
    assert_same_fit(&cal);
}

#[test]
fn standard_cmaes_fits_the_same_with_and_without_pruning() {
    let cal = calibration(
        "method = \"cmaes\"\nweights = \"positive\"\nparticles = 6\niterations = 3",
        3,
    );
    assert_eq!(cal.weights, Weights::Positive);
    assert_same_fit(&cal);
}

#[test]
fn active_cmaes_is_never_pruned() {
    let cal = calibration("method = \"cmaes\"\nparticles = 6\niterations = 1", 3);
    let f = fit(&cal, true);
    assert_eq!((f.pruned, f.skipped_runs), (0, 0));
}

#[test]
fn the_seed_by_seed_objective_is_the_whole_evaluations() {
    let cal = calibration("method = \"swarm\"\nparticles = 2\niterations = 1", 3);
    let x = [0.0011, 0.3];
    let whole = objective::evaluate(&cal, &x).unwrap();
    for (k, j) in whole.per_seed.iter().enumerate() {
        assert_eq!(
            objective::seed_objective(&cal, &x, k).unwrap().to_bits(),
            j.to_bits()
        );
    }
    let journal = ballplate_calibrate::Journal::in_memory();
    let by_seeds = generation::objective(&cal, &x, &journal, &|| Ok(())).unwrap();
    assert_eq!(by_seeds.to_bits(), whole.objective.to_bits());
    // A bound below every candidate decides each after its first seed, with a lower bound
    // that is below its value and above the bound.
    let points = vec![x.to_vec(), vec![0.0025, 0.7]];
    let outcomes = generation::evaluate(
        &cal,
        &points,
        generation::Bound::OwnBest(&[0.0, 0.0]),
        &ballplate_calibrate::Journal::in_memory(),
        &|| Ok(()),
    )
    .unwrap();
    for (o, p) in outcomes.iter().zip(&points) {
        let full = objective::evaluate(&cal, p).unwrap().objective;
        assert!(o.pruned && o.value > 0.0 && o.value <= full, "{o:?} {full}");
        assert_eq!(o.skipped_runs, 2 * objective::runs_per_seed(&cal));
    }
}
