//! Ends of a run and parameter handling: typed outcomes, never a panic.

mod common;

use ballplate_twin::{Plant, PlantParams, RunEnd};
use common::PERIOD;

/// A ball rolling off the panel ends the run with a typed `BallLeftPlate`; later periods keep
/// reporting it with NaN samples and the physics stops.
#[test]
fn ball_rolling_off_ends_the_run_without_panic() {
    let p = PlantParams::default();
    let mut plant = Plant::new(&p, [0.1, 0.0], 1).unwrap();
    let mut samples = [[0.0f32; 2]; PERIOD];
    // Full +x tilt: the ball reaches the +x edge (61 mm away) in well under 2 s.
    let mut end = None;
    for _ in 0..40 {
        let report = plant.step_period([1300, 1100], &mut samples);
        if report.end.is_some() {
            end = report.end;
            break;
        }
    }
    assert_eq!(end, Some(RunEnd::BallLeftPlate));
    assert_eq!(end.unwrap().as_str(), "ball_left_plate");
    let steps = plant.physics_steps();
    let truth = plant.truth();
    assert!(truth.ball_plate_pos[0] > 0.5 * p.plate.width_m);
    let report = plant.step_period([1150, 1100], &mut samples);
    assert_eq!(report.end, Some(RunEnd::BallLeftPlate));
    assert!(samples.iter().all(|s| s[0].is_nan() && s[1].is_nan()));
    assert_eq!(
        plant.physics_steps(),
        steps,
        "physics must stop after the end"
    );
}

/// The other end names are stable.
#[test]
fn run_end_names() {
    assert_eq!(RunEnd::Diverged.as_str(), "diverged");
    assert_eq!(RunEnd::NonFinite.as_str(), "non_finite");
    assert_eq!(RunEnd::BallLeftPlate.to_string(), "ball_left_plate");
}

/// Bad parameters are refused with the key, the expectation and the value.
#[test]
fn validate_names_the_key() {
    let mut p = PlantParams::default();
    p.ball.mass_kg = -0.1;
    let e = p.validate().unwrap_err();
    assert_eq!(
        e.to_string(),
        "ball.mass_kg must be > 0 and finite, got -0.1"
    );
    assert!(Plant::new(&p, [0.0, 0.0], 0).is_err());

    let mut p = PlantParams::default();
    p.panel.nan_fraction = f64::NAN;
    assert_eq!(p.validate().unwrap_err().key, "panel.nan_fraction");
    let mut p = PlantParams::default();
    p.physics.dt_s = 0.0;
    assert_eq!(p.validate().unwrap_err().key, "physics.dt_s");
    let mut p = PlantParams::default();
    p.ball.static_rolling_resistance = Some(0.5 * p.ball.rolling_resistance);
    assert_eq!(
        p.validate().unwrap_err().key,
        "ball.static_rolling_resistance"
    );
    for ratio in [0.5, 11.0, f64::NAN] {
        let mut p = PlantParams::default();
        p.ball.breakaway_ratio = Some(ratio);
        assert_eq!(p.validate().unwrap_err().key, "ball.breakaway_ratio");
    }
    let mut p = PlantParams::default();
    p.servo.travel_min_rad = 1.0;
    assert_eq!(p.validate().unwrap_err().key, "servo.travel_min_rad");

    let e = Plant::new(&PlantParams::default(), [0.2, 0.0], 0)
        .err()
        .unwrap();
    assert_eq!(e.key, "ball_start_xy[0]");
    assert!(Plant::new(&PlantParams::default(), [0.0, f64::NAN], 0).is_err());
    assert!(PlantParams::default().validate().is_ok());
}

/// Defaults fill missing keys; unknown keys are refused.
#[test]
fn params_deserialize_with_defaults_and_refuse_unknown_keys() {
    let p: PlantParams = serde_json::from_str(r#"{"ball": {"mass_kg": 0.07}}"#).unwrap();
    assert_eq!(p.ball.mass_kg, 0.07);
    assert_eq!(p.ball.density_kg_m3, 7850.0);
    assert_eq!(p.plate, PlantParams::default().plate);
    assert!(serde_json::from_str::<PlantParams>(r#"{"ball": {"mas_kg": 0.07}}"#).is_err());
    assert!(serde_json::from_str::<PlantParams>(r#"{"bal": {}}"#).is_err());
    let back: PlantParams =
        serde_json::from_str(&serde_json::to_string(&PlantParams::default()).unwrap()).unwrap();
    assert_eq!(back, PlantParams::default());
}

/// The default ball: 100 g of steel, r ≈ 14.5 mm.
#[test]
fn default_ball_radius_from_mass_and_density() {
    let r = PlantParams::default().ball.radius_m();
    assert!((r - 0.01449).abs() < 1e-5, "r = {r}");
}

/// A violent schedule (full-range bang-bang at every period) never panics; whatever
/// happens ends typed or not at all.
#[test]
fn bang_bang_schedule_never_panics() {
    let p = PlantParams::default();
    let mut plant = Plant::new(&p, [0.0, 0.0], 3).unwrap();
    let mut samples = [[0.0f32; 2]; PERIOD];
    for k in 0..200u32 {
        let c = if k % 2 == 0 { [900, 2100] } else { [2100, 900] };
        let report = plant.step_period(c, &mut samples);
        if report.end.is_some() {
            break;
        }
    }
    let t = plant.truth();
    assert!(t.ball_world.iter().all(|v| v.is_finite()) || plant.end().is_some());
}

/// A plant can move to another thread (parallel sweeps run one plant per job).
#[test]
fn plant_is_send() {
    fn assert_send<T: Send>() {}
    assert_send::<Plant>();
}
