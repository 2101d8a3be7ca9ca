//! Set-point schedules: what a TIM4-style timer (§4.2) feeds the controller.
//!
//! The paper does not print its schedule. [`SetpointSchedule::paper`] is ours: six set-points
//! held 10 s each from a ball starting at rest in the panel centre, so each axis sees six
//! set-point changes (Table 4's averages have denominators of 6) in a 60 s run (Fig. 9 runs
//! past 55 s). Steps are 10-30 mm on each axis ("steps of a few centimetres", which give
//! Table 3's magnitudes with ISE in squared centimetres), all within 25 mm of the panel
//! centre, far from the 322 × 247 mm panel's rims.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// One piecewise-constant set-point, from `t_s` on, in millimetres (the paper's plots' unit).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Step {
    /// Time the set-point takes this value; each step no earlier than the one before.
    #[schemars(extend("x-unit" = "s"))]
    pub t_s: f64,
    /// Set-point x from the panel centre.
    #[schemars(extend("x-unit" = "mm"))]
    pub x_mm: f64,
    /// Set-point y from the panel centre.
    #[schemars(extend("x-unit" = "mm"))]
    pub y_mm: f64,
}

/// A set-point trajectory.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SetpointSchedule {
    /// Piecewise-constant steps; before the first step the set-point is the panel centre.
    Steps {
        /// The steps, in time order.
        steps: Vec<Step>,
    },
    /// A square wave: the set-point jumps between the corners of a rectangle centred on
    /// `centre_mm`, one corner every `period_s / 4`, counter-clockwise.
    Square {
        /// Time for the whole round of four corners.
        #[schemars(extend("x-unit" = "s", "exclusiveMinimum" = 0))]
        period_s: f64,
        /// Half the rectangle's size [x, y].
        #[schemars(extend("x-unit" = "mm"))]
        half_size_mm: [f64; 2],
        /// Centre of the rectangle [x, y] from the panel centre. Default [0, 0].
        #[serde(default)]
        #[schemars(extend("x-unit" = "mm"))]
        centre_mm: [f64; 2],
    },
    /// A circle traversed counter-clockwise, updated every `update_s` (TIM4's period).
    Circle {
        /// Time for one round.
        #[schemars(extend("x-unit" = "s", "exclusiveMinimum" = 0))]
        period_s: f64,
        /// Radius of the circle.
        #[schemars(extend("x-unit" = "mm"))]
        radius_mm: f64,
        /// Centre [x, y] from the panel centre. Default [0, 0].
        #[serde(default)]
        #[schemars(extend("x-unit" = "mm"))]
        centre_mm: [f64; 2],
        /// Time between set-point updates. Default 0.05: TIM4 at the control rate (§4.2).
        #[serde(default = "default_update_s")]
        #[schemars(extend("x-unit" = "s", "exclusiveMinimum" = 0))]
        update_s: f64,
    },
}

fn default_update_s() -> f64 {
    0.05
}

impl Default for SetpointSchedule {
    fn default() -> Self {
        Self::paper()
    }
}

impl SetpointSchedule {
    /// The shared schedule of the paper scenes (see the module comment).
    pub fn paper() -> Self {
        let pts = [
            (25.0, 20.0),
            (-5.0, -10.0),
            (20.0, 15.0),
            (-10.0, -15.0),
            (15.0, 10.0),
            (0.0, 0.0),
        ];
        SetpointSchedule::Steps {
            steps: pts
                .iter()
                .enumerate()
                .map(|(i, &(x, y))| Step {
                    t_s: 10.0 * i as f64,
                    x_mm: x,
                    y_mm: y,
                })
                .collect(),
        }
    }

    /// The set-point at time `t`, in metres.
    pub fn at(&self, t: f64) -> [f64; 2] {
        let mm = match self {
            SetpointSchedule::Steps { steps } => steps
                .iter()
                .rev()
                .find(|s| s.t_s <= t)
                .map_or([0.0, 0.0], |s| [s.x_mm, s.y_mm]),
            SetpointSchedule::Square {
                period_s,
                half_size_mm,
                centre_mm,
            } => {
                let quarter = ((t / period_s).rem_euclid(1.0) * 4.0).floor() as usize;
                let (sx, sy) = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)][quarter.min(3)];
                [
                    centre_mm[0] + sx * half_size_mm[0],
                    centre_mm[1] + sy * half_size_mm[1],
                ]
            }
            SetpointSchedule::Circle {
                period_s,
                radius_mm,
                centre_mm,
                update_s,
            } => {
                let held = (t / update_s).floor() * update_s;
                let phase = 2.0 * std::f64::consts::PI * held / period_s;
                [
                    centre_mm[0] + radius_mm * phase.cos(),
                    centre_mm[1] + radius_mm * phase.sin(),
                ]
            }
        };
        [mm[0] * 1e-3, mm[1] * 1e-3]
    }

    /// Checks the schedule's numbers; the error names the key and the expectation.
    pub fn validate(&self) -> Result<(), String> {
        let finite = |v: f64, key: &str| crate::check::finite(v, &format!("setpoints.{key}"));
        match self {
            SetpointSchedule::Steps { steps } => {
                if steps.is_empty() {
                    return Err("setpoints.steps must hold at least one step".into());
                }
                let mut last = f64::NEG_INFINITY;
                for (i, s) in steps.iter().enumerate() {
                    finite(s.t_s, &format!("steps[{i}].t_s"))?;
                    finite(s.x_mm, &format!("steps[{i}].x_mm"))?;
                    finite(s.y_mm, &format!("steps[{i}].y_mm"))?;
                    if s.t_s < last {
                        return Err(format!(
                            "setpoints.steps[{i}].t_s must not be earlier than the step before it, got {} after {last}",
                            s.t_s
                        ));
                    }
                    last = s.t_s;
                }
            }
            SetpointSchedule::Square {
                period_s,
                half_size_mm,
                centre_mm,
            } => {
                positive(*period_s, "period_s")?;
                for i in 0..2 {
                    finite(half_size_mm[i], &format!("half_size_mm[{i}]"))?;
                    finite(centre_mm[i], &format!("centre_mm[{i}]"))?;
                }
            }
            SetpointSchedule::Circle {
                period_s,
                radius_mm,
                centre_mm,
                update_s,
            } => {
                positive(*period_s, "period_s")?;
                positive(*update_s, "update_s")?;
                finite(*radius_mm, "radius_mm")?;
                for i in 0..2 {
                    finite(centre_mm[i], &format!("centre_mm[{i}]"))?;
                }
            }
        }
        Ok(())
    }

    /// Times at which the set-point changes on either axis, within `[0, duration]`, probing
    /// at the control period.
    pub fn change_times(&self, duration: f64, ts: f64) -> Vec<f64> {
        let mut out = Vec::new();
        let mut prev = [0.0, 0.0]; // the ball starts at the panel centre
        let periods = (duration / ts).round() as usize;
        for k in 0..periods {
            let t = k as f64 * ts;
            let sp = self.at(t);
            if sp != prev {
                out.push(t);
            }
            prev = sp;
        }
        out
    }
}

fn positive(v: f64, key: &str) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!(
            "setpoints.{key} must be a positive number, got {v}"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_schedule_changes_both_axes_six_times() {
        let s = SetpointSchedule::paper();
        assert_eq!(s.change_times(60.0, 0.05).len(), 6);
        let mut prev = [0.0, 0.0];
        for k in 0..6 {
            let sp = s.at(10.0 * k as f64 + 0.01);
            assert!(
                sp[0] != prev[0] && sp[1] != prev[1],
                "change {k} leaves an axis alone"
            );
            assert!(sp[0].abs() <= 0.161 - 0.08 && sp[1].abs() <= 0.1235 - 0.08);
            prev = sp;
        }
    }

    #[test]
    fn square_visits_four_corners() {
        let s = SetpointSchedule::Square {
            period_s: 8.0,
            half_size_mm: [30.0, 20.0],
            centre_mm: [0.0, 0.0],
        };
        assert_eq!(s.at(0.5), [0.030, 0.020]);
        assert_eq!(s.at(2.5), [-0.030, 0.020]);
        assert_eq!(s.at(4.5), [-0.030, -0.020]);
        assert_eq!(s.at(6.5), [0.030, -0.020]);
    }

    #[test]
    fn circle_radius() {
        let s = SetpointSchedule::Circle {
            period_s: 10.0,
            radius_mm: 50.0,
            centre_mm: [0.0, 0.0],
            update_s: 0.05,
        };
        for k in 0..100 {
            let p = s.at(0.137 * k as f64);
            assert!(((p[0] * p[0] + p[1] * p[1]).sqrt() - 0.05).abs() < 1e-12);
        }
    }
}
