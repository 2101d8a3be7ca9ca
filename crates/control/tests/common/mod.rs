//! The loop the integration tests drive: the paper's double integrator at T_s = 50 ms with its
//! x and y gains, the paper's panel, filters and PWM, a fixed Kalman gain, and the ball seen at
//! rest for a period.

#![allow(dead_code)] // each test file uses its own part

use ballplate_control::*;

/// The paper's model (eq. 13-14, Euler form) at T_s = 50 ms.
pub fn model() -> DiscreteModel {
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

/// Everything of the loop but its law, with `constraints`.
pub fn settings(constraints: Constraints) -> LoopSettings {
    LoopSettings {
        model: model(),
        calibration: PanelCalibration::paper(),
        filters: FilterConfig::paper(),
        kalman: KalmanConfig {
            l: [[0.5, 0.0], [2.0, 0.0], [0.0, 0.5], [0.0, 2.0]],
        },
        constraints,
        pwm: PwmScaling::PAPER,
        supervision: Supervision {
            level_after_unseen_periods: 10,
            dead_axis_after_periods: 5,
        },
    }
}

/// The same loop for a preset's gains, with the paper's limits.
pub fn config(controller: ControllerGains) -> LoopConfig {
    let s = settings(Constraints::paper());
    LoopConfig {
        model: s.model,
        calibration: s.calibration,
        filters: s.filters,
        kalman: s.kalman,
        controller,
        constraints: s.constraints,
        pwm: s.pwm,
        supervision: s.supervision,
    }
}

/// A period of 50 samples of the ball at rest at `pos` (m), in the paper's ADC counts.
pub fn seen(pos: [f32; 2]) -> [[f32; 2]; 50] {
    let cal = PanelCalibration::paper();
    let c = [0, 1].map(|a| cal.count_at_centre[a] + pos[a] / cal.metres_per_count[a]);
    [c; 50]
}
