//! Property test of the shared tick: whatever the panel reads and whatever set-point arrives,
//! every controller the tick supports keeps u finite, inside ±u_max, inside the Δu limits when
//! a rate limit is configured, and the compare values inside the PWM pulse range.
//!
//! The seed and the case count are fixed, so CI runs the same cases every time; nothing is
//! persisted (a failure prints its shrunk input, which then goes below as a regression case).

use std::sync::LazyLock;

use ballplate_control::filters::SAMPLES_MAX;
use ballplate_control::*;
use ballplate_design::{DesignOptions, MpcForm, Preset, design};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// Cases per run of the property; each case is a sequence of up to `TICKS_MAX` periods.
const CASES: u32 = 512;
const TICKS_MAX: usize = 60;
const SEED: u64 = 10;
/// Slack for the f32 sum u(k−1) + Δu against the limits.
const EPS: f32 = 1e-6;

fn proptest_config() -> Config {
    Config {
        cases: CASES,
        rng_seed: RngSeed::Fixed(SEED),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Every preset (PID family, LQR, MPC reduced), the three MPC presets in the literal form, and
/// the open loop: the controllers the tick supports, with the gains the twin and firmware use.
static LOOPS: LazyLock<Vec<(String, LoopConfig)>> = LazyLock::new(|| {
    let mut out = Vec::new();
    for preset in Preset::ALL {
        let d = design(preset, &DesignOptions::default()).expect("the paper's presets design");
        out.push((preset.name().to_string(), d.to_loop_config()));
    }
    for preset in [Preset::Mpc1, Preset::Mpc2, Preset::Mpc3] {
        let options = DesignOptions {
            mpc_form: MpcForm::Literal,
            ..DesignOptions::default()
        };
        let d = design(preset, &options).expect("the literal MPC forms design");
        out.push((format!("{}-literal", preset.name()), d.to_loop_config()));
    }
    let mut open = out[0].1;
    open.controller = ControllerGains::OpenLoop;
    out.push(("open-loop".to_string(), open));
    out
});

/// A count no panel returns, or one at an edge of the range.
fn bad_count() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(f32::MIN_POSITIVE),
        Just(4095.0),
        Just(4096.0),
        Just(f32::MAX),
        Just(f32::MIN),
        -1e30f32..0.0,
        4095.0f32..1e30,
        any::<f32>(),
    ]
}

/// Any count: mostly in the ADC's range, often bad.
fn count() -> impl Strategy<Value = f32> {
    prop_oneof![3 => 0.0f32..4095.0, 1 => bad_count()]
}

/// One period of raw samples [x, y], sometimes longer than the filters take.
fn period() -> impl Strategy<Value = Vec<[f32; 2]>> {
    let len = 0..SAMPLES_MAX + 40;
    prop_oneof![
        // Garbage of any length, the empty period included.
        prop::collection::vec([count(), count()], len.clone()),
        // Nothing but bad readings.
        prop::collection::vec([bad_count(), bad_count()], len.clone()),
        // A ball resting somewhere, read with noise and with bad samples mixed in, so the
        // controllers act on an estimate and not only on "nothing seen".
        (
            (200.0f32..3900.0, 200.0f32..3900.0),
            prop::collection::vec(
                prop_oneof![4 => (-5.0f32..5.0, -5.0f32..5.0).prop_map(Some), 1 => Just(None)],
                len,
            ),
            bad_count(),
        )
            .prop_map(|((cx, cy), noise, bad)| {
                noise
                    .into_iter()
                    .map(|n| n.map_or([bad, bad], |(dx, dy)| [cx + dx, cy + dy]))
                    .collect()
            }),
    ]
}

/// A set-point in m: on the plate, off it, or not a number at all.
fn setpoint() -> impl Strategy<Value = [f32; 2]> {
    let v = prop_oneof![
        4 => -0.15f32..0.15,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => -1e30f32..1e30,
    ];
    [v.clone(), v]
}

/// Servo-arm angles for the open loop, in rad, any value at all.
fn manual_input() -> impl Strategy<Value = Option<[f32; 2]>> {
    prop::option::weighted(0.1, [any::<f32>(), any::<f32>()])
}

/// The paper's constraints (no rate limit) or the same with a Δu limit of `rate_deg` per period.
fn constraints(rate_deg: Option<f32>) -> Constraints {
    let mut c = Constraints::paper();
    if let Some(r) = rate_deg {
        let r = r.to_radians();
        c.du_min = [-r, -r];
        c.du_max = [r, r];
    }
    c
}

/// One period: its raw samples, the set-point, and a new open-loop input if any.
type Step = (Vec<[f32; 2]>, [f32; 2], Option<[f32; 2]>);

/// Runs the sequence and checks every tick; the first broken property is the error.
fn check(
    loop_index: usize,
    gains: (f32, f32),
    median: bool,
    rate_deg: Option<f32>,
    steps: &[Step],
) -> Result<(), TestCaseError> {
    let (name, base) = &LOOPS[loop_index % LOOPS.len()];
    let mut cfg = scaled(*base, gains.0, gains.1);
    cfg.constraints = constraints(rate_deg);
    if median {
        cfg.filters.averaging = Averaging::Median;
    }
    let c = cfg.constraints;
    let pwm = cfg.pwm;
    let mut lp = ControlLoop::new(cfg);
    let mut u_prev = [0.0f32; 2];
    for (k, (raw, sp, manual)) in steps.iter().enumerate() {
        if let Some(m) = manual {
            lp.set_manual_input(*m);
        }
        let out = lp.tick(raw, *sp);
        for n in 0..2 {
            let u = out.u[n];
            prop_assert!(u.is_finite(), "{name} tick {k}: u = {:?}", out.u);
            prop_assert!(
                u >= c.u_min[n] - EPS && u <= c.u_max[n] + EPS,
                "{name} tick {k}: u = {:?} outside ±u_max",
                out.u
            );
            let du = u - u_prev[n];
            prop_assert!(
                du >= c.du_min[n] - EPS && du <= c.du_max[n] + EPS,
                "{name} tick {k}: Δu = {du} outside the rate limit (u {:?} after {u_prev:?})",
                out.u
            );
            prop_assert!(
                out.compare[n] >= pwm.min_ticks[n] && out.compare[n] <= pwm.max_ticks[n],
                "{name} tick {k}: compare {:?} outside the pulse range",
                out.compare
            );
            if let Some(p) = out.filtered.position[n] {
                prop_assert!(p.is_finite(), "{name} tick {k}: filtered {p}");
            }
        }
        if let Some(x) = out.estimate {
            prop_assert!(x.iter().all(|v| v.is_finite()), "{name} tick {k}: {x:?}");
        }
        u_prev = out.u;
    }
    Ok(())
}

proptest! {
    #![proptest_config(proptest_config())]

    #[test]
    fn any_panel_input_keeps_every_controller_inside_its_limits(
        loop_index in 0..64usize,
        median in any::<bool>(),
        rate_deg in prop::option::of(0.1f32..5.0),
        steps in prop::collection::vec((period(), setpoint(), manual_input()), 1..TICKS_MAX),
    ) {
        check(loop_index, (1.0, 1.0), median, rate_deg, &steps)?;
    }

    #[test]
    fn broken_gains_still_keep_every_controller_inside_its_limits(
        loop_index in 0..64usize,
        gains in (factor(), factor()),
        rate_deg in prop::option::of(0.1f32..5.0),
        steps in prop::collection::vec((period(), setpoint(), manual_input()), 1..TICKS_MAX),
    ) {
        check(loop_index, gains, false, rate_deg, &steps)?;
    }
}

/// Gains and Kalman gain scaled by `g` and `l`: a configuration the wire decoder accepts but
/// no design gives (huge, negative or non-finite), which must still not break the limits.
fn scaled(mut cfg: LoopConfig, g: f32, l: f32) -> LoopConfig {
    let scale = |m: &mut [f32]| m.iter_mut().for_each(|v| *v *= g);
    match &mut cfg.controller {
        ControllerGains::Pid(p) => p.axes.iter_mut().for_each(|a| a.k *= g),
        ControllerGains::StateFeedback(k) => k.k.iter_mut().for_each(|r| scale(r)),
        ControllerGains::Mpc(MpcLaw::Reduced(m)) => {
            m.k_sp.iter_mut().for_each(|r| scale(r));
            m.k_x.iter_mut().for_each(|r| scale(r));
            m.k_v.iter_mut().for_each(|r| scale(r));
        }
        ControllerGains::Mpc(MpcLaw::Literal(m)) => m.k_nu.iter_mut().for_each(|r| scale(r)),
        ControllerGains::OpenLoop => {}
    }
    cfg.kalman
        .l
        .iter_mut()
        .for_each(|r| r.iter_mut().for_each(|v| *v *= l));
    cfg
}

fn factor() -> impl Strategy<Value = f32> {
    prop_oneof![
        2 => Just(1.0f32),
        1 => prop::sample::select(vec![
            0.0,
            -1.0,
            1e10,
            1e38,
            f32::MAX,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ]),
        1 => -1e6f32..1e6,
    ]
}

/// Every controller is reached by the property's `loop_index`, and each one really moves the
/// plate on a ball it sees (or the property would only ever test "hold level").
#[test]
fn every_controller_is_covered_and_acts() {
    assert_eq!(LOOPS.len(), 14);
    for (name, cfg) in LOOPS.iter() {
        let mut lp = ControlLoop::new(*cfg);
        lp.set_manual_input([0.05, -0.05]);
        let mut moved = false;
        for _ in 0..20 {
            // A ball resting 60 mm off centre on x, the set-point at the centre.
            let out = lp.tick(&[[2048.0 + 763.0, 2048.0]; 50], [0.0, 0.0]);
            moved |= out.u != [0.0, 0.0];
        }
        assert!(moved, "{name} never moved the plate");
    }
}

/// Found by the property: a Kalman gain that overflows (×−139462 on P) restarts the filter
/// mid-run; the tick then levelled the plate in one step, past a 0.1° rate limit. It now
/// levels from u(k−1) within the Δu limits.
#[test]
fn a_kalman_restart_levels_the_plate_within_the_rate_limit() {
    let mut steps: Vec<Step> = vec![
        (vec![[3459.6062, 4035.1436]], [0.0, 0.0], None),
        (vec![[0.0, 4013.9214]], [0.0, 0.0], None),
    ];
    steps.extend(std::iter::repeat_n((vec![], [0.0, 0.0], None), 7));
    check(0, (1.0, -139462.39), false, Some(0.1), &steps).unwrap();
}
