//! The lag-aware MPC (`ballplate_control::controllers::lag_aware_mpc`, gains from
//! `ballplate_design::lag_aware_mpc`): its model is the closed-form zero-order hold of the
//! augmented axis, it is the paper's MPC when the lag vanishes, and its filter follows the arm
//! it never measures.

// Matrices are read by row and column index; indices read best there.
#![allow(clippy::needless_range_loop)]

use ballplate_control::ControlLoop;
use ballplate_control::controllers::lag_aware_mpc::LagAwareMpc;
use ballplate_design::{Preset, design, lag_aware_mpc};
use ballplate_lab::controller::{design_options, loop_settings};
use ballplate_lab::overrides::{load_plant_file, load_scene, parse};
use ballplate_lab::{Command, End, Scene, Twin, run};
use ballplate_tests::repo_path;

/// Figure 5's scene on the ideal lab (`scenes/labs/ideal_lab.toml`: no lean, lag or backlash)
/// with no dead band either, then `sets`.
fn ideal(sets: &[&str]) -> Scene {
    let mut all = load_plant_file(&repo_path("scenes/labs/ideal_lab.toml")).unwrap();
    all.push(parse("plant.servo.deadband_us=0").unwrap());
    all.extend(sets.iter().map(|s| parse(s).unwrap()));
    load_scene(&repo_path("scenes/paper/fig05_mpc3.toml"), &all).unwrap()
}

#[test]
fn the_augmented_model_is_the_closed_form_zero_order_hold() {
    // Over one period T with the input held: ϕ(T) = u + (ϕ₀ − u) E, E = e^(−T/τ); v and x
    // integrate C ϕ once and twice.
    let d = design(Preset::Mpc3, &design_options(&ideal(&[]))).unwrap();
    let lag = [0.07, 0.03];
    let g = lag_aware_mpc(&d, lag).unwrap();
    let t = d.ts;
    for (a, c) in [d.geometry.c_x(), d.geometry.c_y()].into_iter().enumerate() {
        let tau = lag[a];
        let e = (-t / tau).exp();
        let s = tau * (1.0 - e);
        let want_a = [
            [1.0, t, c * tau * (t - s)],
            [0.0, 1.0, c * s],
            [0.0, 0.0, e],
        ];
        let want_b = [c * (t * t / 2.0 - tau * (t - s)), c * (t - s), 1.0 - e];
        let close =
            |got: f32, want: f64| (f64::from(got) - want).abs() <= 1e-6 * want.abs().max(1e-3);
        for i in 0..3 {
            for j in 0..3 {
                let got = g.axes[a].a[i][j];
                assert!(
                    close(got, want_a[i][j]),
                    "axis {a} A[{i}][{j}] {got} vs {}",
                    want_a[i][j]
                );
            }
            let got = g.axes[a].b[i];
            assert!(
                close(got, want_b[i]),
                "axis {a} B[{i}] {got} vs {}",
                want_b[i]
            );
        }
        // The filter corrects the arm, which is never measured, only through the position.
        assert!(g.axes[a].l[2].abs() > 0.0 && g.axes[a].l[0] > 0.0 && g.axes[a].l[0] < 1.0);
    }
}

#[test]
fn with_a_vanishing_lag_it_is_the_papers_mpc() {
    // τ = 1 ms, a fiftieth of the period: the augmented model is the paper's to within
    // e^(−50) and a 1 ms delay; the filter differs only by the arm's noise, so the runs agree
    // to within 2 % of ISE per axis (measured: 0.2 % and 0.7 %).
    let paper = run(&ideal(&[]), None).unwrap();
    let lagged = run(&ideal(&["controller.lag_s=[0.001, 0.001]"]), None).unwrap();
    assert_eq!(lagged.controller, "mpc3_lag");
    assert_eq!(lagged.end, End::Completed);
    for (p, l) in [
        (paper.metrics.ise.x, lagged.metrics.ise.x),
        (paper.metrics.ise.y, lagged.metrics.ise.y),
    ] {
        assert!(
            (l - p).abs() < 0.02 * p,
            "ISE {l} against the paper's law's {p}"
        );
    }
}

#[test]
fn its_filter_follows_the_arm_it_never_measures() {
    // A plant whose servos lag 80 ms and nothing else: the law's estimate of the arm's angle
    // stays within 0.5° of the true arm over the run, where the arm swings up to 4°. What the
    // model leaves out bounds it: the PWM frame latches a command up to 20 ms late, the timer
    // quantises it to 0.1°, the servo's rate limit caps the first ms of a step (measured:
    // 0.25° at worst).
    let scene = ideal(&["plant.servo.lag_s=0.08", "controller.lag_s=[0.08, 0.08]"]);
    let preset = Preset::from_name(&scene.controller.preset).unwrap();
    let gains =
        lag_aware_mpc(&design(preset, &design_options(&scene)).unwrap(), [0.08; 2]).unwrap();
    let mut lp = ControlLoop::with_law(loop_settings(&scene).unwrap(), LagAwareMpc::new(gains));
    let mut twin = Twin::new(&scene, None).unwrap();
    let (mut worst, mut largest_arm, mut arm) = (0.0f64, 0.0f64, None);
    while !twin.is_done() {
        let period = twin.period();
        let setpoint = [period.setpoint[0] as f32, period.setpoint[1] as f32];
        let out = ballplate_control::Controller::tick(&mut lp, period.raw, setpoint);
        // The estimate x̂(k) is of the state at the start of this period: the arm the last
        // period ended with.
        if let (Some(true_arm), t) = (arm, period.t) {
            for a in 0..2 {
                if let (Some(x), true) = (lp.law().estimate(a), t > 1.0) {
                    let true_arm: [f64; 2] = true_arm;
                    worst = worst.max((f64::from(x[2]) - true_arm[a]).abs());
                    largest_arm = largest_arm.max(true_arm[a].abs());
                }
            }
        }
        let outcome = twin.step(Command::Compare(out.compare), Some(&out));
        arm = Some(outcome.truth.servo_angle);
    }
    eprintln!(
        "worst arm estimate error {:.3}°, largest arm {:.2}°",
        worst.to_degrees(),
        largest_arm.to_degrees()
    );
    assert!(largest_arm.to_degrees() > 3.0, "the arms hardly moved");
    assert!(
        worst.to_degrees() < 0.5,
        "the estimate was {:.3}° off",
        worst.to_degrees()
    );
}
