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
fn breakaway_resistance_lengthens_the_mpc2_stall_into_stick_slip() {
    // The paper (§5): MPC2's ball "stops a few millimeters under or over the set-point", its
    // mild moves "unable to overcome the static friction force … for a few seconds. After that
    // time, the ball moves and stops on the other side." With the ball held in its dent up to
    // μ_s while the servos move the plate, a breakaway resistance above the rolling one holds
    // it longer: the disturbance model must wind the tilt up to tan Φ = μ_s, and the ball that
    // breaks away then rolls against μ_r only, past the set-point, and sticks on the far side.
    let sticky = study("mpc2_breakaway");
    let mut scene = Scene::load(&ballplate_tests::repo_path(
        "scenes/studies/mpc2_breakaway.toml",
    ))
    .unwrap();
    scene.plant.ball.static_rolling_resistance = None;
    let plain = run(&scene, None).unwrap();
    let (s, p) = (&sticky.metrics, &plain.metrics);
    eprintln!(
        "measured: μ_s = 3 μ_r: {} stalls, {:.2} s; μ_s = μ_r: {} stalls, {:.2} s",
        s.stalls, s.stalled_s, p.stalls, p.stalled_s
    );
    assert!(
        s.stalled_s > p.stalled_s + 2.0,
        "stalled {} s vs {} s",
        s.stalled_s,
        p.stalled_s
    );
    // Stick-slip, on one set-point held 50 s: the ball rests (below 0.5 mm/s for at least
    // 0.5 s) off the set-point, breaks away, and rests again on the other side.
    let held = study("mpc2_stick_slip");
    let rests = rests_off_setpoint(&held.trace, 0);
    eprintln!("measured: stick-slip rests on x, error mm: {rests:.2?}");
    let sides = rests
        .windows(2)
        .filter(|w| w[0].signum() != w[1].signum())
        .count();
    assert!(
        rests.len() >= 4 && sides >= 3,
        "rests {rests:?}: the ball does not stop on alternate sides"
    );
}

/// The errors [mm] on `axis` at which the ball rested (speed below 0.5 mm/s for at least
/// 10 periods) more than 0.5 mm off a held set-point.
fn rests_off_setpoint(rows: &[ballplate_lab::trace::TraceRow], axis: usize) -> Vec<f64> {
    let mut rests = Vec::new();
    let mut start: Option<usize> = None;
    for (i, r) in rows.iter().enumerate() {
        let still = r.true_vel[axis].abs() < 5e-4;
        match (still, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) | (true, Some(s)) if !still || i + 1 == rows.len() => {
                let a = &rows[s];
                let e = (a.true_pos[axis] - a.setpoint[axis]) * 1e3;
                if i - s >= 10 && e.abs() > 0.5 && a.setpoint == r.setpoint {
                    rests.push(e);
                }
                start = None;
            }
            _ => {}
        }
    }
    rests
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
