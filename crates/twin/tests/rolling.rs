//! Ball dynamics against the closed forms of eq. 9-14: frictionless rolling, the linkage,
//! rolling resistance and stiction, and a plate tilting under a resting ball.

mod common;

use ballplate_twin::{Plant, PlantParams, linkage};
use common::*;

/// Frictionless (μ_r = 0) rolling on fixed tilts 1-10° on both axes: ẍ = (5/7) g sin Φ (eq. 9)
/// and ÿ = (5/7) g sin Θ (eq. 10; on the x axis alone, so the cross joint's cos Φ is 1).
#[test]
fn frictionless_rolling_matches_five_sevenths_g_sin_tilt() {
    let mut p = frictionless();
    // 1 s at 10° covers 0.61 m: a 2 m plate keeps the ball on it (size changes nothing else).
    p.plate.width_m = 2.0;
    p.plate.height_m = 2.0;
    let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
    for deg in [1.0f64, 2.0, 5.0, 10.0] {
        let tilt = deg.to_radians();
        let expected = five_sevenths_g(&p) * tilt.sin();
        for axis in 0..2 {
            let mut angles = [0.0, 0.0];
            angles[axis] = tilt;
            let mut start = [0.0, 0.0];
            start[axis] = -0.8;
            plant.override_plate_tilt(Some(angles));
            plant.place_ball(start);
            let truths = hold(&mut plant, 1000);
            // Skip 10 ms while the freshly placed ball's contact settles.
            let a = fitted_acceleration(&truths[10..], axis);
            let other = fitted_acceleration(&truths[10..], 1 - axis);
            eprintln!(
                "measured: axis {axis} {deg}°: a/expected − 1 = {:.2e}",
                a / expected - 1.0
            );
            // 1 % is the bound; measured error is ~0.02 % (soft contact sink ~3 µm).
            assert!(
                (a / expected - 1.0).abs() < 0.01,
                "axis {axis} at {deg}°: a = {a}, expected {expected}"
            );
            assert!(
                other.abs() < 1e-3 * expected,
                "cross-axis acceleration {other}"
            );
        }
    }
}

/// The linkage maps ϕ → Φ by sin Φ = (d/L_x) sin ϕ (eq. 11) and θ → Θ by eq. 12, and the
/// small-angle slope reproduces C_x = 1.0189, C_y = 1.2453 (eq. 13-14).
#[test]
fn linkage_follows_eq_11_and_12() {
    let p = PlantParams::default();
    let l = &p.linkage;
    for deg in [-20.0f64, -7.5, 0.0, 3.0, 12.0, 20.0] {
        let u = deg.to_radians();
        let [phi, theta] = linkage::plate_tilt(l, [u, u]);
        assert!((phi.sin() - 0.024 / 0.165 * u.sin()).abs() < 1e-15);
        assert!((theta.sin() - 0.024 / 0.135 * u.sin()).abs() < 1e-15);
        let back = linkage::servo_for_tilt(l, [phi, theta]).unwrap();
        assert!((back[0] - u).abs() < 1e-12 && (back[1] - u).abs() < 1e-12);
    }
    let c = five_sevenths_g(&p) * [l.arm_m / l.rod_x_m, l.arm_m / l.rod_y_m][0];
    assert!((c - 1.0189).abs() < 5e-5, "C_x = {c}");
    let c = five_sevenths_g(&p) * l.arm_m / l.rod_y_m;
    assert!((c - 1.2453).abs() < 5e-5, "C_y = {c}");

    // The plant's plate follows the same map when its servos are set.
    let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
    let u = [10f64.to_radians(), -15f64.to_radians()];
    plant.set_servo_angles_now(u);
    let truth = plant.truth();
    assert_eq!(truth.plate_tilt, linkage::plate_tilt(l, u));
    // Positive ϕ tilts the plate so the ball heads to +x (eq. 13 sign): normal leans to +x.
    let n = linkage::plate_normal(linkage::plate_tilt(l, [0.1, 0.0]));
    assert!(n.x > 0.0 && n.y.abs() < 1e-15);
    let n = linkage::plate_normal(linkage::plate_tilt(l, [0.0, 0.1]));
    assert!(n.y > 0.0 && n.x.abs() < 1e-15);
}

/// Stiction: on a tilt with tan Φ < μ_r a ball at rest stays within 0.1 mm for 10 s.
#[test]
fn stiction_holds_a_resting_ball_below_the_rolling_resistance_slope() {
    let p = PlantParams::default();
    let mu = p.ball.rolling_resistance;
    for axis in 0..2 {
        let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
        let mut tilt = [0.0, 0.0];
        tilt[axis] = 0.9 * mu.atan();
        plant.override_plate_tilt(Some(tilt));
        let start = plant.truth().ball_plate_pos;
        let truths = hold(&mut plant, 10_000);
        let worst = truths
            .iter()
            .map(|s| (s.ball_plate_pos[0] - start[0]).hypot(s.ball_plate_pos[1] - start[1]))
            .fold(0.0, f64::max);
        eprintln!("measured: axis {axis}: creep {worst:.2e} m in 10 s at tan Φ = 0.9 μ_r");
        // The bound: 0.1 mm over 10 s.
        assert!(worst < 1e-4, "axis {axis}: ball crept {worst} m");
    }
}

/// Above the stiction slope the ball rolls at (5/7) g (sin Φ − μ_r cos Φ).
#[test]
fn rolling_resistance_slows_rolling_to_the_closed_form() {
    let mut p = PlantParams::default();
    p.ball.rolling_resistance = 0.01;
    let mu = p.ball.rolling_resistance;
    for (axis, deg) in [(0, 2.0f64), (1, 2.0), (0, 5.0), (1, 1.0)] {
        let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
        let tilt_rad = deg.to_radians();
        let mut tilt = [0.0, 0.0];
        tilt[axis] = tilt_rad;
        let mut start = [0.0, 0.0];
        start[axis] = -0.1;
        plant.override_plate_tilt(Some(tilt));
        plant.place_ball(start);
        // 0.5 s at 5° covers 0.1 m; 0.6 s at smaller tilts less.
        let steps = if deg > 3.0 { 500 } else { 600 };
        let truths = hold(&mut plant, steps);
        let expected = five_sevenths_g(&p) * (tilt_rad.sin() - mu * tilt_rad.cos());
        assert_rolls_at(
            &truths,
            axis,
            expected,
            &format!("axis {axis} {deg}° μ_r {mu}"),
        );
    }
}

/// Breakaway: with μ_s = 3 μ_r a resting ball stays on a tilt between the two slopes, and on a
/// steeper one it breaks away and then rolls against μ_r alone: (5/7) g (sin Φ − μ_r cos Φ),
/// three times the acceleration μ_s would leave at tan Φ = 4 μ_r.
#[test]
fn breakaway_holds_up_to_mu_s_and_then_rolls_against_mu_r() {
    let mut p = PlantParams::default();
    p.ball.rolling_resistance = 0.002;
    p.ball.static_rolling_resistance = Some(0.006);
    let (mu_r, mu_s) = (0.002f64, 0.006f64);
    for axis in 0..2 {
        let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
        let mut tilt = [0.0, 0.0];
        tilt[axis] = (0.5 * (mu_r + mu_s)).atan();
        plant.override_plate_tilt(Some(tilt));
        let start = plant.truth().ball_plate_pos;
        let truths = hold(&mut plant, 5_000);
        let end = truths.last().unwrap().ball_plate_pos;
        let creep = (end[0] - start[0]).hypot(end[1] - start[1]);
        // The no-creep bound of the stiction test above.
        assert!(creep < 1e-4, "axis {axis}: held ball crept {creep} m");

        let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
        let tilt_rad = (4.0 * mu_r).atan();
        let mut tilt = [0.0, 0.0];
        tilt[axis] = tilt_rad;
        plant.override_plate_tilt(Some(tilt));
        let truths = hold(&mut plant, 1_500);
        // μ_s would leave a third of this.
        let kinetic = five_sevenths_g(&p) * (tilt_rad.sin() - mu_r * tilt_rad.cos());
        assert_rolls_at(
            &truths,
            axis,
            kinetic,
            &format!("axis {axis} after breakaway"),
        );
    }
}

/// Runs the tilt-under-a-resting-ball experiment: level plate, ball at rest (settled), then
/// the x servo is commanded to a 3° plate tilt. Returns (fitted acceleration, expected).
fn tilt_under_resting_ball(p: &PlantParams) -> (f64, f64) {
    let mut plant = Plant::new(p, [-0.1, 0.0], 7).unwrap();
    let mut samples = [[0.0f32; 2]; PERIOD];
    for _ in 0..10 {
        plant.step_period([1150, 1100], &mut samples);
    }
    let settled = plant.truth();
    assert!(
        settled.ball_plate_vel[0].abs() < 1e-6,
        "ball not at rest: {settled:?}"
    );
    let servo = linkage::servo_for_tilt(&p.linkage, [3f64.to_radians(), 0.0]).unwrap();
    let pulse = p.servo.neutral_us[0] + servo[0].to_degrees() * p.servo.us_per_degree;
    let compare = [pulse.round() as u16, 1100];
    // The servo needs ≤ 20 ms to latch plus ~70 ms at the rate limit: 150 ms is ample.
    let mut truths = Vec::new();
    let mut one = [[0.0f32; 2]; 1];
    for _ in 0..650 {
        plant.step_period(compare, &mut one);
        truths.push(plant.truth());
    }
    let moving = &truths[150..];
    let tilt = moving[0].plate_tilt[0];
    assert!(
        moving.iter().all(|s| s.plate_tilt[0] == tilt),
        "plate still moving"
    );
    assert!(
        (tilt.to_degrees() - 3.0).abs() < 0.05,
        "tilt {}°",
        tilt.to_degrees()
    );
    let a = fitted_acceleration(moving, 0);
    (a, five_sevenths_g(p) * tilt.sin())
}

/// A ball resting on a level plate rolls away at (5/7) g sin Φ once the plate tilts to 3°
/// under it through the servos (needs contact recycling off).
#[test]
fn ball_rolls_away_when_the_plate_tilts_under_it() {
    let p = frictionless();
    assert!(!p.physics.contact_recycling);
    let (a, expected) = tilt_under_resting_ball(&p);
    eprintln!("measured: tilt under resting ball: a = {a}, expected {expected}");
    // 1 % as for fixed tilts: after the servo stops the plate is a fixed tilt.
    assert!(
        (a / expected - 1.0).abs() < 0.01,
        "a = {a}, expected {expected}"
    );
}

/// Pins why recycling is off: with Rapier's contact recycling on (and Rapier's default
/// `length_unit` of 1 m, i.e. a 5 cm recycle distance), the same experiment leaves the ball
/// sitting on its old contact normal — it does not roll at (5/7) g sin Φ. (With the plant's
/// 0.03 m length unit the recycle distance is 1.5 mm, which the 3° tilt happens to exceed;
/// recycling stays off so correctness does not hang on that margin.)
#[test]
fn with_contact_recycling_on_the_ball_would_not_roll_away() {
    let mut p = frictionless();
    p.physics.contact_recycling = true;
    p.physics.length_unit_m = 1.0;
    let (a, expected) = tilt_under_resting_ball(&p);
    eprintln!("measured: recycling on: a = {a}, expected without it {expected}");
    // Frozen means essentially no acceleration; 10 % of the expected value is generous.
    assert!(
        a.abs() < 0.1 * expected,
        "a = {a}: recycling no longer freezes the contact"
    );
    // The same scene with recycling off rolls as it should, so the freeze is recycling's.
    p.physics.contact_recycling = false;
    let (a, expected) = tilt_under_resting_ball(&p);
    assert!(
        (a / expected - 1.0).abs() < 0.01,
        "a = {a}, expected {expected}"
    );
}

/// The default plant pins contact recycling off in the Rapier parameters it actually uses.
#[test]
fn plant_runs_rapier_without_contact_recycling() {
    let plant = Plant::new(&PlantParams::default(), [0.0, 0.0], 0).unwrap();
    assert!(!plant.integration_parameters().contact_recycling);
    assert!(
        plant.integration_parameters().max_ccd_substeps >= 1,
        "CCD must be on"
    );
    assert_eq!(plant.integration_parameters().dt, 0.001);
}

/// A rig that is not level acts on the ball as a plate tilt does: with the servos at neutral
/// and a level error Φ₀ on one axis, the ball rolls at (5/7) g sin Φ₀ (eq. 9, frictionless).
#[test]
fn level_error_rolls_the_ball_like_a_tilt() {
    let mut p = PlantParams::default();
    p.ball.rolling_resistance = 0.0;
    for axis in 0..2 {
        let mut err = [0.0, 0.0];
        err[axis] = 0.01;
        p.plate.level_error_rad = err;
        let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
        let truths = hold(&mut plant, 1000);
        let a = fitted_acceleration(&truths[10..], axis);
        let expected = five_sevenths_g(&p) * 0.01f64.sin();
        // The same 1 % bound as the tilted-plate check.
        assert!(
            (a / expected - 1.0).abs() < 0.01,
            "axis {axis}: a = {a}, expected {expected}"
        );
        let other = truths.last().unwrap().ball_plate_pos[1 - axis];
        assert!(
            other.abs() < 1e-4,
            "axis {axis}: the other axis moved {other} m"
        );
    }
}

/// Viscous rolling resistance, level plate, μ_r = 0: a ball set rolling at 0.1 m/s slows as
/// v₀ e^(−c t) on either axis, within 1 %.
#[test]
fn viscous_rolling_resistance_decays_the_speed_exponentially() {
    let mut p = frictionless();
    p.ball.viscous_rolling_s = 0.5;
    let c = p.ball.viscous_rolling_s;
    for axis in 0..2 {
        // From 0.1 m before the centre, inwards: it covers (v₀/c)(1 − e^(−2c)) = 0.126 m in 2 s.
        let mut start = [0.0, 0.0];
        start[axis] = -0.1;
        let mut plant = Plant::new(&p, start, 1).unwrap();
        let mut v0 = [0.0, 0.0];
        v0[axis] = 0.1;
        plant.launch_ball(v0);
        let truths = hold(&mut plant, 2000);
        let mut worst: f64 = 0.0;
        for s in truths.iter().skip(10) {
            let expected = 0.1 * (-c * s.t).exp();
            worst = worst.max((s.ball_plate_vel[axis] / expected - 1.0).abs());
        }
        eprintln!("measured: axis {axis}: viscous decay, worst |v/v_closed − 1| = {worst:.2e}");
        assert!(worst < 0.01, "axis {axis}: {worst}");
    }
}

/// Viscous rolling resistance on a fixed tilt from rest: v(t) = v_∞ (1 − e^(−c t)) with the
/// terminal speed v_∞ = (5/7) g sin Φ / c, within 1 %.
#[test]
fn viscous_rolling_resistance_reaches_the_terminal_speed() {
    let mut p = frictionless();
    p.ball.viscous_rolling_s = 4.0;
    p.plate.width_m = 2.0;
    p.plate.height_m = 2.0;
    let c = p.ball.viscous_rolling_s;
    for (axis, deg) in [(0, 1.0f64), (1, 2.0)] {
        let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
        let mut tilt = [0.0, 0.0];
        tilt[axis] = deg.to_radians();
        let mut start = [0.0, 0.0];
        start[axis] = -0.8;
        plant.override_plate_tilt(Some(tilt));
        plant.place_ball(start);
        let truths = hold(&mut plant, 1500);
        let terminal = five_sevenths_g(&p) * deg.to_radians().sin() / c;
        let last = truths.last().unwrap();
        let expected_end = terminal * (1.0 - (-c * last.t).exp());
        let ratio = last.ball_plate_vel[axis] / expected_end;
        eprintln!(
            "measured: axis {axis} {deg}°: v(1.5 s) / closed form − 1 = {:.2e}, v_∞ = {terminal:.4} m/s",
            ratio - 1.0
        );
        assert!((ratio - 1.0).abs() < 0.01, "axis {axis}: ratio {ratio}");
        for s in truths.iter().skip(100) {
            let expected = terminal * (1.0 - (-c * s.t).exp());
            assert!(
                (s.ball_plate_vel[axis] / expected - 1.0).abs() < 0.01,
                "axis {axis} at {} s: {} vs {expected}",
                s.t,
                s.ball_plate_vel[axis]
            );
        }
    }
}
