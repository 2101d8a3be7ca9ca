//! Where the twin departs from the paper, the paper's own model says the same. These tests run
//! the designed controllers on the ideal discrete model of eq. 19-21 (ZOH), with exact state
//! and no friction, noise or servo: nothing of the twin.

use ballplate_design::{DesignOptions, Preset, design, unit_step_outputs};

/// ISE per axis (cm² per 50 ms sample), overshoot (%) and settling time into ±3 mm (s, the
/// twin's band) of a 25 mm step on both axes, 10 s.
fn step_response(preset: Preset) -> ([f64; 2], [f64; 2], [f64; 2]) {
    let d = design(preset, &DesignOptions::default()).unwrap();
    let step = 0.025;
    // The state before each of the 200 periods: at rest, then the design's unit response.
    let outputs = unit_step_outputs(&d, 200).unwrap();
    let y = std::iter::once([0.0; 2]).chain(outputs.into_iter().take(199));
    let mut ise = [0.0; 2];
    let mut peak = [0.0f64; 2];
    let mut settled = [0.0f64; 2];
    for (k, y) in y.enumerate() {
        for n in 0..2 {
            let pos = step * y[n];
            ise[n] += ((pos - step) * 100.0).powi(2);
            peak[n] = peak[n].max(pos);
            if (pos - step).abs() > 0.003 {
                settled[n] = (k + 1) as f64 * d.model.ts;
            }
        }
    }
    (
        ise,
        peak.map(|p| 100.0 * (p - step).max(0.0) / step),
        settled,
    )
}

#[test]
fn on_the_papers_model_mpc1_and_lqr3_beat_mpc3_in_ise() {
    // Table 3 ranks MPC3 first. On the model the gains were designed on, MPC1 (λ = 0.35, 1.1)
    // and LQR3 reach lower ISE than MPC3 (λ = 0.8, 5) for any step, since ISE scales with the
    // step squared: MPC3's first place must come from effects of the real rig.
    let sum = |p| {
        let (ise, _, _) = step_response(p);
        ise[0] + ise[1]
    };
    let mpc3 = sum(Preset::Mpc3);
    assert!(sum(Preset::Mpc1) < mpc3);
    assert!(sum(Preset::Lqr3) < mpc3);
}

#[test]
fn on_the_papers_model_mpc3_overshoots_and_lqr3_settles_first() {
    // §5 describes MPC3 as "no overshoot" and LQR2/3 as settling "approximately two times
    // longer". On the model the gains were designed on, MPC3 overshoots a step by more than
    // 5 % on both axes; LQR3 enters a ±3 mm band no later than MPC3 on either axis, and LQR2
    // within 1.5 times MPC3's time on x and sooner on y.
    // LQR2/3 (dlqr, ζ ≈ 0.71 per axis) overshoot by about 4.3 %, inside the ledger's 5 %, and
    // MPC3 by more on each axis: the order §5 reports is not the printed gains' on the printed
    // model, so what kept the rig's MPC3 from overshooting lies outside the design.
    let (_, os3, t3) = step_response(Preset::Mpc3);
    let (_, os_lqr2, t_lqr2) = step_response(Preset::Lqr2);
    let (_, os_lqr3, t_lqr3) = step_response(Preset::Lqr3);
    assert!(os3[0] > 5.0 && os3[1] > 5.0, "{os3:?}");
    for n in 0..2 {
        for os in [os_lqr2[n], os_lqr3[n]] {
            assert!(
                (3.0..5.0).contains(&os) && os < os3[n],
                "{os} vs MPC3 {os3:?}"
            );
        }
    }
    assert!(
        t_lqr3[0] <= t3[0] && t_lqr3[1] < t3[1],
        "{t_lqr3:?} vs {t3:?}"
    );
    assert!(
        t_lqr2[0] < 1.5 * t3[0] && t_lqr2[1] < t3[1],
        "{t_lqr2:?} vs {t3:?}"
    );
}

#[test]
fn on_the_papers_model_lqr1_does_not_overshoot() {
    // §5: "LQR1 allows a shortening of that time, but overshoot appears". K_1 places a double
    // pole at 0.9404 (± 0.0019i): a critically damped loop without overshoot, and slower than
    // LQR2.
    let (ise1, os1, _) = step_response(Preset::Lqr1);
    let (ise2, _, _) = step_response(Preset::Lqr2);
    assert!(os1[0] < 0.5 && os1[1] < 0.5, "{os1:?}");
    assert!(ise1[0] > ise2[0] && ise1[1] > ise2[1]);
}

#[test]
fn the_papers_pid_gains_are_nearly_undamped_on_the_model() {
    // K (e + (1/T_i)∫e + T_d ė) with e in mm and u in degrees: the closed loop
    // s³ + C K' T_d s² + C K' s + C K'/T_i (K' = K·1000·π/180) has its dominant pair at a
    // damping ratio of about 0.1 on both axes; its envelope needs more than 10 s to shrink a
    // 25 mm error into a 3 mm band, longer than each set-point is held.
    let geometry = ballplate_design::Geometry::PAPER;
    for (c, k) in [(geometry.c_x(), 0.09), (geometry.c_y(), 0.08)] {
        let kp = k * 1000.0 * std::f64::consts::PI / 180.0;
        let (ti, td) = (1.5, 0.6);
        // Companion matrix of s³ + a2 s² + a1 s + a0.
        let (a2, a1, a0) = (c * kp * td, c * kp, c * kp / ti);
        let m = nalgebra::Matrix3::new(-a2, -a1, -a0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
        let roots = m.complex_eigenvalues();
        let pair = roots.iter().find(|r| r.im > 1e-9).unwrap();
        let zeta = -pair.re / pair.norm();
        assert!(zeta > 0.0 && zeta < 0.15, "ζ = {zeta}");
        let envelope_s = (25.0f64 / 3.0).ln() / -pair.re;
        assert!(envelope_s > 10.0, "{envelope_s} s");
    }
}
