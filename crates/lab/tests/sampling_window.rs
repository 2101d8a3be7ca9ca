//! `filters.samples_per_period = W`: the filters get the last W of the period's 1 ms samples,
//! so the position they report is the ball's at the middle of that window. A ball flicked on
//! the level plate rolls at constant velocity, x(t) = x₀ + v t (eq. 9 with zero tilt), and the
//! mean of its positions at the last W sample times is x at t_end − (W − 1)/2 ms. This is the
//! firmware's sampling window of §4.2 (the 50 samples at the start of the tick), seen from the
//! moment the compare value is written.

use ballplate_lab::overrides::parse_scene;
use ballplate_lab::session::{Command, Twin};
use std::path::Path;

const V_M_S: [f64; 2] = [0.060, -0.040];

/// The filtered position at the end of the third period, m, with a W-sample window, on a panel
/// that reads every sample and without noise (a lost or displaced reading holds the last
/// value, which would shift the mean).
fn filtered_after_three_periods(window: usize) -> ([f64; 2], f64) {
    let text = format!(
        "[controller]\npreset = \"mpc3\"\n[initial]\nball_mm = [-20.0, 10.0]\n\
         velocity_mm_s = [60.0, -40.0]\n[filters]\nsamples_per_period = {window}\n\
         [plant.ball]\nrolling_resistance = 0.0\n[plant.panel]\nnoise_counts = 0.0\n\
         displaced_per_speed = 0.0\ndropout_per_speed = 0.0\nrest_displaced_prob = 0.0\n\
         rest_dropout_prob = 0.0\n"
    );
    let scene = parse_scene(&text, Path::new("window.toml"), &[]).unwrap();
    let mut twin = Twin::new(&scene, Some(0)).unwrap();
    let mut last = [0.0; 2];
    let mut t_end = 0.0;
    for _ in 0..3 {
        let out = twin.step(Command::ServoAngles([0.0, 0.0]), None);
        last = out
            .filtered
            .position
            .map(|p| f64::from(p.expect("the ball is on the panel")));
        t_end = out.truth.t;
    }
    (last, t_end)
}

#[test]
fn the_filters_see_the_ball_at_the_middle_of_their_sampling_window() {
    let x0 = [-0.020, 0.010];
    let mut seen = Vec::new();
    for window in [50, 25, 10, 1] {
        let (p, t_end) = filtered_after_three_periods(window);
        let t_mid = t_end - (window as f64 - 1.0) / 2.0 * 1e-3;
        for n in 0..2 {
            let want = x0[n] + V_M_S[n] * t_mid;
            // One ADC count is 0.08 mm on x, 0.06 mm on y; rounding each sample leaves at most
            // half of that, and a sample-time offset of one physics step would be 0.06 mm on x.
            assert!(
                (p[n] - want).abs() < 0.1e-3,
                "W = {window}, axis {n}: filtered {:.5} m, x(t_mid = {t_mid:.4} s) = {want:.5} m",
                p[n]
            );
        }
        seen.push(p);
    }
    // The 50-sample window reports the ball 24.5 ms older than the 1-sample one: 1.5 mm on x.
    let lag_x = seen[3][0] - seen[0][0];
    assert!(
        (lag_x - V_M_S[0] * 0.0245).abs() < 0.1e-3,
        "x moved {lag_x} m between the windows' middles"
    );
}
