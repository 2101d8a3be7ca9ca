//! Study scenes: what a linear model leaves out, each a claim that could fail.

use ballplate_lab::{Scene, run};

fn study(name: &str) -> ballplate_lab::RunResult {
    let path = ballplate_tests::repo_path(&format!("scenes/studies/{name}.toml"));
    run(&Scene::load(&path).unwrap(), None).unwrap()
}

#[test]
fn a_leaning_rig_leaves_pd_off_target_but_not_mpc3() {
    // PD's offset is Φ₀ / ((d/L) K'): 1e-3 / (0.145 · 1.571) = 4.4 mm on x, 4.6 mm on y; the
    // ball also stops anywhere within rolling resistance's band around it, so ask for 3 mm.
    let pd = study("pd_level_error").metrics;
    assert!(
        pd.steady_error_mm.x > 3.0 && pd.steady_error_mm.y > 3.0,
        "{:?}",
        pd.steady_error_mm
    );
    // MPC3's disturbance model removes it down to the panel noise and stiction band.
    let mpc = study("mpc3_level_error").metrics;
    assert!(
        mpc.steady_error_mm.x < 1.0 && mpc.steady_error_mm.y < 1.0,
        "{:?}",
        mpc.steady_error_mm
    );
}

#[test]
fn open_loop_step_rolls_the_ball_off_the_plate() {
    // ϕ = 5° from t = 1 s: sin Φ = (d/L_x) sin 5° (eq. 11), and with rolling resistance
    // ẍ = (5/7) g (sin Φ − μ_r cos Φ) ≈ 0.082 m/s², so the ball's centre, starting at rest in
    // the middle, passes the rim at 161 mm after about 2 s.
    let r = study("open_loop_step");
    assert_eq!(r.end.as_str(), "ball_left_plate");
    let t_end = r.trace.last().unwrap().t;
    let sin_phi = 0.024 / 0.165 * 5f64.to_radians().sin();
    let a = 5.0 / 7.0 * 9.80665 * (sin_phi - 0.001 * sin_phi.asin().cos());
    let expected = 1.0 + (2.0 * 0.161 / a).sqrt();
    // Servo travel (≈ 17 ms), the PWM latch and the tick granularity add well under 0.2 s.
    assert!(
        (t_end - expected).abs() < 0.2,
        "left at {t_end} s, expected about {expected} s"
    );
}

#[test]
fn literal_and_reduced_mpc_give_the_same_run() {
    let reduced = study("mpc3_median"); // median filter, reduced law
    let scene_path = ballplate_tests::repo_path("scenes/studies/mpc3_literal.toml");
    let literal = run(&Scene::load(&scene_path).unwrap(), None).unwrap();
    let reduced_mean = run(
        &ballplate_tests::paper_on_ideal_lab("fig05_mpc3", &[]),
        None,
    )
    .unwrap();
    // Same plant, seed and filter: the two forms of eq. 34 differ by f32 rounding only, which
    // can flip a PWM tick now and then; the ISE must agree to 1 %.
    let (a, b) = (literal.metrics.ise, reduced_mean.metrics.ise);
    assert!(
        (a.x / b.x - 1.0).abs() < 0.01 && (a.y / b.y - 1.0).abs() < 0.01,
        "{a:?} vs {b:?}"
    );
    // The median run is a different run (another filter), but also settles.
    assert!(reduced.metrics.settling_s.x.is_some());
}

#[test]
fn breakaway_resistance_barely_changes_the_mpc2_stall() {
    // With μ_s = 3 μ_r the ball is held on steeper tilts while nothing moves, but every servo
    // step unseats it (see the scene). So the stalls stay within one of the paper plant's, and
    // a dent fifty times deeper than the rolling value gives the same run as three times: what
    // ends a stall is a servo step, not the drive outgrowing μ_s.
    let base = study("mpc2_breakaway");
    let paper = run(
        &ballplate_tests::paper_on_ideal_lab("fig04_mpc2", &[]),
        None,
    )
    .unwrap();
    let (b, p) = (&base.metrics, &paper.metrics);
    assert!(
        b.stalls > 0 && b.stalls.abs_diff(p.stalls) <= 1,
        "{} vs {}",
        b.stalls,
        p.stalls
    );
    let mut scene = Scene::load(&ballplate_tests::repo_path(
        "scenes/studies/mpc2_breakaway.toml",
    ))
    .unwrap();
    scene.plant.ball.static_rolling_resistance = Some(0.05);
    let deep = run(&scene, None).unwrap();
    assert_eq!(deep.metrics.stalls, b.stalls);
    assert_eq!((deep.metrics.ise.x, deep.metrics.ise.y), (b.ise.x, b.ise.y));
}

#[test]
fn neither_reading_of_the_pid_units_fits_pd_and_pid_together() {
    // Table 4 times the PID (3.75 s on x, 4.5 s on y, "significant overshoot") and Table 3
    // gives PD 4.6 times the PID's ISE for its steady-state error. Of the two readings of K
    // that carry a natural factor (servo or plate degrees per mm), neither fits. Read as plate degrees per
    // mm, the PID settles with overshoot, near the paper's times; but the PD, four times as
    // stiff as the paper scenes' reading, then settles too, with under 1 mm of error and less
    // ISE than the PID. The paper scenes' reading fails the other way: the PID never settles.
    let pid = study("pid_plate_units").metrics;
    let pd = study("pd_plate_units").metrics;
    let (tx, ty) = (pid.settling_s.x.unwrap(), pid.settling_s.y.unwrap());
    assert!(tx.avg < 5.0 && ty.avg < 5.0, "{tx:?} {ty:?}");
    assert!(pid.overshoot_pct.x > 10.0 && pid.overshoot_pct.y > 10.0);
    assert!(pd.settling_s.x.is_some() && pd.settling_s.y.is_some());
    assert!(pd.steady_error_mm.x < 1.0 && pd.steady_error_mm.y < 1.0);
    assert!(pd.ise.x + pd.ise.y < pid.ise.x + pid.ise.y);

    let paper = |name: &str| {
        run(&ballplate_tests::paper_on_ideal_lab(name, &[]), None)
            .unwrap()
            .metrics
    };
    let paper_pid = paper("fig09_pid");
    assert!(paper_pid.settling_s.x.is_none() && paper_pid.settling_s.y.is_none());
}
