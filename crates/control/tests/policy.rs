//! The policy law (`controllers::policy`): a linear network is a state feedback, the loop's
//! two halves are its tick, the integral winds back where the loop limited, and a network
//! that does not fit is refused.

mod common;

use ballplate_control::controllers::policy::*;
use ballplate_control::controllers::state_feedback::StateFeedback;
use ballplate_control::*;
use common::*;

/// LQR3's gain of the paper (eq. 42).
const K: [[f32; 4]; 2] = [[3.61, 2.66, 0.0, 0.0], [0.0, 0.0, 3.61, 2.66]];

/// The linear network whose output, times u_max, is −K (x − x_sp).
fn linear_lqr(u_max: f32) -> Mlp {
    Mlp::state_feedback(&K, [u_max; 2]).unwrap()
}

/// A ball rolling across the panel and back, as 50-sample periods.
fn path(k: usize) -> [[f32; 2]; 50] {
    let t = k as f32 * 0.05;
    seen([0.06 * (0.7 * t).sin(), -0.04 * (0.5 * t).cos()])
}

#[test]
fn a_linear_policy_is_the_state_feedback_it_encodes() {
    let constraints = Constraints::paper();
    let u_max = constraints.u_max[0];
    let mut policy =
        ControlLoop::with_law(settings(constraints), PolicyLaw::new(linear_lqr(u_max)));
    let gains = StateFeedbackGains { k: K };
    let mut lqr = ControlLoop::with_law(settings(constraints), StateFeedback::new(gains));
    let mut clipped = 0;
    for k in 0..400 {
        let sp = if k < 200 { [0.02, -0.01] } else { [-0.12, 0.1] };
        let a = policy.tick(&path(k), sp);
        let b = lqr.tick(&path(k), sp);
        // The same product in another order and scaling: f32 rounding of numbers of order
        // u_max = 0.35 rad, so a few ulps of it.
        for n in 0..2 {
            assert!(
                (a.u[n] - b.u[n]).abs() <= 1e-6,
                "k {k}: {:?} against {:?}",
                a.u,
                b.u
            );
        }
        clipped += usize::from(b.u[0].abs() >= u_max);
    }
    // The comparison covered the clip at the limits too.
    assert!(clipped > 0);
}

#[test]
fn tick_with_the_laws_own_call_is_the_tick() {
    let constraints = Constraints::paper();
    let net = linear_lqr(constraints.u_max[0]);
    let mut whole = ControlLoop::with_law(settings(constraints), PolicyLaw::new(net));
    let mut with = whole;
    for k in 0..120 {
        let raw = if (40..50).contains(&k) {
            [[0.0; 2]; 50]
        } else {
            path(k)
        };
        let a = whole.tick(&raw, [0.01, 0.0]);
        let b = with.tick_with(&raw, [0.01, 0.0], |law, i| law.control(i));
        assert_eq!(a, b, "period {k}");
    }
}

#[test]
fn the_observation_is_the_documented_scaling() {
    let constraints = Constraints::paper();
    let mut lp = ControlLoop::with_law(settings(constraints), PolicyObserver::default());
    lp.tick(&seen([0.03, -0.02]), [0.0, 0.0]);
    let mut seen_here = None;
    let out = lp.tick_with(&seen([0.03, -0.02]), [0.01, 0.0], |law, i| {
        seen_here = law.observe(i);
        None
    });
    let x = out.estimate.unwrap();
    let obs = seen_here.unwrap();
    assert_eq!(obs[0], x[0] / POSITION_SCALE_M);
    assert_eq!(obs[3], x[3] / VELOCITY_SCALE_M_S);
    assert_eq!(obs[4], (x[0] - 0.01) / ERROR_SCALE_M);
    // One period's integral, e · T_s: the observer alone never observes in a plain tick
    // (its `control` only levels), so the first tick added nothing.
    let expected = (x[0] - 0.01) * 0.05 / INTEGRAL_CLIP_M_S;
    assert!(
        (obs[6] - expected).abs() < 0.05 * expected,
        "{} against {expected}",
        obs[6]
    );
    assert_eq!(obs[8..], [0.0, 0.0]);
}

#[test]
fn the_integral_is_clipped_and_winds_back_where_the_output_saturates() {
    // A network asking for 5 × u_max on x and nothing on y: x's action is clipped every
    // period, so x's error must not integrate; y's does, up to the clip.
    let constraints = Constraints::paper();
    let mut net = Mlp::empty();
    net.push_layer(
        2,
        OBSERVATION_LEN,
        |_, _| 0.0,
        |r| if r == 0 { 5.0 } else { 0.0 },
        Activation::Linear,
    )
    .unwrap();
    let mut lp =
        ControlLoop::with_law(settings(constraints), PolicyLaw::new(net.finish().unwrap()));
    let mut out = lp.tick(&seen([0.05, 0.05]), [0.0, 0.0]);
    for _ in 0..20 {
        out = lp.tick(&seen([0.05, 0.05]), [0.0, 0.0]);
    }
    assert_eq!(out.u[0], constraints.u_max[0]);
    let i = lp.law().observer().integral();
    assert_eq!(i[0], 0.0);
    // 20 periods of ~50 mm · 50 ms = 0.05 m·s: at the clip.
    assert!(
        (i[1] - INTEGRAL_CLIP_M_S).abs() < 0.01 * INTEGRAL_CLIP_M_S,
        "{i:?}"
    );
    // The ball lost: the law's memory starts again with the loop's.
    for _ in 0..20 {
        lp.tick(&[[0.0; 2]; 50], [0.0, 0.0]);
    }
    assert_eq!(lp.law().observer().integral(), [0.0, 0.0]);
}

#[test]
fn networks_that_do_not_fit_are_refused() {
    let mut net = Mlp::empty();
    assert_eq!(
        net.push_layer(4, 9, |_, _| 0.0, |_| 0.0, Activation::Tanh),
        Err(PolicyError::Shape {
            layer: 0,
            rows: 4,
            cols: 9,
            expected_cols: OBSERVATION_LEN
        })
    );
    assert_eq!(
        net.push_layer(
            WIDTH_MAX + 1,
            OBSERVATION_LEN,
            |_, _| 0.0,
            |_| 0.0,
            Activation::Tanh
        ),
        Err(PolicyError::Shape {
            layer: 0,
            rows: WIDTH_MAX + 1,
            cols: OBSERVATION_LEN,
            expected_cols: OBSERVATION_LEN
        })
    );
    assert_eq!(
        net.push_layer(
            3,
            OBSERVATION_LEN,
            |r, _| if r == 2 { f32::NAN } else { 0.0 },
            |_| 0.0,
            Activation::Tanh
        ),
        Err(PolicyError::NotFinite { layer: 0 })
    );
    net.push_layer(3, OBSERVATION_LEN, |_, _| 0.1, |_| 0.0, Activation::Tanh)
        .unwrap();
    assert_eq!(net.finish().err(), Some(PolicyError::Outputs(3)));
    assert_eq!(
        Mlp::empty().finish().err(),
        Some(PolicyError::LayerCount(0))
    );
    net.push_layer(2, 3, |_, _| 0.1, |_| 0.0, Activation::Linear)
        .unwrap();
    let net = net.finish().unwrap();
    // tanh through libm: 3 units of tanh(0.1 · Σ obs), then 0.1 · their sum.
    let obs = [1.0f32; OBSERVATION_LEN];
    let h = libm::tanhf(0.1 * 10.0);
    let y = net.forward(&obs);
    assert!((y[0] - 0.3 * h).abs() < 1e-6 && y[0] == y[1], "{y:?}");
}

#[test]
fn the_wire_carries_the_network_bit_for_bit_and_refuses_what_does_not_fit() {
    let mut net = Mlp::empty();
    let w = |r: usize, c: usize| ((r * 7 + c * 3) % 11) as f32 * 0.037 - 0.2;
    net.push_layer(
        WIDTH_MAX,
        OBSERVATION_LEN,
        w,
        |r| r as f32 * 0.01,
        Activation::Tanh,
    )
    .unwrap();
    net.push_layer(2, WIDTH_MAX, w, |_| -0.05, Activation::Linear)
        .unwrap();
    let net = net.finish().unwrap();
    let mut words = [0u32; POLICY_WORDS_MAX];
    let n = net.to_words(&mut words).unwrap();
    let back = Mlp::from_words(&words[..n]).unwrap();
    let obs = [0.3f32, -1.2, 0.7, 0.1, -0.4, 2.0, 0.5, -0.5, 0.2, -0.9];
    assert_eq!(
        net.forward(&obs).map(f32::to_bits),
        back.forward(&obs).map(f32::to_bits)
    );
    // One word short, one too many, a NaN weight, a bad activation: refused.
    assert!(Mlp::from_words(&words[..n - 1]).is_none());
    assert!(Mlp::from_words(&words[..n + 1]).is_none());
    let mut bad = words;
    bad[5] = f32::NAN.to_bits();
    assert!(Mlp::from_words(&bad[..n]).is_none());
    let mut bad = words;
    bad[3] = 7;
    assert!(Mlp::from_words(&bad[..n]).is_none());
    assert!(net.to_words(&mut [0u32; 10]).is_none());
}
