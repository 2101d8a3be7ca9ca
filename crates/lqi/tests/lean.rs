//! The LQI removes the steady-state offset a lean leaves with the paper's LQR2: on Figure 11's
//! scene with the rig tilted 2 mrad about the x axis (the ball pushed along y), the LQI's
//! steady-state error on y is below LQR2's, on the same plant, set-points and seed.

use ballplate_lab::controller::design_options;
use ballplate_lab::overrides::{self, load_scene};
use ballplate_lab::{Twin, drive, run};
use ballplate_lqi::Lqi;
use ballplate_lqi::design::{WEIGHTS, design_lqi};
use std::path::PathBuf;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

#[test]
fn lqi_leaves_less_steady_state_error_than_lqr2_under_a_lean() {
    let lean = overrides::parse("plant.plate.level_error_rad[1]=0.002").unwrap();
    let scene = load_scene(&repo("scenes/paper/fig11_lqr2.toml"), &[lean]).unwrap();

    let lqr2 = run(&scene, None).unwrap();

    let d = design_lqi(&design_options(&scene), &WEIGHTS).unwrap();
    let mut lqi = Lqi::new(&d.loop_config, d.gains);
    let mut twin = Twin::new(&scene, None).unwrap();
    twin.set_controller_name("lqi");
    let with_lqi = drive(&mut twin, &mut lqi, None).unwrap();

    let (e_lqr2, e_lqi) = (
        lqr2.metrics.steady_error_mm,
        with_lqi.metrics.steady_error_mm,
    );
    println!(
        "steady-state error, mm: LQR2 x {:.3} y {:.3}; LQI x {:.3} y {:.3}",
        e_lqr2.x, e_lqr2.y, e_lqi.x, e_lqi.y
    );
    assert_eq!(with_lqi.end.as_str(), "completed");
    assert_eq!(with_lqi.controller, "lqi");
    assert!(e_lqi.y < e_lqr2.y, "LQI {e_lqi:?} vs LQR2 {e_lqr2:?}");
}
