//! A dropped ball bounces per its restitution, and the high-rate recording shows it: the
//! apexes read back from the `.rrd` lie at e^(2n) h.

use ballplate_lab::overrides::{Override, load_scene};
use ballplate_lab::{Backend, RunOptions, run_with};
use ballplate_record::{Geometry, RunMeta, read_rrd_scalars, write_rrd_with_steps};

/// The highest point of each flight in a (t, height mm) series: runs of samples above
/// `floor_mm` (the ball off the plate), in time order.
fn apexes(series: &[(f64, f64)], floor_mm: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut current: Option<f64> = None;
    for &(_, h) in series {
        if h > floor_mm {
            current = Some(current.map_or(h, |c| c.max(h)));
        } else if let Some(c) = current.take() {
            out.push(c);
        }
    }
    out
}

/// Drops the study's ball from `h_mm` with restitution `e`, records at the physics rate, and
/// returns the recorded apexes (mm) after the release.
fn recorded_apexes(h_mm: f64, e: f64, dt_s: f64) -> Vec<f64> {
    let path = ballplate_tests::repo_path("scenes/studies/drop_level.toml");
    let set = |key: &str, v: f64| Override {
        key: key.into(),
        value: toml::Value::Float(v),
    };
    let scene = load_scene(
        &path,
        &[
            set("initial.drop_mm", h_mm),
            set("plant.ball.restitution", e),
            set("duration_s", 1.5),
            set("plant.physics.dt_s", dt_s),
        ],
    )
    .unwrap();
    let r = run_with(
        &scene,
        None,
        Backend::Sil,
        RunOptions {
            physics_rate: true,
            ..RunOptions::default()
        },
    )
    .unwrap();
    assert_eq!(r.end.as_str(), "completed");
    assert_eq!(r.steps.len() as u64, r.physics_steps, "one sample per step");
    let dir = std::env::temp_dir().join(format!("ballplate-bounce-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join(format!("drop_{h_mm}_{e}_{dt_s}.rrd"));
    let meta = RunMeta {
        scene_name: r.scene.clone(),
        controller: r.controller.clone(),
        seed: r.seed,
        scene_toml: String::new(),
        geometry: Geometry::default(),
    };
    write_rrd_with_steps(&rrd, &meta, &r.trace, &r.steps).unwrap();
    let height = read_rrd_scalars(&rrd, "physics/ball/height_mm").unwrap();
    assert_eq!(
        height.len(),
        r.steps.len(),
        "every step is in the recording"
    );
    // The release itself is the first "flight" (from h down): skip it.
    let a = apexes(&height, 0.02);
    eprintln!("measured: h {h_mm} mm, e {e}, dt {dt_s} s: apexes {a:?}");
    a.into_iter().skip(1).collect()
}

#[test]
fn recorded_bounce_apexes_lie_at_e_to_the_2n_times_h() {
    // (h mm, e, bounces that must match). At the twin's 1 ms step each rebound leaves with
    // about g·dt/2 = 5 mm/s less than e·v (the impact step's half step of gravity), which is
    // 1-2 % of the height for the first bounces here but grows as the bounces shrink, so the
    // test asks for the bounces whose speed stays above ≈ 0.3 m/s. Further down Rapier's
    // restitution, applied only in the first step of a new contact, loses whole bounces when
    // an impact spreads over two steps (measured: the third apex from 50 mm at e = 0.7 is
    // 2.5 mm, not 5.9 mm; scenes/studies/README.md).
    for (h_mm, e, bounces) in [(50.0, 0.7, 2), (20.0, 0.5, 1), (50.0, 0.5, 1)] {
        let a = recorded_apexes(h_mm, e, 0.001);
        assert!(
            a.len() > bounces,
            "only {} bounces recorded: {a:?}",
            a.len()
        );
        for (n, apex) in a.iter().take(bounces).enumerate() {
            let n = n as i32 + 1;
            let expected = e.powi(2 * n) * h_mm;
            // 5 %: the g·dt/2 deficit above is at most 2 % in speed for these bounces, and the
            // sampled apex lies within g dt²/8 ≈ 1 µm of the true one.
            assert!(
                (apex / expected - 1.0).abs() < 0.05,
                "bounce {n} from {h_mm} mm with e = {e}: apex {apex:.3} mm, e^(2n) h = {expected:.3} mm"
            );
        }
        // And the bounces die out: each recorded apex is lower than the one before.
        assert!(a.windows(2).all(|w| w[1] < w[0]), "{a:?}");
    }
}
