//! The paper's ledger on the twin (`ballplate_lab::ledger`): its signal claims hold where the
//! readings are clean and break where the panel's slow read noise shakes the arms, and the
//! loop variants it runs behave as their claims need to be judged.

use ballplate_lab::ledger::{Entry, signals, variants};
use ballplate_lab::metrics::Metrics;
use ballplate_lab::overrides::{Override, parse};
use ballplate_lab::run;

fn metrics(figure: &str, extra: &[&str]) -> Metrics {
    let extra: Vec<Override> = extra.iter().map(|o| parse(o).unwrap()).collect();
    let scene = ballplate_tests::paper_on_ideal_lab(figure, &extra);
    run(&scene, None).unwrap().metrics
}

fn claim<'a>(e: &'a [Entry], part: &str) -> &'a Entry {
    e.iter()
        .find(|e| e.claim.contains(part))
        .unwrap_or_else(|| panic!("no claim with {part}: {e:?}"))
}

#[test]
fn mpc3s_arms_are_still_on_the_ideal_lab_and_shake_under_slow_panel_noise() {
    let (clean, noisy) = std::thread::scope(|s| {
        let clean = s.spawn(|| metrics("fig05_mpc3", &[]));
        // The slow read noise's largest value (20 counts, 1.6 mm on x): interference the mean
        // of a period does not average away.
        let noisy = s.spawn(|| metrics("fig05_mpc3", &["plant.panel.slow_noise_counts=20"]));
        (clean.join().unwrap(), noisy.join().unwrap())
    });
    let on = |m: &Metrics| signals::entries(&[("mpc3".to_string(), m.clone())]);
    let (c, n) = (on(&clean), on(&noisy));
    for part in ["arms are still", "eliminate all measurement errors"] {
        assert!(
            claim(&c, part).holds,
            "ideal lab, {part}: {:?}",
            claim(&c, part)
        );
        assert!(
            !claim(&n, part).holds,
            "slow noise, {part}: {:?}",
            claim(&n, part)
        );
    }
    let du = |m: &Metrics| signals::larger(m.settled_rms_du_deg).unwrap();
    assert!(
        du(&noisy) > 4.0 * du(&clean),
        "{} vs {}",
        du(&noisy),
        du(&clean)
    );
}

#[test]
fn the_derivative_on_the_measurement_shakes_the_pids_arms_on_a_noisy_reading() {
    // The ideal lab's reading is the mean of 50 samples of white noise (about 0.02 mm): there
    // is little for a derivative to amplify. With the slow read noise there is.
    let noisy = ["plant.panel.slow_noise_counts=20"];
    let (estimate, measurement) = std::thread::scope(|s| {
        let e = s.spawn(|| metrics("fig09_pid", &noisy));
        let m = s.spawn(|| {
            let extra: Vec<Override> = noisy.iter().map(|o| parse(o).unwrap()).collect();
            let base = ballplate_tests::paper_on_ideal_lab("fig09_pid", &extra);
            let scene = variants::Change::DerivativeOnMeasurement.apply(base);
            run(&scene, None).unwrap().metrics
        });
        (e.join().unwrap(), m.join().unwrap())
    });
    let du = |m: &Metrics| signals::larger(m.settled_rms_du_deg).unwrap();
    assert!(
        du(&measurement) > 2.0 * du(&estimate) && du(&measurement) > signals::DEAD_BAND_DEG,
        "measurement {} vs estimate {}",
        du(&measurement),
        du(&estimate)
    );
    let figures = [("pid".to_string(), estimate)];
    let variant = [("pid_derivative_on_measurement".to_string(), measurement)];
    let e = variants::entries(&figures, &variant);
    assert!(claim(&e, "vibrate strongly").holds, "{e:?}");
}

#[test]
fn mpc3s_overshoot_on_the_ideal_lab_is_its_designs_on_the_design_model() {
    // §5's "no overshoot" is the one signal claim every plant breaks. The design itself
    // predicts the twin's number: the unconstrained loop on the design model, state exact,
    // overshoots a step by 6.4 / 8.6 %, and the ideal lab's MPC3 by the same within a point
    // (about 0.3 mm of a 25-30 mm step: the white reading noise, 1 µs PWM steps and the
    // 5 µs dead band the ideal lab keeps). A plant near the design cannot hold the claim.
    let twin = metrics("fig05_mpc3", &[]);
    let d = ballplate_design::design(
        ballplate_design::Preset::Mpc3,
        &ballplate_design::DesignOptions::default(),
    )
    .unwrap();
    let design = ballplate_design::step_overshoot_pct(&d).unwrap();
    let twin = [twin.overshoot_pct.x, twin.overshoot_pct.y];
    for n in 0..2 {
        assert!(design[n] > 5.0, "design {design:?}");
        assert!(
            (twin[n] - design[n]).abs() < 1.0,
            "axis {n}: twin {twin:?} vs design {design:?}"
        );
    }
}

/// `figure` on the ideal lab with `extra`, and its variant with the derivative on the
/// measurement.
fn with_derivative_on_measurement(figure: &str, extra: &[&str]) -> Metrics {
    let extra: Vec<Override> = extra.iter().map(|o| parse(o).unwrap()).collect();
    let base = ballplate_tests::paper_on_ideal_lab(figure, &extra);
    run(&variants::Change::DerivativeOnMeasurement.apply(base), None)
        .unwrap()
        .metrics
}

#[test]
fn a_mains_hum_shakes_the_raw_derivative_and_not_mpc3_once_the_filter_trusts_the_reading_less() {
    // 20 counts at 50.05 Hz leave at most 0.2 mm after a period's mean, changing sign every
    // period: the loop's Nyquist frequency, where the PD's raw derivative answers 4.4 °/mm and
    // MPC3 5.9 °/mm with the default filter, 2.6 °/mm with σ_y = 1 mm
    // (`reading_error_response.rs`). So the hum shakes MPC3's arms past the dead band with the
    // default filter, and with the filter at 1 mm it shakes the PD's and not MPC3's: the two
    // §5 claims that no stationary noise can hold together.
    let hum = ["plant.panel.hum_counts=20", "plant.panel.hum_hz=50.05"];
    let trusting_less = [hum[0], hum[1], "kalman.sigma_position_mm=1"];
    let (mpc3_default, mpc3, pd, pd_raw) = std::thread::scope(|s| {
        let a = s.spawn(|| metrics("fig05_mpc3", &hum));
        let b = s.spawn(|| metrics("fig05_mpc3", &trusting_less));
        let c = s.spawn(|| metrics("fig08_pd", &trusting_less));
        let d = with_derivative_on_measurement("fig08_pd", &trusting_less);
        (a.join().unwrap(), b.join().unwrap(), c.join().unwrap(), d)
    });
    let still = |m: &Metrics| {
        let e = signals::entries(&[("mpc3".to_string(), m.clone())]);
        claim(&e, "arms are still").holds
    };
    assert!(
        !still(&mpc3_default),
        "{:?}",
        mpc3_default.settled_rms_du_deg
    );
    assert!(still(&mpc3), "{:?}", mpc3.settled_rms_du_deg);
    let figures = [("pd".to_string(), pd)];
    let variant = [("pd_derivative_on_measurement".to_string(), pd_raw)];
    let e = variants::entries(&figures, &variant);
    assert!(claim(&e, "vibrate strongly").holds, "{e:?}");
    // The hum is bounded: the resting ball is still read within the reading-error bound.
    let e = signals::entries(&[("mpc3".to_string(), mpc3.clone())]);
    assert!(claim(&e, "very rarely").holds, "{e:?}");
}
