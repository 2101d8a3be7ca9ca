//! The design model apart from the plant: a plant that differs from `[model]` runs the gains
//! designed on `[model]` (a model mismatch), and only `[model]` changes the gains.

use ballplate_lab::controller::plan;
use ballplate_lab::overrides::{Override, parse_scene};
use ballplate_lab::{End, RunResult, Scene, run};
use std::path::PathBuf;

/// MPC3 on the twin's default plant (the ideal lab: no lean, no lag, no backlash, so the ball
/// comes to rest where the loop puts it), with `overrides`.
fn mpc3(overrides: &[(&str, toml::Value)]) -> Scene {
    let path = PathBuf::from("mpc3_ideal_lab.toml");
    let text = "[controller]\npreset = \"mpc3\"\n";
    let overrides: Vec<Override> = overrides
        .iter()
        .map(|(k, v)| Override {
            key: (*k).into(),
            value: v.clone(),
        })
        .collect();
    parse_scene(text, &path, &overrides).unwrap_or_else(|e| panic!("{e}"))
}

/// The loop's gains, filters, limits and PWM scaling, as one comparable text.
fn gains(scene: &Scene) -> String {
    format!("{:?}", plan(scene).unwrap().loop_config)
}

fn completed(scene: &Scene) -> RunResult {
    let r = run(scene, None).unwrap();
    assert_eq!(r.end, End::Completed, "{}", scene.name);
    r
}

#[test]
fn a_plant_linkage_other_than_the_model_keeps_the_nominal_gains_and_tilts_the_plate_less() {
    let nominal = mpc3(&[]);
    // 20 % less arm: the plate tilts 20 % less per degree of servo arm than the design assumes.
    let arm = 0.8 * nominal.plant.linkage.arm_m;
    let short = mpc3(&[("plant.linkage.arm_m", toml::Value::Float(arm))]);
    assert_eq!(gains(&short), gains(&nominal));
    // Only the model redesigns: the same arm in `[model]` changes the gains.
    let redesigned = mpc3(&[("model.arm_m", toml::Value::Float(arm))]);
    assert_ne!(gains(&redesigned), gains(&nominal));

    let (a, b) = (completed(&nominal), completed(&short));
    assert_ne!(a.metrics.ise, b.metrics.ise);
    // Eq. 11-12 without sin ϕ ≈ ϕ, on the plant's linkage: sin α = (d / L_x) sin ϕ, to
    // rounding (the trace stores both angles as computed, in f64).
    let ratio = arm / short.plant.linkage.rod_x_m;
    let worst = b
        .trace
        .iter()
        .map(|r| ((ratio * r.u_actual[0].sin()).asin() - r.plate_tilt[0]).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "plate tilt off eq. 11 by {worst} rad");
    let moved = b
        .trace
        .iter()
        .filter(|r| r.u_actual[0].abs() > 0.01)
        .count();
    assert!(moved > 100, "the x arm hardly moved ({moved} rows)");
}

#[test]
fn a_panel_that_reads_10_percent_long_keeps_the_gains_and_holds_the_ball_short_of_the_set_point() {
    let nominal = mpc3(&[]);
    let long = mpc3(&[("plant.panel.scale_error", toml::Value::Float(0.1))]);
    assert_eq!(gains(&long), gains(&nominal));
    // Without rolling resistance nothing stalls the ball short of where the loop puts it.
    let long = mpc3(&[
        ("plant.panel.scale_error", toml::Value::Float(0.1)),
        ("plant.ball.rolling_resistance", toml::Value::Float(0.0)),
    ]);
    let r = completed(&long);
    // MPC3 estimates a constant disturbance (eq. 19-22), so it holds the *reading* at the
    // set-point: the ball rests at x_sp / (1 + s). Over the last 2 s of the first 10 s hold the
    // ball has settled (to a tenth of the 9 % offset), and the reading is (1 + s) times the
    // truth (to 0.05 mm: the panel's noise averaged over the window).
    let hold: Vec<_> = r
        .trace
        .iter()
        .filter(|row| (8.0..10.0).contains(&row.t))
        .collect();
    for axis in 0..2 {
        let sp = hold[0].setpoint[axis];
        assert!(sp.abs() > 0.005, "first set-point too small on axis {axis}");
        let mean = hold.iter().map(|row| row.true_pos[axis]).sum::<f64>() / hold.len() as f64;
        let want = sp / 1.1;
        let read = hold.iter().map(|row| row.filtered_pos[axis]).sum::<f64>() / hold.len() as f64;
        assert!(
            (read - 1.1 * mean).abs() < 5e-5,
            "axis {axis}: reading {read} m for a ball at {mean} m"
        );
        assert!(
            (mean - want).abs() < 0.1 * (sp - want).abs(),
            "axis {axis}: ball at {mean} m, expected {want} m (set-point {sp} m)"
        );
    }
}
