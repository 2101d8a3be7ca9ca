//! A law of a few lines in the paper's loop: the cascade of `ballplate_lqi::cascade` runs on the
//! twin through `drive`, and comes through a dead panel axis and a ball lost and found with no
//! code of its own for either — the loop levels what it must and restarts the law with it.

use ballplate_control::ControlLoop;
use ballplate_lab::controller::loop_settings;
use ballplate_lab::overrides::load_scene;
use ballplate_lab::{RunResult, Scene, Twin, drive, run};
use ballplate_lqi::cascade::Cascade;
use std::path::PathBuf;

/// The gains of the cascade committed as the example (`custom_controller --law cascade`).
const CASCADE: Cascade = Cascade { k_p: 2.0, k_v: 2.5 };

fn scene(path: &str) -> Scene {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path);
    load_scene(&p, &[]).unwrap()
}

fn cascade_on(scene: &Scene) -> RunResult {
    let mut control = ControlLoop::with_law(loop_settings(scene).unwrap(), CASCADE);
    let mut twin = Twin::new(scene, None).unwrap();
    twin.set_controller_name("cascade");
    drive(&mut twin, &mut control, None).unwrap()
}

/// Mean |error| on `axis` over the last `seconds` of the run, mm.
fn final_error_mm(r: &RunResult, axis: usize, seconds: f64) -> f64 {
    let end = r.duration_s;
    let rows: Vec<_> = r.trace.iter().filter(|row| row.t > end - seconds).collect();
    rows.iter()
        .map(|row| (row.true_pos[axis] - row.setpoint[axis]).abs() * 1e3)
        .sum::<f64>()
        / rows.len() as f64
}

#[test]
fn the_cascade_tracks_figure_5_with_a_lower_ise_than_mpc3() {
    let fig5 = scene("scenes/paper/fig05_mpc3.toml");
    let cascade = cascade_on(&fig5);
    let mpc3 = run(&fig5, None).unwrap();
    let (c, m) = (&cascade.metrics.ise, &mpc3.metrics.ise);
    println!(
        "ISE cascade {:.1} / {:.1}, MPC3 {:.1} / {:.1}",
        c.x, c.y, m.x, m.y
    );
    assert!(cascade.metrics.completed);
    assert_eq!(cascade.controller, "cascade");
    assert!(c.x + c.y < m.x + m.y, "cascade {c:?} vs MPC3 {m:?}");
}

#[test]
fn a_dead_axis_is_levelled_and_the_other_axis_held() {
    // At 8 s the panel's x axis reads 0 for 3 s.
    let r = cascade_on(&scene("scenes/faults/mpc3_panel_dead_axis.toml"));
    assert!(r.metrics.completed, "{:?}", r.end);
    let dead: Vec<_> = r
        .trace
        .iter()
        .filter(|row| row.flags.dead_axis[0])
        .collect();
    assert!(!dead.is_empty(), "the loop never flagged the dead axis");
    assert!(r.trace.iter().all(|row| !row.flags.dead_axis[1]));
    // While x is dead its servo goes level (within the Δu limits, so from the period after the
    // flag on) and y keeps control.
    let last = dead.last().unwrap();
    assert!(
        last.u_cmd[0].abs() < 1e-6,
        "x servo not level: {}",
        last.u_cmd[0]
    );
    assert!(dead.iter().all(|row| row.kalman[2].is_finite()));
    // After the axis reads again the ball goes back to the set-point on both axes.
    for axis in 0..2 {
        let e = final_error_mm(&r, axis, 2.0);
        assert!(e < 3.0, "axis {axis}: {e:.2} mm off at the end");
    }
}

#[test]
fn a_ball_lost_and_found_levels_the_plate_and_is_tracked_again() {
    // At 8 s the ball is lifted 30 mm for 1 s and dropped.
    let r = cascade_on(&scene("scenes/faults/mpc3_ball_lift.toml"));
    assert!(r.metrics.completed, "{:?}", r.end);
    let lost: Vec<_> = r.trace.iter().filter(|row| row.flags.ball_lost).collect();
    assert!(!lost.is_empty(), "the loop never declared the ball lost");
    // While lost: no estimate, the plate levelled.
    let last = lost.last().unwrap();
    assert!(last.kalman.iter().all(|v| v.is_nan()), "{:?}", last.kalman);
    assert!(
        last.u_cmd.iter().all(|u| u.abs() < 1e-6),
        "{:?}",
        last.u_cmd
    );
    // Found again: an estimate, and the ball back at the set-point.
    let after = r
        .trace
        .iter()
        .filter(|row| row.t > last.t)
        .find(|row| !row.kalman[0].is_nan());
    assert!(after.is_some(), "the ball was never re-acquired");
    for axis in 0..2 {
        let e = final_error_mm(&r, axis, 2.0);
        assert!(e < 3.0, "axis {axis}: {e:.2} mm off at the end");
    }
}
