//! The resistive panel and ADC: readings, dropouts, displaced samples, seeds, bounces.

mod common;

use ballplate_twin::panel::{Panel, PanelInput, ReadingKind};
use ballplate_twin::{Plant, PlantParams};
use common::PERIOD;

fn is_no_touch(s: [f32; 2]) -> bool {
    (s[0].is_nan() && s[1].is_nan()) || s == [0.0, 0.0]
}

/// With the ball resting, readings equal the true position within the ADC noise.
#[test]
fn resting_ball_reads_its_true_position_within_noise() {
    let p = PlantParams::default();
    let xy = [0.05, -0.03];
    let mut plant = Plant::new(&p, xy, 11).unwrap();
    let panel = Panel::new(&p.panel, [p.plate.width_m, p.plate.height_m], 0.001, 0);
    let mut samples = [[0.0f32; 2]; PERIOD];
    for _ in 0..4 {
        plant.step_period([1150, 1100], &mut samples);
    }
    let truth = plant.counts_truth(&panel);
    let sigma = p.panel.noise_counts;
    let (mut n, mut sum, mut bad) = (0usize, [0.0f64; 2], 0u32);
    for _ in 0..40 {
        let report = plant.step_period([1150, 1100], &mut samples);
        bad += report.dropouts + report.displaced;
        assert_eq!(report.contact_steps, PERIOD as u32);
        for s in samples.iter().filter(|s| !is_no_touch(**s)) {
            let d = [f64::from(s[0]) - truth[0], f64::from(s[1]) - truth[1]];
            // Displaced readings aside (≈ 2e-4 per sample), each is within 6 σ + rounding.
            if d[0].abs() > 6.0 * sigma + 0.5 || d[1].abs() > 6.0 * sigma + 0.5 {
                continue; // a displaced reading, already counted by the report
            }
            n += 1;
            sum[0] += d[0];
            sum[1] += d[1];
        }
    }
    eprintln!("measured: {bad} errors in 2000 resting samples, {n} within noise");
    // 2000 samples at 2·2e-4 error rate: expect 0.8 errors; 6 allows Poisson tails.
    assert!(bad <= 6, "{bad} errors at rest");
    assert!(n >= 1990);
    // The mean error is within 4 σ/√n (plus half a count of rounding bias at most).
    for (axis, total) in sum.iter().enumerate() {
        let mean = total / n as f64;
        assert!(
            mean.abs() < 4.0 * sigma / (n as f64).sqrt() + 0.5,
            "axis {axis}: mean {mean}"
        );
    }
}

/// Forced lift-off — the plate under the ball drops away faster than gravity can follow —
/// produces counted dropouts, and every sample in flight reads no touch.
#[test]
fn forced_lift_off_gives_counted_dropouts() {
    let p = PlantParams::default();
    // At x = 0.14 m the plate moves 0.14 · dΦ/dt ≈ 0.1 m/s down the moment the servo starts.
    let mut plant = Plant::new(&p, [0.14, 0.0], 5).unwrap();
    let mut samples = [[0.0f32; 2]; PERIOD];
    for _ in 0..4 {
        let r = plant.step_period([1150, 1100], &mut samples);
        assert_eq!(r.dropouts, 0);
    }
    let mut one = [[0.0f32; 2]; 1];
    let (mut dropouts, mut flight, mut flight_dropouts) = (0u32, 0u32, 0u32);
    for _ in 0..100 {
        let r = plant.step_period([1300, 1100], &mut one);
        dropouts += r.dropouts;
        if r.contact_steps == 0 {
            flight += 1;
            flight_dropouts += r.dropouts;
            assert!(is_no_touch(one[0]), "reading in flight: {:?}", one[0]);
        }
    }
    eprintln!("measured: {flight} steps in flight, {dropouts} dropouts in 100 steps");
    // Catch-up takes ~2v/g ≈ 20 ms: at least 10 steps airborne.
    assert!(flight >= 10, "only {flight} steps in flight");
    assert_eq!(flight_dropouts, flight);
    assert!(dropouts >= flight);
}

/// The same seed gives the same readings bit for bit; another seed gives other readings.
#[test]
fn same_seed_same_readings_bit_for_bit() {
    let p = PlantParams::default();
    let run = |seed: u64| {
        let mut plant = Plant::new(&p, [0.03, 0.02], seed).unwrap();
        let mut out = Vec::new();
        let mut samples = [[0.0f32; 2]; PERIOD];
        for k in 0..40u16 {
            // A scripted wobble so the ball rolls and the error model is exercised.
            let c = if (k / 5) % 2 == 0 {
                [1200, 1060]
            } else {
                [1100, 1140]
            };
            plant.step_period(c, &mut samples);
            out.extend(samples.iter().map(|s| [s[0].to_bits(), s[1].to_bits()]));
        }
        out
    };
    let a = run(42);
    assert_eq!(a, run(42));
    let b = run(43);
    assert_ne!(a, b);
}

/// Dropped from 5 cm the ball bounces per the restitution — first rebound apex ≈ e² h — and
/// the panel reports no touch through every flight.
#[test]
fn dropped_ball_bounces_and_the_panel_reports_the_gaps() {
    let p = PlantParams::default();
    let e = p.ball.restitution;
    let r = p.ball.radius_m();
    let h = 0.05;
    let mut plant = Plant::new(&p, [0.0, 0.0], 9).unwrap();
    plant.place_ball_above([0.0, 0.0], h);
    let mut one = [[0.0f32; 2]; 1];
    let mut heights = Vec::new();
    let mut contacts = Vec::new();
    let mut dropouts = 0u32;
    for _ in 0..600 {
        let report = plant.step_period([1150, 1100], &mut one);
        let t = plant.truth();
        heights.push(t.ball_world[2] - r);
        contacts.push(t.contact);
        dropouts += report.dropouts;
        if !t.contact {
            assert!(is_no_touch(one[0]), "reading while airborne at t = {}", t.t);
        }
    }
    let first = contacts.iter().position(|&c| c).expect("never landed");
    // Free fall of 5 cm takes √(2h/g) = 101 ms.
    assert!((95..=105).contains(&first), "landed at step {first}");
    let leave = first
        + contacts[first..]
            .iter()
            .position(|&c| !c)
            .expect("no bounce");
    let back = leave
        + contacts[leave..]
            .iter()
            .position(|&c| c)
            .expect("never came back");
    let apex = heights[leave..back]
        .iter()
        .copied()
        .fold(f64::MIN, f64::max);
    let expected = e * e * h;
    eprintln!(
        "measured: landed at step {first}, apex {apex} m (e² h = {expected} m), gap {} steps, {dropouts} dropouts",
        back - leave
    );
    // 5 %: the impact is resolved within one 1 ms step (≤ 1 mm of travel at 1 m/s).
    assert!(
        (apex / expected - 1.0).abs() < 0.05,
        "apex {apex} m, expected {expected} m"
    );
    // Flight after the first bounce: 2·√(2 e² h/g) ≈ 101 ms, all reported as gaps.
    let gap = (back - leave) as u32;
    assert!(gap > 80, "gap of {gap} steps");
    assert!(dropouts >= first as u32 + gap);
}

fn kinds(panel: &mut Panel, input: &PanelInput, n: usize) -> (usize, usize, usize, usize) {
    let (mut touch, mut displaced, mut nan, mut zero) = (0, 0, 0, 0);
    for _ in 0..n {
        let (s, kind) = panel.sample(input);
        match kind {
            ReadingKind::Touch => touch += 1,
            ReadingKind::Displaced => displaced += 1,
            ReadingKind::NoTouch if s[0].is_nan() => nan += 1,
            ReadingKind::NoTouch => {
                assert_eq!(s, [0.0, 0.0]);
                zero += 1
            }
        }
    }
    (touch, displaced, nan, zero)
}

/// The pressure model: nothing below the threshold (0 or NaN, both), displaced and lost
/// readings in the marginal band, and error rates that grow with rolling speed.
#[test]
fn panel_error_model_follows_the_normal_force_and_speed() {
    let p = PlantParams::default();
    let a = &p.panel;
    let mut panel = Panel::new(a, [p.plate.width_m, p.plate.height_m], 0.001, 17);
    let n = 20_000;
    let at = |force: f64, speed: f64| PanelInput {
        position: [0.01, 0.02],
        contact: true,
        normal_force: force,
        speed,
    };
    // Binomial σ of a fraction over 20 000 draws is ≤ 0.0035; 0.015 is > 4 σ.
    let tol = 0.015;

    let (touch, displaced, nan, zero) = kinds(&mut panel, &at(0.9 * a.touch_threshold_n, 0.0), n);
    assert_eq!((touch, displaced), (0, 0));
    assert!(
        ((nan as f64 / n as f64) - a.nan_fraction).abs() < tol,
        "{nan} NaN, {zero} zero"
    );

    let no_contact = PanelInput {
        contact: false,
        ..at(1.0, 0.0)
    };
    let (touch, displaced, _, _) = kinds(&mut panel, &no_contact, 1000);
    assert_eq!((touch, displaced), (0, 0));

    // At the threshold: the full marginal probabilities.
    let (_, displaced, nan, zero) = kinds(&mut panel, &at(a.touch_threshold_n, 0.0), n);
    let frac = |k: usize| k as f64 / n as f64;
    let base_drop = a.rest_dropout_prob + a.marginal_dropout_prob;
    let base_wild = a.rest_displaced_prob + a.marginal_displaced_prob;
    assert!(
        (frac(nan + zero) - base_drop).abs() < tol,
        "lost {}",
        frac(nan + zero)
    );
    assert!(
        (frac(displaced) - base_wild).abs() < tol,
        "displaced {}",
        frac(displaced)
    );

    // Half-way through the band: half of that.
    let mid = a.touch_threshold_n + 0.5 * a.marginal_band_n;
    let (_, displaced, _, _) = kinds(&mut panel, &at(mid, 0.0), n);
    assert!((frac(displaced) - 0.5 * a.marginal_displaced_prob).abs() < tol);

    // A 100 g ball at rest: only the rare base errors.
    let (touch, ..) = kinds(&mut panel, &at(0.98, 0.0), n);
    assert!(frac(touch) > 0.998, "touch fraction {}", frac(touch));

    // Rolling at 0.2 m/s: 4 % lost and 2 % displaced with the default slopes.
    let (_, displaced, nan, zero) = kinds(&mut panel, &at(0.98, 0.2), n);
    let lost = a.rest_dropout_prob + 0.2 * a.dropout_per_speed;
    let wild = a.rest_displaced_prob + 0.2 * a.displaced_per_speed;
    assert!(
        (frac(nan + zero) - lost).abs() < tol,
        "lost {}",
        frac(nan + zero)
    );
    assert!(
        (frac(displaced) - wild).abs() < tol,
        "displaced {}",
        frac(displaced)
    );
}

/// The panel's scale and linearity error (`panel.scale_error`, `panel.linearity_error`): the
/// counts of x are those of the reading (1 + s) x + e · size · (ξ³ − ξ) / (2 / 3√3),
/// ξ = x / (size / 2); the bow is 0 at the centre and the edges and peaks at e · size at
/// ξ = ±1/√3; with both 0 the counts are the nominal ones bit for bit.
#[test]
fn scale_and_linearity_error_move_the_reading_as_their_closed_form_says() {
    let mut p = PlantParams::default();
    let size = [p.plate.width_m, p.plate.height_m];
    let nominal = Panel::new(&p.panel, size, 0.001, 0);
    p.panel.scale_error = ballplate_twin::PerAxis([0.05, -0.1]);
    p.panel.linearity_error = ballplate_twin::PerAxis([0.015, 0.0]);
    let off = Panel::new(&p.panel, size, 0.001, 0);
    let half = [0.5 * size[0], 0.5 * size[1]];
    let peak = half[0] / 3f64.sqrt();
    let counts_per_m = [4096.0 / size[0], 4096.0 / size[1]];
    let cases = [
        // (x, reading x): centre, edge, the bow's peak on either side.
        (0.0, 0.0),
        (half[0], 1.05 * half[0]),
        (-half[0], -1.05 * half[0]),
        (peak, 1.05 * peak - 0.015 * size[0]),
        (-peak, -1.05 * peak + 0.015 * size[0]),
    ];
    for (x, reading) in cases {
        let got = off.counts_of([x, 0.04])[0] - nominal.counts_of([0.0, 0.0])[0];
        let want = reading * counts_per_m[0];
        assert!(
            (got - want).abs() < 1e-9,
            "x {x}: {got} counts, want {want}"
        );
    }
    let y = 0.04;
    let got = off.counts_of([0.0, y])[1] - nominal.counts_of([0.0, 0.0])[1];
    assert!((got - 0.9 * y * counts_per_m[1]).abs() < 1e-9);
    // The bow's peak is the largest deviation from the straight line (1 + s) x.
    let worst = (0..=1000)
        .map(|i| -half[0] + size[0] * f64::from(i) / 1000.0)
        .map(|x| (off.reading_of(0, x) - 1.05 * x).abs())
        .fold(0.0, f64::max);
    assert!(
        worst <= 0.015 * size[0] * (1.0 + 1e-12) && worst > 0.0149 * size[0],
        "{worst}"
    );
    for x in [-0.1, -0.013, 0.0, 0.0721, 0.16] {
        let a = nominal.counts_of([x, -x]);
        let b = Panel::new(&PlantParams::default().panel, size, 0.001, 0).counts_of([x, -x]);
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        let plain = [
            x / size[0] * 4096.0 + 2048.0,
            -x / size[1] * 4096.0 + 2048.0,
        ];
        assert_eq!(a.map(f64::to_bits), plain.map(f64::to_bits));
    }
}

/// The slow read noise (`panel.slow_noise_counts`, `panel.slow_noise_time_s`) is the
/// Ornstein-Uhlenbeck process it is said to be: stationary variance σ² (plus the rounding's
/// 1/12), lag-k autocorrelation e^(−kΔt/τ), and, unlike the white noise, a period's mean of n
/// samples keeps Var = σ²/n² (n + 2 Σ_{k<n} (n − k) aᵏ), a = e^(−Δt/τ): what the mean filter
/// (eq. 37) cannot average away.
#[test]
fn slow_noise_is_an_ornstein_uhlenbeck_process_the_mean_keeps() {
    let mut p = PlantParams::default();
    p.panel.noise_counts = 0.0;
    p.panel.rest_dropout_prob = 0.0;
    p.panel.rest_displaced_prob = 0.0;
    p.panel.slow_noise_counts = 15.0;
    let (dt, n_period) = (0.001, PERIOD);
    let input = PanelInput {
        position: [0.01, -0.02],
        contact: true,
        normal_force: 0.98,
        speed: 0.0,
    };
    let size = [p.plate.width_m, p.plate.height_m];
    for tau in [0.01, 0.05] {
        p.panel.slow_noise_time_s = tau;
        let mut panel = Panel::new(&p.panel, size, dt, 3);
        let c = panel.counts_of(input.position);
        let n = 400_000;
        let r: Vec<f64> = (0..n)
            .map(|_| {
                let (s, kind) = panel.sample(&input);
                assert_eq!(kind, ReadingKind::Touch);
                f64::from(s[0]) - c[0]
            })
            .collect();
        let mean = r.iter().sum::<f64>() / n as f64;
        let var = r.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        let sigma2 = 15.0f64.powi(2);
        // An AR(1) series' sample variance has a relative standard error of
        // √(2 (1 + a²) / ((1 − a²) N)): 0.7 % at τ = 10 ms, 1.6 % at 50 ms; 5 % is > 3 of them.
        assert!(
            (var / (sigma2 + 1.0 / 12.0) - 1.0).abs() < 0.05,
            "τ {tau}: variance {var}"
        );
        let a = (-dt / tau).exp();
        for lag in [1usize, 10] {
            let cov = (0..n - lag)
                .map(|i| (r[i] - mean) * (r[i + lag] - mean))
                .sum::<f64>()
                / (n - lag) as f64;
            let want = a.powi(lag as i32);
            // The autocorrelation's standard error here is below 0.01.
            assert!(
                (cov / var - want).abs() < 0.03,
                "τ {tau}, lag {lag}: autocorrelation {} against {want}",
                cov / var
            );
        }
        let means: Vec<f64> = r
            .chunks_exact(n_period)
            .map(|w| w.iter().sum::<f64>() / n_period as f64)
            .collect();
        let m = means.iter().sum::<f64>() / means.len() as f64;
        let var_mean = means.iter().map(|v| (v - m).powi(2)).sum::<f64>() / means.len() as f64;
        let nf = n_period as f64;
        let want = sigma2 / (nf * nf)
            * (nf
                + 2.0
                    * (1..n_period)
                        .map(|k| (nf - k as f64) * a.powi(k as i32))
                        .sum::<f64>());
        // 8 000 period means, themselves correlated (a⁵⁰ ≤ 0.37): a relative standard error
        // below 2.5 %; 10 % is four of them. White noise of the same σ would give σ²/50,
        // a sixth to a fifteenth of `want`.
        assert!(
            (var_mean / want - 1.0).abs() < 0.10,
            "τ {tau}: variance of the period means {var_mean} against {want}"
        );
        assert!(want > 5.0 * sigma2 / nf, "τ {tau}: the mean keeps {want}");
    }
}

/// The motion noise (`panel.motion_noise_counts_per_m_s`, `panel.motion_noise_time_s`) is the
/// process it is said to be: at a steady speed v, an Ornstein-Uhlenbeck process of σ = k v
/// (stationary variance (k v)², plus the rounding's 1/12), whose period mean keeps σ²/n² (n + 2
/// Σ_{j<n} (n − j) aʲ), a = e^(−Δt/τ); at rest it dies away exactly as aⁿ (no innovation), so a
/// resting ball reads cleanly; and at 0 it is off: every reading as without it, bit for bit.
#[test]
fn motion_noise_grows_with_speed_and_dies_away_at_rest() {
    let mut p = PlantParams::default();
    p.panel.noise_counts = 0.0;
    p.panel.rest_dropout_prob = 0.0;
    p.panel.rest_displaced_prob = 0.0;
    p.panel.dropout_per_speed = 0.0;
    p.panel.displaced_per_speed = 0.0;
    let (dt, k, tau) = (0.001, 400.0, 0.004);
    p.panel.motion_noise_counts_per_m_s = k;
    p.panel.motion_noise_time_s = tau;
    let size = [p.plate.width_m, p.plate.height_m];
    let at = |speed: f64| PanelInput {
        position: [0.01, -0.02],
        contact: true,
        normal_force: 0.98,
        speed,
    };
    let mut panel = Panel::new(&p.panel, size, dt, 11);
    let c = panel.counts_of(at(0.0).position);
    let n = 400_000;
    let v = 0.1;
    let r: Vec<f64> = (0..n)
        .map(|_| f64::from(panel.sample(&at(v)).0[1]) - c[1])
        .collect();
    let mean = r.iter().sum::<f64>() / n as f64;
    let var = r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
    let sigma2 = (k * v).powi(2);
    // The AR(1) sample variance's relative standard error √(2 (1 + a²) / ((1 − a²) N)) is
    // 0.6 % here (a = 0.78); 4 % is more than 6 of them.
    assert!(
        (var / (sigma2 + 1.0 / 12.0) - 1.0).abs() < 0.04,
        "variance {var} against {sigma2}"
    );
    let a = (-dt / tau).exp();
    let n_period = PERIOD;
    let means: Vec<f64> = r
        .chunks_exact(n_period)
        .map(|w| w.iter().sum::<f64>() / n_period as f64)
        .collect();
    let m = means.iter().sum::<f64>() / means.len() as f64;
    let var_mean = means.iter().map(|x| (x - m).powi(2)).sum::<f64>() / means.len() as f64;
    let nf = n_period as f64;
    let want = sigma2 / (nf * nf)
        * (nf
            + 2.0
                * (1..n_period)
                    .map(|j| (nf - j as f64) * a.powi(j as i32))
                    .sum::<f64>());
    // 8 000 nearly independent period means (a⁵⁰ ≈ 4e-6): a relative standard error of 1.6 %;
    // 8 % is five of them. The mean of 50 removes most of it: a tenth of the variance.
    assert!(
        (var_mean / want - 1.0).abs() < 0.08,
        "variance of the period means {var_mean} against {want}"
    );
    assert!(want < 0.2 * sigma2, "{want}");
    // Brought to rest, the state decays as aⁿ with no new draw: after 200 samples (a²⁰⁰ ≈
    // 1e-22) the reading is the true count again, exactly.
    for _ in 0..200 {
        panel.sample(&at(0.0));
    }
    for _ in 0..1000 {
        let (s, _) = panel.sample(&at(0.0));
        assert_eq!([f64::from(s[0]), f64::from(s[1])], c.map(f64::round));
    }
    // Off (0), it draws nothing: the readings of a panel without it, bit for bit, however the
    // ball moves (the slow noise and the white noise on, to show the streams stay aligned).
    let mut on = PlantParams::default();
    on.panel.slow_noise_counts = 5.0;
    let mut off = on.clone();
    off.panel.motion_noise_counts_per_m_s = 0.0;
    off.panel.motion_noise_time_s = 0.03;
    let mut a_panel = Panel::new(&on.panel, size, dt, 4);
    let mut b_panel = Panel::new(&off.panel, size, dt, 4);
    for i in 0..5000 {
        let input = at(0.2 * (i as f64 * 0.01).sin().abs());
        let (ra, ka) = a_panel.sample(&input);
        let (rb, kb) = b_panel.sample(&input);
        assert_eq!((ra.map(f32::to_bits), ka), (rb.map(f32::to_bits), kb));
    }
}

/// The mains hum (`panel.hum_counts`, `panel.hum_hz`) is the sinusoid it is said to be: the
/// mean of n samples at Δt of A sin(ω t + φ) is A sin(n θ/2) / (n sin(θ/2)) · sin(φ + (n−1)θ/2)
/// from the window's start (θ = ω Δt); at 50 Hz and 1 ms samples a 50-sample period holds 2.5
/// cycles, so each period's mean is the last one's negated; the mean of 20 (one cycle) removes
/// it; and at 0 it is off: every reading as without it, bit for bit.
#[test]
fn mains_hum_leaves_a_residual_that_alternates_every_period() {
    let mut p = PlantParams::default();
    p.panel.noise_counts = 0.0;
    p.panel.rest_dropout_prob = 0.0;
    p.panel.rest_displaced_prob = 0.0;
    let amplitude = 60.0;
    p.panel.hum_counts = amplitude;
    let size = [p.plate.width_m, p.plate.height_m];
    let input = PanelInput {
        position: [0.01, -0.02],
        contact: true,
        normal_force: 0.98,
        speed: 0.0,
    };
    let mut panel = Panel::new(&p.panel, size, 0.001, 3);
    let c = panel.counts_of(input.position);
    let r: Vec<[f64; 2]> = (0..3000)
        .map(|_| {
            let s = panel.sample(&input).0;
            [f64::from(s[0]) - c[0], f64::from(s[1]) - c[1]]
        })
        .collect();
    let theta = std::f64::consts::TAU * 50.0 * 0.001;
    let mean_of = |from: usize, n: usize, axis: usize| {
        r[from..from + n].iter().map(|v| v[axis]).sum::<f64>() / n as f64
    };
    // The phase per axis, from the first sample's reading: A sin φ (within rounding) and the
    // sign of the next sample's change.
    for axis in 0..2 {
        let s0 = (r[0][axis] / amplitude).clamp(-1.0, 1.0);
        let rising = r[1][axis] > r[0][axis] || (r[1][axis] == r[0][axis] && s0 < 0.0);
        let phi = if rising {
            s0.asin()
        } else {
            std::f64::consts::PI - s0.asin()
        };
        // Rounding moves a reading by half a count at most, the phase read from it by
        // 0.5 / A / cos φ; the window means below move by at most 0.5 + that through A.
        let slack = 0.5 + 2.0;
        for period in 0..60 {
            let start = period * 50;
            let t0 = start as f64 * theta;
            let want = amplitude * (25.0 * theta).sin() / (50.0 * (theta / 2.0).sin())
                * (phi + t0 + 49.0 * theta / 2.0).sin();
            let got = mean_of(start, 50, axis);
            assert!(
                (got - want).abs() < slack,
                "axis {axis} period {period}: {got} vs {want}"
            );
            if period > 0 {
                let last = mean_of(start - 50, 50, axis);
                assert!((got + last).abs() < 1.0, "axis {axis}: {got} after {last}");
            }
            // One whole cycle's mean is the clean count, within rounding.
            assert!(mean_of(start, 20, axis).abs() <= 0.5, "axis {axis}");
        }
        // The largest residual of n = 50 is 0.128 A; of one sample, A.
        let peak50 = (0..60)
            .map(|k| mean_of(k * 50, 50, axis).abs())
            .fold(0.0, f64::max);
        assert!(peak50 < 0.128 * amplitude + 0.5, "{peak50}");
        let peak1 = r.iter().map(|v| v[axis].abs()).fold(0.0, f64::max);
        assert!((peak1 - amplitude).abs() <= 0.5, "{peak1}");
    }
    // Off, it draws nothing and moves nothing.
    let on = PlantParams::default();
    let mut off = on.clone();
    off.panel.hum_hz = 60.0;
    let mut a_panel = Panel::new(&on.panel, size, 0.001, 4);
    let mut b_panel = Panel::new(&off.panel, size, 0.001, 4);
    for i in 0..5000 {
        let input = PanelInput {
            speed: 0.2 * (i as f64 * 0.01).sin().abs(),
            ..input
        };
        let (ra, ka) = a_panel.sample(&input);
        let (rb, kb) = b_panel.sample(&input);
        assert_eq!((ra.map(f32::to_bits), ka), (rb.map(f32::to_bits), kb));
    }
}
