//! Breakaway resistance while the servos move the plate: a resting ball on a plate the servos
//! tilt in small steps stays in its dent until tan Φ reaches μ_s, then rolls against μ_r
//! alone; a plate that tilts and comes back within μ_s leaves the ball where it was.

mod common;

use ballplate_twin::{PerAxis, Plant, PlantParams, Truth};
use common::*;

/// The ramp: the x arm is raised one timer tick (0.1° at 10 µs/°) every 0.25 s.
const LEVEL_PERIODS: usize = 5;

/// One control period with `compare` on the PWM; the truth after each of its steps.
fn period(plant: &mut Plant, compare: [u16; 2], truths: &mut Vec<Truth>) {
    let mut one = [[0.0f32; 2]; 1];
    for i in 0..PERIOD {
        let report = if i == 0 {
            plant.step_period(compare, &mut one)
        } else {
            plant.step_hold(&mut one)
        };
        assert!(report.end.is_none(), "run ended: {:?}", report.end);
        truths.push(plant.truth());
    }
}

/// The ideal lab with μ_r = 0.001, μ_s = `ratio` μ_r and the given servo dead band.
fn lab(ratio: f64, deadband_us: f64) -> PlantParams {
    let mut p = PlantParams::default();
    p.ball.rolling_resistance = 0.001;
    p.ball.static_rolling_resistance = Some(ratio * 0.001);
    p.servo.deadband_us = PerAxis::both(deadband_us);
    p
}

/// What the ramp saw: the tan Φ of the last level that held the ball and of the level that
/// let it go, and the largest distance the ball had moved from its start while held.
struct Ramp {
    held: f64,
    broke: f64,
    held_travel: f64,
    plant: Plant,
}

/// Raises the x arm one tick per level until the ball has left its dent for good (not stuck
/// at the end of the level and more than 50 µm from where it rested).
fn ramp(p: &PlantParams) -> Ramp {
    let mut plant = Plant::new(p, [0.0, 0.0], 3).unwrap();
    let neutral = [1150u16, 1100];
    let mut truths = Vec::new();
    for _ in 0..4 {
        period(&mut plant, neutral, &mut truths);
    }
    let start = plant.truth().ball_plate_pos;
    let (mut held, mut held_travel) = (0.0f64, 0.0f64);
    for tick in 1..=60u16 {
        let compare = [neutral[0] + tick, neutral[1]];
        truths.clear();
        for _ in 0..LEVEL_PERIODS {
            period(&mut plant, compare, &mut truths);
        }
        let end = truths.last().unwrap();
        let tan = end.plate_tilt[0].tan();
        let travel = truths
            .iter()
            .map(|s| (s.ball_plate_pos[0] - start[0]).hypot(s.ball_plate_pos[1] - start[1]))
            .fold(0.0, f64::max);
        if end.stuck {
            held = tan;
            held_travel = held_travel.max(travel);
            continue;
        }
        // Let it show it is gone: another 2 s at this tilt.
        for _ in 0..40 {
            period(&mut plant, compare, &mut truths);
        }
        let moved = plant.truth().ball_plate_pos[0] - start[0];
        assert!(
            moved > 5e-5,
            "released at tan Φ = {tan:.5} but moved only {moved:.2e} m in 2 s"
        );
        return Ramp {
            held,
            broke: tan,
            held_travel,
            plant,
        };
    }
    panic!("the ball never broke away (last tan Φ held {held})");
}

/// The ball held on every level below `mu_s` and went on the first above it: μ_s lies between
/// two tilts one step of the servo apart.
fn assert_breaks_at(r: &Ramp, mu_s: f64, what: &str) {
    assert!(
        r.held < mu_s && r.broke > mu_s,
        "{what}, μ_s {mu_s}: held {} broke {}",
        r.held,
        r.broke
    );
}

/// The ramp's tilt resolution: one tick of x arm in tan Φ (eq. 11, small angles).
fn resolution(p: &PlantParams) -> f64 {
    p.linkage.arm_m / p.linkage.rod_x_m * (0.1f64).to_radians()
}

#[test]
fn servo_ramp_breaks_the_ball_away_at_mu_s() {
    for deadband_us in [0.0, 5.0] {
        for ratio in [1.0, 2.0, 4.0] {
            let p = lab(ratio, deadband_us);
            let mu_s = p.ball.breakaway_resistance();
            let r = ramp(&p);
            eprintln!(
                "measured: dead band {deadband_us} µs, μ_s = {ratio} μ_r: held at tan Φ = {:.5}, \
                 broke at {:.5} (μ_s {mu_s}); travel while held {:.2e} m",
                r.held, r.broke, r.held_travel
            );
            assert_breaks_at(&r, mu_s, &format!("dead band {deadband_us}"));
            // A dead-banded servo starts only once the target is more than half the band
            // away, then goes all the way: it moves in jumps of ⌊band/2⌋ + 1 ticks.
            let jump = (0.5 * deadband_us).floor() + 1.0;
            assert!(
                r.broke - r.held < (jump + 0.5) * resolution(&p),
                "dead band {deadband_us}: the levels are {} apart (servo jumps {jump} ticks)",
                r.broke - r.held
            );
            // Held means inside the dent: a few µm of rolling as the plate turns under it.
            assert!(
                r.held_travel < p.ball.dent_half_width_m,
                "dead band {deadband_us}, μ_s {mu_s}: travel {} while held",
                r.held_travel
            );
            let _ = r.plant;
        }
    }
}

/// `breakaway_ratio` carries μ_s as a multiple of μ_r: the ramp breaks the ball away at
/// ratio × μ_r, exactly where the same μ_s given absolutely does, and a plant with a higher
/// μ_r and the same ratio holds the ball to a higher tilt.
#[test]
fn the_breakaway_ratio_scales_with_the_rolling_resistance() {
    let mut by_ratio = lab(1.0, 0.0);
    by_ratio.ball.static_rolling_resistance = None;
    by_ratio.ball.breakaway_ratio = Some(3.0);
    let mut absolute = lab(1.0, 0.0);
    absolute.ball.static_rolling_resistance = Some(by_ratio.ball.breakaway_resistance());
    let (r, a) = (ramp(&by_ratio), ramp(&absolute));
    assert_eq!((r.held, r.broke), (a.held, a.broke));
    assert_breaks_at(&r, 0.003, "ratio 3 of μ_r 0.001");

    let mut rougher = by_ratio.clone();
    rougher.ball.rolling_resistance = 0.0015;
    let rough = ramp(&rougher);
    assert_breaks_at(&rough, 0.0045, "ratio 3 of μ_r 0.0015");
    // An absolute μ_s takes precedence over the ratio.
    let mut both = rougher.clone();
    both.ball.static_rolling_resistance = Some(0.0015);
    assert_eq!(both.ball.breakaway_resistance(), 0.0015);
}

/// After the breakaway the ball rolls against μ_r alone, accelerating down a steeper tilt and
/// decelerating on a level plate at (5/7) g (sin Φ − μ_r cos Φ) (within 2 %).
#[test]
fn after_breakaway_it_rolls_against_mu_r() {
    let p = lab(4.0, 0.0);
    let mu_r = p.ball.rolling_resistance;
    let mut plant = ramp(&p).plant;
    // Steeper: 10 more ticks (tan Φ ≈ 0.0065) for 0.6 s.
    let compare = [1150 + 30, 1100];
    let mut truths = Vec::new();
    for _ in 0..12 {
        period(&mut plant, compare, &mut truths);
    }
    // The servo is at its target after a few steps; fit from 0.1 s on.
    let rolling = &truths[100..];
    let tilt = rolling[0].plate_tilt[0];
    assert!(rolling.iter().all(|s| s.plate_tilt[0] == tilt && !s.stuck));
    let expected = five_sevenths_g(&p) * (tilt.sin() - mu_r * tilt.cos());
    assert_rolls_at(rolling, 0, expected, "accelerating after breakaway");

    // Level again: the ball coasts to a stop against μ_r (it is well below μ_s there).
    truths.clear();
    for _ in 0..6 {
        period(&mut plant, [1150, 1100], &mut truths);
    }
    let coasting = &truths[50..];
    assert!(coasting.iter().all(|s| s.plate_tilt[0] == 0.0));
    let v = coasting.last().unwrap().ball_plate_vel[0];
    assert!(v > 0.0, "stopped too early");
    assert_rolls_at(
        coasting,
        0,
        -five_sevenths_g(&p) * mu_r,
        "coasting on the level plate",
    );
}

/// A plate that tilts and comes back, always within μ_s (4 μ_r), for 30 s of servo motion
/// (the x arm swinging ±1.2° in steps, the y arm ±0.6°, at 0.7 and 0.45 Hz): the ball stays
/// where it was on the plate, although every swing passes μ_r. With μ_s = μ_r the same
/// motion sets it rolling.
#[test]
fn a_plate_tilting_within_mu_s_leaves_the_ball_in_its_dent() {
    for (ratio, deadband_us) in [(4.0, 0.0), (4.0, 5.0)] {
        let p = lab(ratio, deadband_us);
        let (travel, end) = swing(&p);
        eprintln!(
            "measured: μ_s = {ratio} μ_r, dead band {deadband_us} µs: largest travel {travel:.2e} m, \
             {end:.2e} m from the start after 30 s"
        );
        assert!(travel < p.ball.dent_half_width_m, "travel {travel} m");
        // No creep: back at the bottom of its dent within a few µm.
        assert!(end < 5e-6, "crept {end} m");
    }
    let (travel, _) = swing(&lab(1.0, 0.0));
    eprintln!("measured: μ_s = μ_r: the same swing moves the ball {travel:.2e} m");
    assert!(
        travel > 1e-3,
        "with μ_s = μ_r the ball should roll: {travel} m"
    );
}

/// The swing of the test above; returns the largest and the final distance from the start.
fn swing(p: &PlantParams) -> (f64, f64) {
    let mut plant = Plant::new(p, [0.03, -0.02], 5).unwrap();
    let mut truths = Vec::new();
    for _ in 0..4 {
        period(&mut plant, [1150, 1100], &mut truths);
    }
    let start = plant.truth().ball_plate_pos;
    let mut travel = 0.0f64;
    for k in 0..600 {
        let t = k as f64 * 0.05;
        let x = (12.0 * (2.0 * std::f64::consts::PI * 0.7 * t).sin()).round() as i32;
        let y = (6.0 * (2.0 * std::f64::consts::PI * 0.45 * t).cos()).round() as i32;
        let compare = [(1150 + x) as u16, (1100 + y) as u16];
        truths.clear();
        period(&mut plant, compare, &mut truths);
        for s in &truths {
            let d = (s.ball_plate_pos[0] - start[0]).hypot(s.ball_plate_pos[1] - start[1]);
            travel = travel.max(d);
        }
        // Inside the swing's reach: tan Φ stays below 0.0032 and tan Θ below 0.002.
        let tilt = truths.last().unwrap().plate_tilt;
        assert!(tilt[0].tan().abs() < 0.0032 && tilt[1].tan().abs() < 0.002);
    }
    // Come back to level and let it settle.
    for _ in 0..4 {
        period(&mut plant, [1150, 1100], &mut truths);
    }
    let end = plant.truth().ball_plate_pos;
    (travel, (end[0] - start[0]).hypot(end[1] - start[1]))
}
