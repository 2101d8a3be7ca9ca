//! A ball never seen keeps the plate level. (That no sensor input, however broken, makes the
//! tick panic or leave its limits is the property of `tick_properties.rs`.)

use ballplate_control::*;

fn model() -> DiscreteModel {
    let ts = 0.05;
    let (cx, cy) = (1.0189, 1.2453);
    DiscreteModel {
        a: [
            [1.0, ts, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, ts],
            [0.0, 0.0, 0.0, 1.0],
        ],
        b: [
            [ts * ts * cx / 2.0, 0.0],
            [ts * cx, 0.0],
            [0.0, ts * ts * cy / 2.0],
            [0.0, ts * cy],
        ],
        c: [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]],
        ts,
    }
}

fn config(controller: ControllerGains) -> LoopConfig {
    LoopConfig {
        model: model(),
        calibration: PanelCalibration::paper(),
        filters: FilterConfig::paper(),
        kalman: KalmanConfig {
            l: [[0.5, 0.0], [2.0, 0.0], [0.0, 0.5], [0.0, 2.0]],
        },
        controller,
        constraints: Constraints::paper(),
        pwm: PwmScaling::PAPER,
        supervision: Supervision {
            level_after_unseen_periods: 10,
            dead_axis_after_periods: 5,
        },
    }
}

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
