//! A ball never seen keeps the plate level. (That no sensor input, however broken, makes the
//! tick panic or leave its limits is the property of `tick_properties.rs`.)

mod common;

use ballplate_control::*;
use common::*;

fn controllers() -> Vec<ControllerGains> {
    let mut literal = MpcLiteral {
        n: 3,
        a_tilde: [[0.0; 4]; STATE_ROWS_MAX],
        v: [[0.0; 4]; STATE_ROWS_MAX],
        k_nu: [[0.0; OUTPUT_ROWS_MAX]; 2],
    };
    literal.k_nu[0][0] = 1.0;
    literal.k_nu[1][1] = 1.0;
    literal.a_tilde[0] = [1.0, 0.05, 0.0, 0.0];
    vec![
        ControllerGains::Pid(PidGains {
            axes: [PidAxis {
                k: 0.09,
                ti: 1.5,
                td: 0.6,
            }; 2],
            derivative: PidDerivative::Estimate,
            integral: PidIntegral::ConditionalIntegration,
        }),
        ControllerGains::StateFeedback(StateFeedbackGains {
            k: [[2.4966, 2.2137, 0.0, 0.0], [0.0, 0.0, 2.4813, 1.9963]],
        }),
        ControllerGains::Mpc(MpcLaw::Reduced(MpcReduced {
            k_sp: [[1.0, 0.0], [0.0, 1.0]],
            k_x: [[1.0, 0.5, 0.0, 0.0], [0.0, 0.0, 1.0, 0.5]],
            k_v: [[0.2, 0.1, 0.0, 0.0], [0.0, 0.0, 0.2, 0.1]],
        })),
        ControllerGains::Mpc(MpcLaw::Literal(literal)),
        ControllerGains::OpenLoop,
    ]
}

#[test]
fn no_ball_ever_seen_keeps_the_plate_level() {
    for gains in controllers().into_iter().take(4) {
        let mut lp = ControlLoop::new(config(gains));
        for _ in 0..10 {
            let out = lp.tick(&[[f32::NAN, 0.0]; 50], [0.05, 0.05]);
            assert_eq!(out.u, [0.0, 0.0]);
            assert_eq!(out.compare, [1150, 1100]);
            assert_eq!(out.estimate, None);
        }
    }
}

/// Ticks with the ball held 30 mm off the set-point, so that every controller tilts the plate.
fn tilted(lp: &mut ControlLoop) -> TickOutput {
    let mut out = lp.tick(&seen([0.03, -0.02]), [0.0, 0.0]);
    for _ in 0..20 {
        out = lp.tick(&seen([0.03, -0.02]), [0.0, 0.0]);
    }
    out
}

#[test]
fn a_ball_unseen_for_the_stated_periods_levels_the_plate_then_is_found_again() {
    let rate_limited = Constraints {
        du_min: [-0.01; 2],
        du_max: [0.01; 2],
        ..Constraints::paper()
    };
    for gains in controllers().into_iter().take(4) {
        let mut lp = ControlLoop::new(LoopConfig {
            constraints: rate_limited,
            ..config(gains)
        });
        let before = tilted(&mut lp);
        assert!(
            before.u[0].abs() > 0.005,
            "{gains:?} did not tilt: {:?}",
            before.u
        );
        assert!(!before.flags.ball_lost);
        // 10 periods of nothing: the paper's hold keeps acting on the last reading ...
        let mut u_prev = before.u;
        for _ in 0..10 {
            let out = lp.tick(&[[0.0; 2]; 50], [0.0, 0.0]);
            assert!(!out.flags.ball_lost);
            assert!(out.estimate.is_some());
            u_prev = out.u;
        }
        // ... the 11th restarts the loop and levels the plate, within the Δu limit.
        let mut levelled = false;
        for _ in 0..40 {
            let out = lp.tick(&[[0.0; 2]; 50], [0.0, 0.0]);
            assert!(out.flags.ball_lost);
            assert_eq!(out.estimate, None);
            assert_eq!(out.filtered.position, [None, None]);
            for (u, prev) in out.u.into_iter().zip(u_prev) {
                assert!((u - prev).abs() <= 0.01 + 1e-6);
                assert!(u.abs() <= prev.abs() + 1e-6, "moved away from level");
            }
            u_prev = out.u;
            levelled = out.u == [0.0, 0.0];
        }
        assert!(levelled, "{gains:?} still tilted at {u_prev:?}");
        // Seen again: the estimate starts afresh at the new position.
        let out = lp.tick(&seen([-0.01, 0.01]), [0.0, 0.0]);
        assert!(!out.flags.ball_lost);
        let x = out.estimate.expect("the ball is found again");
        assert!(
            (x[0] + 0.01).abs() < 1e-3 && (x[2] - 0.01).abs() < 1e-3,
            "{x:?}"
        );
    }
}

#[test]
fn an_axis_silent_while_the_other_reads_is_flagged_levelled_and_cleared() {
    // PID, LQR and the reduced MPC law (the literal test law above drives x only).
    for gains in controllers().into_iter().take(3) {
        let mut lp = ControlLoop::new(config(gains));
        let before = tilted(&mut lp);
        let mut dead_x = seen([0.03, -0.02]);
        for s in dead_x.iter_mut() {
            s[0] = 0.0;
        }
        let flags: Vec<[bool; 2]> = (0..8)
            .map(|_| lp.tick(&dead_x, [0.0, 0.0]).flags.dead_axis)
            .collect();
        // Flagged at the 5th silent period (0.25 s at 50 ms), never the y axis.
        assert_eq!(flags[..4], [[false, false]; 4]);
        assert_eq!(flags[4..], [[true, false]; 4]);
        let out = lp.tick(&dead_x, [0.0, 0.0]);
        assert_eq!(out.u[0], 0.0, "{gains:?}: the dead x axis is not levelled");
        assert!(
            out.u[1].abs() > 0.0,
            "{gains:?}: y stopped being controlled"
        );
        assert_eq!(out.filtered.no_touch_axis, [50, 0]);
        assert!(before.flags.dead_axis == [false; 2]);
        let out = lp.tick(&seen([0.03, -0.02]), [0.0, 0.0]);
        assert_eq!(out.flags.dead_axis, [false, false]);
    }
}
