//! One `[[faults]]` entry of a scene, and its checks. A key that does not apply to the kind is
//! refused by name, as `[controller]` refuses a key its preset does not use.

use super::FaultKind;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A fault: what fails, when, for how long, and how badly.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// What fails: on the panel `panel_dead_axis` (one axis reads 0), `panel_nan_storm`
    /// (readings NaN), `panel_dropout_burst` (no touch), `panel_stuck` (the reading freezes),
    /// `panel_jumps` (false readings `size_mm` off), `panel_drift` (an offset growing at
    /// `rate_mm_s`); on the servos `servo_stuck`, `servo_slowed` (rated speed × `factor`),
    /// `servo_deadband` (`deadband_us` more dead band), `servo_lost_frames` (PWM frames do not
    /// arrive); on the ball `ball_push` (`impulse_ns`), `ball_lift` (held `height_mm` above
    /// the plate for `duration_s`, then dropped); on the controller `controller_overrun` (the
    /// tick's output reaches the timer `periods` late) and `controller_reset` (the loop's state
    /// starts again).
    #[schemars(extend("enum" = ["panel_dead_axis", "panel_nan_storm", "panel_dropout_burst", "panel_stuck", "panel_jumps", "panel_drift", "servo_stuck", "servo_slowed", "servo_deadband", "servo_lost_frames", "ball_push", "ball_lift", "controller_overrun", "controller_reset"]))]
    pub kind: String,
    /// When the fault starts, within the run. Servo, ball and controller faults act from the
    /// first control period that starts at or after it; panel faults from the first sample.
    #[schemars(extend("x-unit" = "s", "minimum" = 0))]
    pub t_s: f64,
    /// How long it lasts: more than 0, except for the instant kinds `ball_push` and
    /// `controller_reset`, whose duration is 0. Default 0.
    #[serde(default)]
    #[schemars(extend("x-unit" = "s", "minimum" = 0, "maximum" = 86400))]
    pub duration_s: f64,
    /// The axis it strikes: `x`, `y` or `both`; panel dead axis: `x` or `y`, no default. Default
    /// `both` for `panel_drift` and the servo faults; not for other kinds.
    #[schemars(extend("enum" = ["x", "y", "both"]))]
    pub axis: Option<String>,
    /// Share of the samples struck (`panel_nan_storm`, `panel_dropout_burst`: default 1;
    /// `panel_jumps`: default 0.1), in (0, 1].
    #[schemars(extend("x-unit" = "1", "exclusiveMinimum" = 0, "maximum" = 1))]
    pub fraction: Option<f64>,
    /// `panel_jumps`: how far off the ball a false reading lands, on a random axis and side;
    /// at most 300 (the panel's size).
    #[schemars(extend("x-unit" = "mm", "exclusiveMinimum" = 0, "maximum" = 300))]
    pub size_mm: Option<f64>,
    /// `panel_drift`: the offset's growth rate (either sign), at most 100 mm/s in size; the
    /// offset vanishes when the fault ends.
    #[schemars(extend("x-unit" = "mm/s", "minimum" = -100, "maximum" = 100))]
    pub rate_mm_s: Option<f64>,
    /// `servo_slowed`: the rated speed's multiplier, in (0, 1].
    #[schemars(extend("x-unit" = "1", "exclusiveMinimum" = 0, "maximum" = 1))]
    pub factor: Option<f64>,
    /// `servo_deadband`: dead band width added to the servo's own, at most 200 µs (a tenth of
    /// the pulse range).
    #[schemars(extend("x-unit" = "µs", "exclusiveMinimum" = 0, "maximum" = 200))]
    pub deadband_us: Option<f64>,
    /// `ball_push`: the impulse [x, y] in the plate frame, each at most 0.1 N·s in size (a hard
    /// tap sends the 70 g ball off at over 1 m/s).
    #[schemars(extend("x-unit" = "N·s"), inner(range(min = -0.1, max = 0.1)))]
    pub impulse_ns: Option<[f64; 2]>,
    /// `ball_lift`: height of the ball's lowest point above the plate while held and when
    /// dropped, at most 500. Default 20.
    #[schemars(extend("x-unit" = "mm", "minimum" = 0, "maximum" = 500))]
    pub height_mm: Option<f64>,
    /// `controller_overrun`: how many control periods late the tick's output arrives, 1 to 20.
    /// Default 1.
    #[schemars(extend("x-unit" = "period", "minimum" = 1, "maximum" = 20))]
    pub periods: Option<u32>,
}

/// Which axes a fault strikes [x, y].
pub type Axes = [bool; 2];

/// A checked fault, with every parameter resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// What fails.
    pub kind: FaultKind,
    /// Start within the run, s.
    pub t_s: f64,
    /// How long it lasts, s (0 for the instant kinds).
    pub duration_s: f64,
    /// The axes it strikes [x, y].
    pub axes: Axes,
    /// Share of the samples struck, in (0, 1].
    pub fraction: f64,
    /// `panel_jumps`: how far off the ball a false reading lands, m.
    pub size_m: f64,
    /// `panel_drift`: the offset's growth rate, m/s.
    pub rate_m_s: f64,
    /// `servo_slowed`: the rated speed's multiplier.
    pub factor: f64,
    /// `servo_deadband`: dead band added to the servo's own, µs.
    pub deadband_us: f64,
    /// `ball_push`: the impulse [x, y] in the plate frame, N·s.
    pub impulse_ns: [f64; 2],
    /// `ball_lift`: height of the ball's lowest point above the plate, m.
    pub height_m: f64,
    /// `controller_overrun`: control periods the tick's output arrives late.
    pub periods: u32,
}

impl Fault {
    /// Active at time `t` (instant kinds: never; they fire once).
    pub fn active_at(&self, t: f64) -> bool {
        !self.kind.is_instant() && t >= self.t_s && t < self.t_s + self.duration_s
    }

    /// Overlaps the interval [t, t + dt): for the trace, instant kinds included.
    pub fn overlaps(&self, t: f64, dt: f64) -> bool {
        if self.kind.is_instant() {
            self.t_s >= t && self.t_s < t + dt
        } else {
            self.t_s < t + dt && self.t_s + self.duration_s > t
        }
    }
}

impl FaultSpec {
    /// Checks the entry (`key` is its place, `faults[i]`) against the run of `run_s` seconds.
    pub fn resolve(&self, key: &str, run_s: f64) -> Result<Fault, String> {
        use FaultKind as K;
        let kind = FaultKind::from_name(&self.kind).ok_or_else(|| {
            format!(
                "{key}.kind must be one of {}, got \"{}\"",
                FaultKind::ALL.map(|k| k.name()).join(", "),
                self.kind
            )
        })?;
        if !(self.t_s.is_finite() && self.t_s >= 0.0 && self.t_s < run_s) {
            return Err(format!(
                "{key}.t_s must be at least 0 and before the run's end (duration_s = {run_s} s), got {}",
                self.t_s
            ));
        }
        let d = self.duration_s;
        if kind.is_instant() {
            if d != 0.0 {
                return Err(format!(
                    "{key}.duration_s must be 0 for {} (it happens at one instant), got {d}",
                    kind.name()
                ));
            }
        } else if !(d.is_finite() && d > 0.0 && d <= 86400.0) {
            return Err(format!(
                "{key}.duration_s must be more than 0 and at most one day for {}, got {d}",
                kind.name()
            ));
        }
        let given = [
            ("axis", self.axis.is_some()),
            ("fraction", self.fraction.is_some()),
            ("size_mm", self.size_mm.is_some()),
            ("rate_mm_s", self.rate_mm_s.is_some()),
            ("factor", self.factor.is_some()),
            ("deadband_us", self.deadband_us.is_some()),
            ("impulse_ns", self.impulse_ns.is_some()),
            ("height_mm", self.height_mm.is_some()),
            ("periods", self.periods.is_some()),
        ];
        let applies: &[&str] = match kind {
            K::PanelDeadAxis => &["axis"],
            K::PanelNanStorm | K::PanelDropoutBurst => &["fraction"],
            K::PanelStuck | K::ControllerReset => &[],
            K::PanelJumps => &["size_mm", "fraction"],
            K::PanelDrift => &["rate_mm_s", "axis"],
            K::ServoStuck | K::ServoLostFrames => &["axis"],
            K::ServoSlowed => &["factor", "axis"],
            K::ServoDeadband => &["deadband_us", "axis"],
            K::BallPush => &["impulse_ns"],
            K::BallLift => &["height_mm"],
            K::ControllerOverrun => &["periods"],
        };
        if let Some((name, _)) = given.iter().find(|(n, g)| *g && !applies.contains(n)) {
            return Err(format!(
                "{key}.{name} does not apply to kind \"{}\"",
                kind.name()
            ));
        }
        let required = |name: &str, v: bool| {
            if v {
                Ok(())
            } else {
                Err(format!(
                    "{key}.{name} is required for kind \"{}\"",
                    kind.name()
                ))
            }
        };
        let axes = match (self.axis.as_deref(), kind) {
            (None, K::PanelDeadAxis) => {
                return Err(format!(
                    "{key}.axis is required for kind \"panel_dead_axis\" (\"x\" or \"y\")"
                ));
            }
            (None, _) => [true, true],
            (Some("x"), _) => [true, false],
            (Some("y"), _) => [false, true],
            (Some("both"), k) if k != K::PanelDeadAxis => [true, true],
            (Some(other), k) => {
                let allowed = if k == K::PanelDeadAxis {
                    "\"x\" or \"y\""
                } else {
                    "\"x\", \"y\" or \"both\""
                };
                return Err(format!("{key}.axis must be {allowed}, got \"{other}\""));
            }
        };
        let in_range = |name: &str, v: Option<f64>, lo: f64, lo_open: bool, hi: f64| match v {
            Some(x) if !(x.is_finite() && (if lo_open { x > lo } else { x >= lo }) && x <= hi) => {
                let low = if lo_open { "more than" } else { "at least" };
                Err(format!(
                    "{key}.{name} must be {low} {lo} and at most {hi}, got {x}"
                ))
            }
            _ => Ok(()),
        };
        in_range("fraction", self.fraction, 0.0, true, 1.0)?;
        in_range("size_mm", self.size_mm, 0.0, true, 300.0)?;
        in_range("rate_mm_s", self.rate_mm_s, -100.0, false, 100.0)?;
        in_range("factor", self.factor, 0.0, true, 1.0)?;
        in_range("deadband_us", self.deadband_us, 0.0, true, 200.0)?;
        in_range("height_mm", self.height_mm, 0.0, false, 500.0)?;
        for (i, v) in self.impulse_ns.unwrap_or([0.0; 2]).iter().enumerate() {
            in_range(&format!("impulse_ns[{i}]"), Some(*v), -0.1, false, 0.1)?;
        }
        if let Some(p) = self.periods
            && !(1..=20).contains(&p)
        {
            return Err(format!("{key}.periods must be between 1 and 20, got {p}"));
        }
        match kind {
            K::PanelJumps => required("size_mm", self.size_mm.is_some())?,
            K::PanelDrift => required("rate_mm_s", self.rate_mm_s.is_some())?,
            K::ServoSlowed => required("factor", self.factor.is_some())?,
            K::ServoDeadband => required("deadband_us", self.deadband_us.is_some())?,
            K::BallPush => required("impulse_ns", self.impulse_ns.is_some())?,
            _ => {}
        }
        let default_fraction = if kind == K::PanelJumps { 0.1 } else { 1.0 };
        Ok(Fault {
            kind,
            t_s: self.t_s,
            duration_s: d,
            axes,
            fraction: self.fraction.unwrap_or(default_fraction),
            size_m: self.size_mm.unwrap_or(0.0) * 1e-3,
            rate_m_s: self.rate_mm_s.unwrap_or(0.0) * 1e-3,
            factor: self.factor.unwrap_or(1.0),
            deadband_us: self.deadband_us.unwrap_or(0.0),
            impulse_ns: self.impulse_ns.unwrap_or([0.0; 2]),
            height_m: self.height_mm.unwrap_or(20.0) * 1e-3,
            periods: self.periods.unwrap_or(1),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(kind: &str) -> FaultSpec {
        FaultSpec {
            kind: kind.into(),
            t_s: 1.0,
            duration_s: 0.5,
            axis: None,
            fraction: None,
            size_mm: None,
            rate_mm_s: None,
            factor: None,
            deadband_us: None,
            impulse_ns: None,
            height_mm: None,
            periods: None,
        }
    }

    #[test]
    fn defaults_resolve() {
        let f = spec("panel_jumps");
        let f = FaultSpec {
            size_mm: Some(30.0),
            ..f
        };
        let r = f.resolve("faults[0]", 10.0).unwrap();
        assert_eq!((r.fraction, r.size_m, r.axes), (0.1, 0.03, [true, true]));
        let r = spec("ball_lift").resolve("faults[0]", 10.0).unwrap();
        assert_eq!(r.height_m, 0.02);
    }

    #[test]
    fn misuse_is_refused_by_key() {
        let cases: [(FaultSpec, &str); 8] = [
            (spec("panel_melt"), "faults[0].kind"),
            (spec("panel_dead_axis"), "faults[0].axis is required"),
            (
                FaultSpec {
                    axis: Some("both".into()),
                    ..spec("panel_dead_axis")
                },
                "faults[0].axis must be \"x\" or \"y\"",
            ),
            (spec("ball_push"), "faults[0].duration_s must be 0"),
            (
                FaultSpec {
                    duration_s: 0.0,
                    ..spec("ball_push")
                },
                "faults[0].impulse_ns is required",
            ),
            (
                FaultSpec {
                    factor: Some(0.5),
                    ..spec("panel_stuck")
                },
                "faults[0].factor does not apply",
            ),
            (
                FaultSpec {
                    t_s: 10.0,
                    ..spec("panel_stuck")
                },
                "faults[0].t_s must be",
            ),
            (
                FaultSpec {
                    factor: Some(0.0),
                    ..spec("servo_slowed")
                },
                "faults[0].factor must be more than 0",
            ),
        ];
        for (s, want) in cases {
            let e = s.resolve("faults[0]", 10.0).unwrap_err();
            assert!(e.contains(want), "{e} lacks {want}");
        }
    }
}
