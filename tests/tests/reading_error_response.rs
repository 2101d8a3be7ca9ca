//! How the paper's loops answer a reading error, tone by tone: the firmware's own control loop
//! (filters, Kalman filter, law; `ballplate_lab::controller::plan` of the paper scene) closed
//! around the design model (eq. 19-21), the ball at its set-point, every panel sample off by
//! r cos(2π f t) on x. The loop is linear there, so its RMS Δu per millimetre at each f says
//! what any stationary reading error of that spectrum does to the arms.
//!
//! §5 says two things of the set-point that pull on the same reading: with the derivative on
//! the measurement the PD "vibrates strongly", while MPC3 on the Kalman estimate shows "no
//! oscillations". With the Kalman filter the twin designs by default (σ_y = 0.4 mm), MPC3
//! answers every tone more than the PD's derivative on the measurement does, so no reading
//! error whatever can hold both claims (`scenes/paper/README.md`); a filter that trusts the
//! reading less (σ_y ≥ 1 mm) turns that round near the loop's Nyquist frequency, where a
//! 50 Hz mains hum lands after the 20 Hz period's mean (`plant.panel.hum_counts`).

use ballplate_control::ControlLoop;
use ballplate_design::{Preset, design};
use ballplate_lab::controller::{design_options, plan};
use ballplate_lab::overrides::{Override, load_scene, parse};

/// RMS per-period change of the x arm (degrees) per millimetre of a reading error of
/// frequency `f_hz`, for the paper scene `figure` with `sets`.
fn response(figure: &str, sets: &[&str], f_hz: f64) -> f64 {
    let overrides: Vec<Override> = sets.iter().map(|s| parse(s).unwrap()).collect();
    let scene = load_scene(
        &ballplate_tests::repo_path(&format!("scenes/paper/{figure}.toml")),
        &overrides,
    )
    .unwrap();
    let config = plan(&scene).unwrap().loop_config;
    let preset = Preset::from_name(&scene.controller.preset).unwrap();
    let model = design(preset, &design_options(&scene)).unwrap().model;
    let mut control = ControlLoop::new(config);
    let cal = config.calibration;
    let ts = model.ts;
    let r = 0.2e-3;
    let mut x = nalgebra::DVector::<f64>::zeros(4);
    let (mut u_prev, mut sum, mut n) = (0.0f64, 0.0, 0usize);
    for k in 0..1200 {
        let tone = r * (std::f64::consts::TAU * f_hz * k as f64 * ts).cos();
        let reading = [x[0] + tone, x[2]];
        let counts: [f32; 2] = std::array::from_fn(|a| {
            cal.count_at_centre[a] + (reading[a] / f64::from(cal.metres_per_count[a])) as f32
        });
        let out = control.tick(&[counts; 50], [0.0; 2]);
        let u = nalgebra::DVector::from_vec(vec![f64::from(out.u[0]), f64::from(out.u[1])]);
        // After the Kalman filter and the integrals have met the tone.
        if k >= 400 {
            sum += (u[0] - u_prev).to_degrees().powi(2);
            n += 1;
        }
        u_prev = u[0];
        x = &model.a * &x + &model.b * u;
    }
    (sum / n as f64).sqrt() / (r * 1e3)
}

const MEASUREMENT: &str = "controller.derivative=measurement";

#[test]
fn with_the_default_kalman_filter_mpc3_answers_every_tone_more_than_the_pds_raw_derivative() {
    // 0.5 to 9.5 Hz and the Nyquist frequency, 10 Hz.
    let tones: Vec<f64> = (1..=20).map(|i| 0.5 * i as f64).collect();
    for &f in &tones {
        let mpc3 = response("fig05_mpc3", &[], f);
        let raw = response("fig08_pd", &[MEASUREMENT], f);
        let estimate = response("fig08_pd", &[], f);
        assert!(
            mpc3 > raw,
            "{f} Hz: MPC3 {mpc3:.3} vs PD on the measurement {raw:.3} °/mm"
        );
        // The estimate does remove what the raw derivative passes, above a few hertz.
        if f >= 4.0 {
            assert!(raw > 2.0 * estimate, "{f} Hz: {raw:.3} vs {estimate:.3}");
        }
    }
}

#[test]
fn a_kalman_filter_that_trusts_the_reading_less_turns_the_order_round_near_nyquist() {
    for (sigma, ratio) in [("1", 1.5), ("3", 4.0)] {
        let kalman = format!("kalman.sigma_position_mm={sigma}");
        let mpc3 = response("fig05_mpc3", &[&kalman], 10.0);
        let raw = response("fig08_pd", &[MEASUREMENT, &kalman], 10.0);
        let estimate = response("fig08_pd", &[&kalman], 10.0);
        assert!(
            raw > ratio * mpc3 && raw > 2.0 * estimate,
            "σ_y {sigma} mm: PD on the measurement {raw:.3}, MPC3 {mpc3:.3}, PD on the estimate {estimate:.3} °/mm"
        );
        // And at 1 Hz, where a derivative gains little, MPC3 still answers more.
        let slow_mpc3 = response("fig05_mpc3", &[&kalman], 1.0);
        let slow_raw = response("fig08_pd", &[MEASUREMENT, &kalman], 1.0);
        assert!(slow_mpc3 > slow_raw, "σ_y {sigma} mm at 1 Hz");
    }
}
