//! The law interface (`ballplate_control::law`): the loop calls a law with the period's
//! estimate, set-point and u(k−1), projects and scales what it answers, tells it what was
//! sent, resets it with the loop, and treats a NaN answer as no move — the same loop for a
//! user's law as for the presets.

mod common;

use ballplate_control::*;
use common::*;

/// A law that answers a fixed target and records what the loop told it.
#[derive(Clone, Copy, Debug, Default)]
struct Probe {
    target: [f32; 2],
    calls: u32,
    last_inputs: Option<([f32; 4], [f32; 2], [f32; 2])>,
    applied: Option<Applied>,
    resets: u32,
    axis_resets: [u32; 2],
}

impl ControlLaw for Probe {
    fn control(&mut self, i: &LawInputs<'_>) -> Option<Action> {
        let x = i.estimate?;
        self.calls += 1;
        self.last_inputs = Some((x, i.setpoint, i.u_prev));
        Some(Action::Target(self.target))
    }
    fn applied(&mut self, a: &Applied) {
        self.applied = Some(*a);
    }
    fn reset(&mut self) {
        self.resets += 1;
    }
    fn reset_axis(&mut self, axis: usize) {
        self.axis_resets[axis] += 1;
    }
}

fn probe(target: [f32; 2], constraints: Constraints) -> ControlLoop<Probe> {
    ControlLoop::with_law(
        settings(constraints),
        Probe {
            target,
            ..Probe::default()
        },
    )
}

#[test]
fn the_law_acts_only_with_an_estimate_and_sees_the_period() {
    let mut lp = probe([0.05, -0.05], Constraints::paper());
    // Nothing seen yet: the law is not asked, the plate stays level.
    let out = lp.tick(&[[0.0; 2]; 50], [0.01, 0.02]);
    assert_eq!((lp.law().calls, out.u), (0, [0.0, 0.0]));
    // Seen: asked with the estimate, the set-point and u(k−1), and its target goes out.
    let out = lp.tick(&seen([0.03, -0.02]), [0.01, f32::NAN]);
    let (x, sp, u_prev) = lp.law().last_inputs.unwrap();
    assert!(
        (x[0] - 0.03).abs() < 1e-3 && (x[2] + 0.02).abs() < 1e-3,
        "{x:?}"
    );
    assert_eq!(sp, [0.01, 0.0], "a non-finite set-point arrives as 0");
    assert_eq!(u_prev, [0.0, 0.0]);
    assert_eq!(out.u, [0.05, -0.05]);
    assert_eq!(
        out.compare,
        pwm::compare_values([0.05, -0.05], &PwmScaling::PAPER)
    );
    let a = lp.law().applied.unwrap();
    assert_eq!((a.u, a.compare), (out.u, out.compare));
    assert!(!a.limited(0) && !a.limited(1));
    // The next period sees that u as u(k−1).
    lp.tick(&seen([0.03, -0.02]), [0.0, 0.0]);
    assert_eq!(lp.law().last_inputs.unwrap().2, [0.05, -0.05]);
}

#[test]
fn the_loop_tells_the_law_where_it_clipped() {
    let limits = Constraints {
        du_min: [-0.02; 2],
        du_max: [0.02; 2],
        ..Constraints::paper()
    };
    // x asks beyond the Δu limit, y within it.
    let mut lp = probe([0.3, 0.01], limits);
    lp.tick(&seen([0.0, 0.0]), [0.0, 0.0]);
    let a = lp.law().applied.unwrap();
    assert_eq!(a.u, [0.02, 0.01]);
    assert!(a.limited(0) && !a.limited(1), "{a:?}");
    // Beyond u_max: clipped to it, and the timer's clamp on x at 1300 ticks counts too.
    let mut lp = probe([1.0, -0.01], Constraints::paper());
    lp.tick(&seen([0.0, 0.0]), [0.0, 0.0]);
    let a = lp.law().applied.unwrap();
    assert_eq!(a.u[0], 20f32.to_radians());
    assert!(
        a.limited(0) && a.timer_saturated[0] && !a.limited(1),
        "{a:?}"
    );
}

#[test]
fn a_non_finite_answer_holds_the_servo_and_the_timer_never_sees_it() {
    let mut lp = probe([0.04, -0.04], Constraints::paper());
    let first = lp.tick(&seen([0.0, 0.0]), [0.0, 0.0]);
    lp.law_mut().target = [f32::NAN, f32::INFINITY];
    for _ in 0..5 {
        let out = lp.tick(&seen([0.0, 0.0]), [0.0, 0.0]);
        assert_eq!(out.u, first.u, "a NaN moved the servo");
        assert_eq!(out.compare, first.compare);
        assert!(lp.law().applied.unwrap().limited(0));
    }
}

#[test]
fn a_lost_ball_resets_the_law_and_a_dead_axis_resets_its_axis() {
    let mut lp = probe([0.02, 0.02], Constraints::paper());
    lp.tick(&seen([0.0, 0.0]), [0.0, 0.0]);
    assert_eq!(lp.law().resets, 0);
    // x silent while y reads, for the 5 periods of the rule: x reset each dead period.
    let mut dead_x = seen([0.0, 0.01]);
    for s in dead_x.iter_mut() {
        s[0] = 0.0;
    }
    let mut out = lp.tick(&dead_x, [0.0, 0.0]);
    for _ in 0..5 {
        out = lp.tick(&dead_x, [0.0, 0.0]);
    }
    assert!(out.flags.dead_axis[0]);
    assert_eq!(
        out.u,
        [0.0, 0.02],
        "the dead axis is levelled, the other kept"
    );
    assert!(lp.law().axis_resets[0] >= 1 && lp.law().axis_resets[1] == 0);
    assert!(lp.law().applied.unwrap().levelled[0]);
    assert!(lp.law().applied.unwrap().limited(0));
    // Nothing at all for more than 10 periods: the ball is lost, the law reset with the loop.
    for _ in 0..12 {
        out = lp.tick(&[[0.0; 2]; 50], [0.0, 0.0]);
    }
    assert!(out.flags.ball_lost);
    assert!(lp.law().resets >= 1);
    assert_eq!(out.u, [0.0, 0.0]);
    // The board's reset: the law's reset too.
    let before = lp.law().resets;
    Controller::reset(&mut lp);
    assert_eq!(lp.law().resets, before + 1);
}

#[test]
fn the_presets_are_laws_of_the_same_loop() {
    // An LQR as a law of its own gives the preset's ticks bit for bit.
    let k = [[2.4966, 2.2137, 0.0, 0.0], [0.0, 0.0, 2.4813, 1.9963]];
    let s = settings(Constraints::paper());
    let config = LoopConfig {
        model: s.model,
        calibration: s.calibration,
        filters: s.filters,
        kalman: s.kalman,
        controller: ControllerGains::StateFeedback(StateFeedbackGains { k }),
        constraints: s.constraints,
        pwm: s.pwm,
        supervision: s.supervision,
    };
    assert_eq!(config.settings(), s);
    let mut preset = ControlLoop::new(config);
    let mut own = ControlLoop::with_law(
        s,
        controllers::state_feedback::StateFeedback::new(StateFeedbackGains { k }),
    );
    for k in 0..40 {
        let pos = [0.03 - 0.001 * k as f32, -0.02 + 0.0005 * k as f32];
        let (a, b) = (
            preset.tick(&seen(pos), [0.01, 0.0]),
            own.tick(&seen(pos), [0.01, 0.0]),
        );
        assert_eq!(a, b, "period {k}");
    }
}
