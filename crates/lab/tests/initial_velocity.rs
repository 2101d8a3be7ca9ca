//! `initial.velocity_mm_s`: a ball flicked on the level plate, with no rolling resistance, rolls
//! on at that velocity in a straight line, x(t) = x₀ + v t (eq. 9 with zero tilt: no
//! acceleration).

use ballplate_lab::overrides::parse_scene;
use ballplate_lab::session::{Command, Twin};
use std::path::Path;

#[test]
fn a_flicked_ball_on_the_level_plate_rolls_at_its_start_velocity() {
    let text = "[controller]\npreset = \"mpc3\"\n[initial]\nball_mm = [-20.0, 10.0]\n\
                velocity_mm_s = [60.0, -40.0]\n[plant.ball]\nrolling_resistance = 0.0\n";
    let scene = parse_scene(text, Path::new("flick.toml"), &[]).unwrap();
    let mut twin = Twin::new(&scene, Some(0)).unwrap();
    let (v, x0) = ([0.060, -0.040], [-0.020, 0.010]);
    for _ in 0..10 {
        twin.step(Command::ServoAngles([0.0, 0.0]), None);
    }
    let t = twin.truth();
    // Rapier integrates in f32: 1e-5 is some ten times what 500 steps of its rounding leave
    // (2.5e-6 m/s, 2.4e-7 m when this was written), far below a launch gone wrong.
    for n in 0..2 {
        assert!(
            (t.ball_plate_vel[n] - v[n]).abs() < 1e-5,
            "{:?}",
            t.ball_plate_vel
        );
        assert!(
            (t.ball_plate_pos[n] - (x0[n] + v[n] * t.t)).abs() < 1e-5,
            "{:?}",
            t.ball_plate_pos
        );
    }
    // At rest by default, and refused with a drop or beyond ±2 m/s.
    let rest = parse_scene(
        "[controller]\npreset = \"mpc3\"\n",
        Path::new("rest.toml"),
        &[],
    )
    .unwrap();
    assert_eq!(rest.initial.velocity_mm_s, [0.0, 0.0]);
    for bad in [
        "velocity_mm_s = [2500.0, 0.0]",
        "velocity_mm_s = [10.0, 0.0]\ndrop_mm = 5.0",
    ] {
        let text = format!("[controller]\npreset = \"mpc3\"\n[initial]\n{bad}\n");
        let e = parse_scene(&text, Path::new("bad.toml"), &[])
            .err()
            .unwrap();
        assert!(e.0.contains("initial.velocity_mm_s"), "{}", e.0);
    }
}
