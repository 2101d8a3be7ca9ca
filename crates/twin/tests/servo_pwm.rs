//! Servo and PWM: frame latching, rate limit, dead band, tick quantisation.

mod common;

use ballplate_twin::pwm::compare_from_pulse_us;
use ballplate_twin::{PerAxis, Plant, PlantParams, Truth};

/// Steps the plant one physics step at a time, writing `compare` every step.
fn drive(plant: &mut Plant, compare: [u16; 2], steps: usize) -> Vec<Truth> {
    let mut one = [[0.0f32; 2]; 1];
    (0..steps)
        .map(|_| {
            plant.step_period(compare, &mut one);
            plant.truth()
        })
        .collect()
}

/// A compare value written at t = 0 is latched at the next 20 ms frame, not before.
#[test]
fn command_waits_for_the_next_pwm_frame() {
    let p = PlantParams::default();
    let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
    let mut one = [[0.0f32; 2]; 1];
    for step in 1..=25 {
        plant.step_period([1250, 1100], &mut one);
        let moved = plant.servo_targets()[0] != 0.0;
        // Frames start at 20 ms: the target changes at the end of step 20, not earlier.
        assert_eq!(
            moved,
            step >= 20,
            "step {step}: target {:?}",
            plant.servo_targets()
        );
    }
    assert_eq!(plant.active_compare(), [1250, 1100]);
}

/// The frames fall at `pwm.frame_phase_s` + k · 20 ms (TIM2 free-running beside TIM3): a
/// compare value written at t = 0 waits for the first of them, so the phase is a wait of its
/// own between 0 and one frame.
#[test]
fn frame_phase_moves_the_latch_with_it() {
    for (phase_s, latch_step) in [(0.007, 7), (0.013, 13), (0.02, 20), (0.0, 20)] {
        let mut p = PlantParams::default();
        p.pwm.frame_phase_s = phase_s;
        let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
        let mut one = [[0.0f32; 2]; 1];
        for step in 1..=25 {
            plant.step_period([1250, 1100], &mut one);
            let moved = plant.servo_targets()[0] != 0.0;
            assert_eq!(moved, step >= latch_step, "phase {phase_s} s, step {step}");
        }
    }
}

/// A step command moves the arm at the rate limit (60°/0.2 s) and stops inside the dead band.
#[test]
fn servo_step_moves_at_the_rate_limit_and_stops_inside_the_dead_band() {
    let p = PlantParams::default();
    let rate = p.servo.max_speed_rad_s.of(0);
    let half_band = 0.5 * p.servo.deadband_us.of(0) / p.servo.us_per_degree;
    for (axis, compare) in [(0usize, [1250u16, 1100]), (1, [1150, 1000])] {
        let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
        let truths = drive(&mut plant, compare, 200);
        let target_deg = if axis == 0 { 10.0 } else { -10.0 };
        let angle: Vec<f64> = truths.iter().map(|s| s.servo_angle[axis]).collect();
        // Moving steps: every one advances by exactly rate · dt (f64 rounding only).
        let deltas: Vec<f64> = angle.windows(2).map(|w| w[1] - w[0]).collect();
        let moving: Vec<f64> = deltas.iter().copied().filter(|d| *d != 0.0).collect();
        assert!(moving.len() >= 30, "{} moving steps", moving.len());
        for d in &moving {
            assert!((d.abs() - rate * 1e-3).abs() < 1e-12, "step of {d} rad");
        }
        // 10° at 0.3°/ms: 33 steps; it then sits still, inside the band, short of the target.
        let last = angle.last().unwrap().to_degrees();
        let err = (target_deg - last).abs();
        assert!(err <= half_band + 1e-12, "stopped {err}° from target");
        assert!(err > 0.0, "the dead band should leave a residual");
        assert!(angle[150..].iter().all(|a| a.to_degrees() == last));
        // The plate follows: Φ or Θ from the servo through the linkage.
        assert!(truths.last().unwrap().plate_tilt[axis].abs() > 1e-3);
    }
}

/// Command changes inside the dead band do not move the arm; just outside they do.
#[test]
fn servo_ignores_commands_inside_the_dead_band() {
    let p = PlantParams::default();
    // Dead band 5 µs wide: ±2.5 µs. 2 ticks stay inside, 3 ticks leave it.
    let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
    let truths = drive(&mut plant, [1152, 1098], 100);
    assert!(
        truths.iter().all(|s| s.servo_angle == [0.0, 0.0]),
        "moved inside the band"
    );
    assert!(plant.servo_targets()[0] > 0.0, "the command did arrive");
    let truths = drive(&mut plant, [1153, 1097], 100);
    let last = truths.last().unwrap().servo_angle;
    assert!(
        last[0] > 0.0 && last[1] < 0.0,
        "did not move outside the band: {last:?}"
    );
}

/// Control moves smaller than one 1 µs tick are lost: the firmware's truncated compare is the
/// same, and the plant's whole trajectory is bit-identical.
#[test]
fn compare_changes_below_one_tick_change_nothing() {
    let p = PlantParams::default();
    // 0.09° of arm = 0.9 µs: truncates to the same register value (Listing 1).
    let pulse = |deg: f64| p.servo.neutral_us[0] + deg * p.servo.us_per_degree;
    let a = compare_from_pulse_us(pulse(4.0), p.pwm.tick_us);
    let b = compare_from_pulse_us(pulse(4.09), p.pwm.tick_us);
    assert_eq!(a, b);
    let mut one = Plant::new(&p, [0.02, 0.0], 3).unwrap();
    let mut two = Plant::new(&p, [0.02, 0.0], 3).unwrap();
    let (mut s1, mut s2) = ([[0.0f32; 2]; 50], [[0.0f32; 2]; 50]);
    for _ in 0..20 {
        one.step_period([a, 1100], &mut s1);
        two.step_period([b, 1100], &mut s2);
        assert_eq!(one.truth(), two.truth());
        assert_eq!(
            s1.map(|s| s.map(f32::to_bits)),
            s2.map(|s| s.map(f32::to_bits))
        );
    }
    // One tick is the smallest move that reaches the servo's target (0.1°).
    let mut three = Plant::new(&p, [0.02, 0.0], 3).unwrap();
    three.step_period([a + 1, 1100], &mut s1);
    let d = three.servo_targets()[0].to_degrees() - one.servo_targets()[0].to_degrees();
    assert!((d - 0.1).abs() < 1e-9, "one tick moved the target by {d}°");
}

/// Pulses outside 900-2100 µs are clamped; the arm stays within its travel limits.
#[test]
fn pulses_are_clamped_to_the_servo_range() {
    let p = PlantParams::default();
    let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
    let mut one = [[0.0f32; 2]; 1];
    plant.step_period([0, 65535], &mut one);
    for _ in 0..30 {
        plant.step_hold(&mut one);
    }
    let t = plant.servo_targets();
    // 900 µs on x: (900 − 1150)/10 = −25°; 2100 µs on y: +100° → the +30° travel limit.
    assert!((t[0].to_degrees() + 25.0).abs() < 1e-9, "{t:?}");
    assert!((t[1] - p.servo.travel_max_rad).abs() < 1e-12, "{t:?}");
    assert_eq!(compare_from_pulse_us(f64::NAN, 1.0), 0);
    assert_eq!(compare_from_pulse_us(1e9, 1.0), u16::MAX);
}

/// With the optional first-order lag the arm slows down near the target (speed = error/τ
/// below the rate limit) and still stops inside the dead band.
#[test]
fn servo_lag_slows_the_approach_and_stops_inside_the_band() {
    let mut p = PlantParams::default();
    p.servo.lag_s = PerAxis::both(0.02);
    let half_band = (0.5 * p.servo.deadband_us.of(0) / p.servo.us_per_degree).to_radians();
    let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
    let truths = drive(&mut plant, [1250, 1100], 400);
    let angle: Vec<f64> = truths.iter().map(|s| s.servo_angle[0]).collect();
    let target = 10f64.to_radians();
    let speeds: Vec<f64> = angle.windows(2).map(|w| (w[1] - w[0]) / 1e-3).collect();
    let rate = p.servo.max_speed_rad_s.of(0);
    assert!(speeds.iter().all(|s| *s <= rate + 1e-9));
    // Far from the target it runs at the rate limit; near it the speed is error/τ.
    assert!(speeds.iter().any(|s| (s - rate).abs() < 1e-9));
    let k = angle
        .iter()
        .position(|a| target - a < 0.5 * rate * p.servo.lag_s.of(0))
        .unwrap();
    assert!(speeds[k] < rate, "no slow-down near the target");
    let last = *angle.last().unwrap();
    assert!((target - last).abs() <= half_band + 1e-12);
}

/// Gear backlash on a reversing command: after a move the arm trails the gears by half the
/// play; when the command reverses, the arm stays put until the gears have crossed the whole
/// play, then follows half the play behind on the other side.
#[test]
fn backlash_holds_the_arm_through_the_play_on_reversal() {
    let mut p = PlantParams::default();
    p.servo.deadband_us = PerAxis::both(0.0);
    p.servo.backlash_deg = PerAxis([1.0, 0.0]);
    let play = 1f64.to_radians();
    let rate = p.servo.max_speed_rad_s.of(0);
    let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
    // Out to +10° (1250 µs), then back to 0° (1150 µs).
    let out = drive(&mut plant, [1250, 1100], 200);
    let arm_out = out.last().unwrap().servo_angle[0];
    assert!(
        (arm_out - (10f64.to_radians() - 0.5 * play)).abs() < 1e-9,
        "after the move out the arm sits half the play behind: {}°",
        arm_out.to_degrees()
    );
    // y has no play: it follows exactly.
    assert_eq!(out.last().unwrap().servo_angle[1], 0.0);
    let back = drive(&mut plant, [1150, 1100], 200);
    let arm: Vec<f64> = back.iter().map(|s| s.servo_angle[0]).collect();
    // The command latches within one 20 ms frame; the gears then need play / rate to cross
    // the play, during which the arm does not move.
    let first_move = arm.iter().position(|a| *a != arm_out).unwrap();
    let held_s = first_move as f64 * 1e-3;
    let crossing_s = play / rate;
    assert!(
        held_s >= crossing_s - 1e-3 && held_s <= 0.020 + crossing_s + 2e-3,
        "arm held {held_s} s; crossing the play takes {crossing_s} s"
    );
    let arm_back = *arm.last().unwrap();
    assert!(
        (arm_back - 0.5 * play).abs() < 1e-9,
        "after the reversal the arm stops half the play short of 0°: {}°",
        arm_back.to_degrees()
    );
    // The dead zone is the play: a command change smaller than the play does not move the arm.
    let small = drive(&mut plant, [1155, 1100], 200);
    assert!(small.iter().all(|s| s.servo_angle[0] == arm_back));
}

/// Per-axis servo settings: a slower x servo and a faster y servo move at their own rates.
#[test]
fn servo_settings_may_differ_between_the_axes() {
    let mut p = PlantParams::default();
    p.servo.max_speed_rad_s = PerAxis([2.0, 4.0]);
    p.servo.deadband_us = PerAxis([0.0, 0.0]);
    let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
    let truths = drive(&mut plant, [1250, 1200], 60);
    for (axis, rate) in [(0, 2.0), (1, 4.0)] {
        let a: Vec<f64> = truths.iter().map(|s| s.servo_angle[axis]).collect();
        let moving: Vec<f64> = a
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| *d != 0.0)
            .collect();
        assert!(moving.len() > 10);
        for d in &moving[..moving.len() - 1] {
            assert!(
                (d / 1e-3 - rate).abs() < 1e-9,
                "axis {axis}: {} rad/s",
                d / 1e-3
            );
        }
    }
}

/// A servo dead time delays the arm's whole response by exactly that time: the arm's path with
/// a 30 ms dead time is the path without it, 30 physics steps later (1 ms steps), and the arm
/// does not move before. The PWM frames keep their 20 ms rhythm, so the command of the frame
/// at 20 ms acts at 50 ms.
#[test]
fn servo_dead_time_shifts_the_arm_path_by_the_dead_time() {
    let mut p = PlantParams::default();
    p.servo.lag_s = PerAxis::both(0.03);
    let prompt = drive(
        &mut Plant::new(&p, [0.0, 0.0], 1).unwrap(),
        [1250, 1150],
        300,
    );
    p.servo.dead_time_s = PerAxis([0.03, 0.0]);
    let late = drive(
        &mut Plant::new(&p, [0.0, 0.0], 1).unwrap(),
        [1250, 1150],
        300,
    );
    let first_move = |path: &[Truth]| path.iter().position(|t| t.servo_angle[0] != 0.0).unwrap();
    assert_eq!(first_move(&late), first_move(&prompt) + 30);
    for k in 0..270 {
        assert_eq!(
            late[k + 30].servo_angle[0],
            prompt[k].servo_angle[0],
            "step {k}"
        );
    }
    // The y servo has no dead time: its path is the prompt one.
    for k in 0..300 {
        assert_eq!(
            late[k].servo_angle[1], prompt[k].servo_angle[1],
            "y, step {k}"
        );
    }
}

/// The second-order position loop follows the closed form of an underdamped step response,
/// θ(t) = θ_f (1 − e^{−ζωt} (cos ω_d t + ζ/√(1 − ζ²) sin ω_d t)), from the frame that latches
/// the step on: the loop advances by its exact transition matrix, so only rounding separates
/// them (1e-9 rad on a 2° step) while the speed stays under the rate limit. Its overshoot is
/// exp(−πζ/√(1 − ζ²)), and it comes to rest on the target.
#[test]
fn second_order_servo_follows_its_closed_form_step_response() {
    let mut p = PlantParams::default();
    p.servo.deadband_us = PerAxis::both(0.0);
    p.servo.natural_frequency_rad_s = PerAxis([40.0, 0.0]);
    p.servo.damping_ratio = PerAxis::both(0.5);
    let (w, z) = (40.0f64, 0.5f64);
    let wd = w * (1.0 - z * z).sqrt();
    let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
    // 1170 µs: 2° from the x neutral of 1150 µs; its peak speed, about 0.4 rad/s, is far
    // under the 5.2 rad/s rate limit.
    let mut one = [[0.0f32; 2]; 1];
    let (mut truths, mut targets) = (Vec::new(), Vec::new());
    for _ in 0..1000 {
        plant.step_period([1170, 1100], &mut one);
        truths.push(plant.truth());
        targets.push(plant.servo_targets()[0]);
    }
    let target = 2f64.to_radians();
    let angle: Vec<f64> = truths.iter().map(|s| s.servo_angle[0]).collect();
    // The step a frame latches the target at: the arm has not moved yet by its end.
    let latched = targets.iter().position(|t| *t != 0.0).unwrap();
    assert_eq!(angle[latched], 0.0);
    let mut peak: f64 = 0.0;
    for (k, a) in angle.iter().enumerate().skip(latched) {
        let t = (k - latched) as f64 * 1e-3;
        let exact = target
            * (1.0
                - (-z * w * t).exp()
                    * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin()));
        assert!(
            (a - exact).abs() < 1e-9,
            "t = {t} s: {a} rad against the closed form's {exact}"
        );
        peak = peak.max(*a);
    }
    let overshoot = peak / target - 1.0;
    let expected = (-std::f64::consts::PI * z / (1.0 - z * z).sqrt()).exp();
    // The peak is sampled every 1 ms: within ω_d² dt² / 8 of the continuous one (a parabola's
    // top), 1e-4 relative.
    assert!(
        (overshoot - expected).abs() < 1e-3,
        "overshoot {overshoot}, closed form {expected}"
    );
    assert!((angle.last().unwrap() - target).abs() < 1e-9);
    // y, first order with no lag, reached its 0 target at once and stayed.
    assert!(truths.iter().all(|s| s.servo_angle[1] == 0.0));
}

/// The second-order loop keeps the rate limit on a large step, and inside the dead band it
/// coasts: an arm arriving with speed passes into the band and comes to rest inside it, not
/// on its edge.
#[test]
fn second_order_servo_keeps_the_rate_limit_and_coasts_in_the_dead_band() {
    let mut p = PlantParams::default();
    p.servo.natural_frequency_rad_s = PerAxis::both(40.0);
    p.servo.damping_ratio = PerAxis::both(0.3);
    let rate = p.servo.max_speed_rad_s.of(0);
    let half_band = (0.5 * p.servo.deadband_us.of(0) / p.servo.us_per_degree).to_radians();
    let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
    let truths = drive(&mut plant, [1350, 1100], 1500); // 20°
    let angle: Vec<f64> = truths.iter().map(|s| s.servo_angle[0]).collect();
    let speeds: Vec<f64> = angle.windows(2).map(|w| (w[1] - w[0]) / 1e-3).collect();
    assert!(speeds.iter().all(|s| s.abs() <= rate + 1e-9));
    assert!(
        speeds.iter().filter(|s| (*s - rate).abs() < 1e-9).count() >= 20,
        "never at the rate limit"
    );
    let target = 20f64.to_radians();
    let last = *angle.last().unwrap();
    assert!(
        (target - last).abs() <= half_band,
        "rests {}° off",
        (target - last).to_degrees()
    );
    // It coasted past the band's near edge: the first step inside the band is not the last move.
    let entered = angle
        .iter()
        .position(|a| (target - a).abs() <= half_band)
        .unwrap();
    assert!(
        angle[entered..]
            .iter()
            .any(|a| (a - angle[entered]).abs() > 1e-6),
        "stopped dead at the band's edge"
    );
}

/// With the second-order loop set, it is the servo's approach: the first-order lag a plant
/// carries (a calibrated rig's, say) is not used, so the arm's path is the same with or without
/// it; bad loop settings are refused.
#[test]
fn second_order_servo_replaces_the_lag() {
    let path = |lag: f64| {
        let mut p = PlantParams::default();
        p.servo.natural_frequency_rad_s = PerAxis::both(40.0);
        p.servo.damping_ratio = PerAxis::both(0.5);
        p.servo.lag_s = PerAxis::both(lag);
        p.validate().unwrap();
        let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
        drive(&mut plant, [1250, 1000], 400)
            .iter()
            .map(|s| s.servo_angle)
            .collect::<Vec<_>>()
    };
    let without = path(0.0);
    assert_eq!(without, path(0.05));
    // ... and the loop is not the lag's path: the first-order servo never overshoots.
    let mut p = PlantParams::default();
    p.servo.lag_s = PerAxis::both(0.05);
    let mut plant = Plant::new(&p, [0.0, 0.0], 1).unwrap();
    let first_order: Vec<_> = drive(&mut plant, [1250, 1000], 400)
        .iter()
        .map(|s| s.servo_angle)
        .collect();
    assert_ne!(without, first_order);
    for (key, w, z) in [
        ("natural_frequency_rad_s", -1.0, 0.5),
        ("natural_frequency_rad_s", 501.0, 0.5),
        ("damping_ratio", 40.0, f64::NAN),
        ("damping_ratio", 40.0, 0.0),
    ] {
        let mut p = PlantParams::default();
        p.servo.natural_frequency_rad_s = PerAxis::both(w);
        p.servo.damping_ratio = PerAxis::both(z);
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains(key), "{w} {z}: {e}");
    }
}
