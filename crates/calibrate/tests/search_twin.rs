//! `[optimiser.search_twin]`: the search judges its candidates on the cheaper twin and nothing
//! else does. The search with it is, bit for bit, the search of the same file whose scenes are
//! all set to that twin's physics; the report at the plant it ends at is, bit for bit, the
//! assessment of that plant on the scenes' own twin.

use ballplate_calibrate::{self as calibrate, Calibration, objective};
use ballplate_lab::overrides::Override;

const SEARCH_TWIN: &str = "[optimiser.search_twin]\ndt_s = 0.0025\nsolver_iterations = 1\n";

/// Two targets on a short MPC3 scene, two parameters, two noise seeds, a few generations of
/// CMA-ES; `extra` is appended to the file and `base` applies to every scene (as `--set`).
fn calibration(extra: &str, base: &[Override]) -> Calibration {
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = ballplate_lab::scratch::Scratch::new(&format!("ballplate-search-twin-{n}"));
    std::fs::write(
        dir.join("mpc3.toml"),
        "duration_s = 2.5\nseed = 3\n[controller]\npreset = \"mpc3\"\n[setpoints]\n\
         kind = \"steps\"\nsteps = [{ t_s = 0.0, x_mm = 30.0, y_mm = -15.0 }]\n",
    )
    .unwrap();
    let text = format!(
        "[objective]\nseeds = 2\n[optimiser]\nmethod = \"cmaes\"\nparticles = 4\niterations = 2\n\
         [[fit]]\nkey = \"plant.ball.rolling_resistance\"\nmin = 0.0002\nmax = 0.003\n\
         [[fit]]\nkey = \"plant.servo.lag_s\"\nmin = 0.0\nmax = 0.08\n\
         [[target]]\nscene = \"mpc3.toml\"\nmetric = \"ise.x\"\nvalue = 150.0\n\
         [[target]]\nscene = \"mpc3.toml\"\nmetric = \"ise.y\"\nvalue = 90.0\n{extra}"
    );
    Calibration::parse(&text, &dir.join("cal.toml"), base).unwrap()
}

fn set(key: &str, value: toml::Value) -> Override {
    Override {
        key: key.into(),
        value,
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn the_search_runs_on_the_search_twin_and_the_report_on_the_scenes_own() {
    let with = calibration(SEARCH_TWIN, &[]);
    let forced = calibration(
        "",
        &[
            set("plant.physics.dt_s", toml::Value::Float(0.0025)),
            set("plant.physics.solver_iterations", toml::Value::Integer(1)),
        ],
    );
    let own = calibration("", &[]);
    let quiet = |_: calibrate::Progress| {};
    let (at, value, _) = calibrate::search(&with, 2, Some(2), &quiet).unwrap();
    let (forced_at, forced_value, _) = calibrate::search(&forced, 2, Some(2), &quiet).unwrap();
    assert_eq!(bits(&at), bits(&forced_at));
    assert_eq!(value.to_bits(), forced_value.to_bits());
    // The twins differ: at that plant the scenes' own twin gives another objective.
    let on_own = objective::evaluate(&own, &at).unwrap().objective;
    assert_ne!(on_own.to_bits(), value.to_bits());

    let fit = calibrate::calibrate(&with, 2, Some(2), &quiet).unwrap();
    assert_eq!(bits(&fit.values), bits(&at));
    assert_eq!(fit.objective.to_bits(), on_own.to_bits());
    let assessed = calibrate::assess(&own, at.clone(), Some(2)).unwrap();
    // Its intervals, predictions and sensitivity are the assessment's of that plant.
    let of = |f: &calibrate::Fit| format!("{:?}", (&f.intervals, &f.predictions, &f.sensitivity));
    assert_eq!(of(&fit), of(&assessed));
    // The report says which twin the search judged on.
    let json = calibrate::report::Report::new(&with, &fit)
        .unwrap()
        .to_json()
        .unwrap();
    assert_eq!(json["search_twin"]["dt_s"], 0.0025);
    assert_eq!(json["search_twin"]["solver_iterations"], 1);
}

#[test]
fn a_search_twin_the_scenes_cannot_run_is_refused_in_one_line() {
    let dir = ballplate_lab::scratch::Scratch::new("ballplate-search-twin-bad");
    std::fs::write(
        dir.join("mpc3.toml"),
        "duration_s = 2.5\n[controller]\npreset = \"mpc3\"\n",
    )
    .unwrap();
    let file = |twin: &str| {
        format!(
            "[optimiser.search_twin]\n{twin}\n[[fit]]\nkey = \"plant.servo.lag_s\"\nmin = 0.0\n\
             max = 0.08\n[[target]]\nscene = \"mpc3.toml\"\nmetric = \"ise.x\"\nvalue = 150.0\n"
        )
    };
    let path = dir.join("cal.toml");
    for (twin, says) in [
        // 3 ms does not divide the 50 ms control period.
        (
            "dt_s = 0.003\nsolver_iterations = 1",
            "optimiser.search_twin.dt_s must be in (0, 0.01] s and divide the control period",
        ),
        (
            "dt_s = 0.0025\nsolver_iterations = 0",
            "optimiser.search_twin: ",
        ),
        ("dt_s = 0.0025", "missing field `solver_iterations`"),
    ] {
        let e = Calibration::parse(&file(twin), &path, &[]).unwrap_err().0;
        assert!(e.contains(says), "{twin}: {e}");
        assert!(e.starts_with(&path.display().to_string()), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }
}
