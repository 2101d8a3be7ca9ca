//! Faults the rig meets, injected into a run: a scene's `[[faults]]` list. Each fault has a
//! kind, a start time, a duration and its own parameters ([`spec`]); during the run the
//! [`injector`] corrupts the panel's samples ([`panel`]), degrades the plant's servos, pushes
//! or lifts the ball, and delays or resets the controller. The shared tick runs on, exactly as
//! the firmware would meet the fault; what it does about it is its own business
//! (`ballplate_control::supervision`). How a run came through is measured by
//! `crate::fault_outcome`, the table of a folder of fault scenes by `crate::fault_table`.

pub mod injector;
pub mod panel;
pub mod spec;

pub use injector::Injector;
pub use spec::FaultSpec;

/// What fails.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultKind {
    /// One panel axis reads 0 (a broken wire of the film).
    PanelDeadAxis,
    /// Readings are NaN (the driver's conversion fails).
    PanelNanStorm,
    /// Readings are 0 on both axes (the films part: no touch).
    PanelDropoutBurst,
    /// The reading freezes at its value when the fault starts.
    PanelStuck,
    /// False readings a given distance off the ball on one axis.
    PanelJumps,
    /// A growing offset on the readings (a drifting reference voltage).
    PanelDrift,
    /// The servo does not move.
    ServoStuck,
    /// The servo turns slower than rated.
    ServoSlowed,
    /// The servo's dead band widens.
    ServoDeadband,
    /// The servo's PWM frames are lost: it keeps its last target.
    ServoLostFrames,
    /// The ball is pushed (an impulse, as a finger's tap).
    BallPush,
    /// The ball is lifted off the plate, held, and dropped.
    BallLift,
    /// The tick's output reaches the timer periods late.
    ControllerOverrun,
    /// The controller's state starts again (a watchdog reset).
    ControllerReset,
}

impl FaultKind {
    /// Every kind, in the order of their bits in a [`FaultSet`].
    pub const ALL: [FaultKind; 14] = [
        FaultKind::PanelDeadAxis,
        FaultKind::PanelNanStorm,
        FaultKind::PanelDropoutBurst,
        FaultKind::PanelStuck,
        FaultKind::PanelJumps,
        FaultKind::PanelDrift,
        FaultKind::ServoStuck,
        FaultKind::ServoSlowed,
        FaultKind::ServoDeadband,
        FaultKind::ServoLostFrames,
        FaultKind::BallPush,
        FaultKind::BallLift,
        FaultKind::ControllerOverrun,
        FaultKind::ControllerReset,
    ];

    /// The scene's name of the kind.
    pub fn name(self) -> &'static str {
        match self {
            FaultKind::PanelDeadAxis => "panel_dead_axis",
            FaultKind::PanelNanStorm => "panel_nan_storm",
            FaultKind::PanelDropoutBurst => "panel_dropout_burst",
            FaultKind::PanelStuck => "panel_stuck",
            FaultKind::PanelJumps => "panel_jumps",
            FaultKind::PanelDrift => "panel_drift",
            FaultKind::ServoStuck => "servo_stuck",
            FaultKind::ServoSlowed => "servo_slowed",
            FaultKind::ServoDeadband => "servo_deadband",
            FaultKind::ServoLostFrames => "servo_lost_frames",
            FaultKind::BallPush => "ball_push",
            FaultKind::BallLift => "ball_lift",
            FaultKind::ControllerOverrun => "controller_overrun",
            FaultKind::ControllerReset => "controller_reset",
        }
    }

    /// The kind a scene names `name`, `None` for no kind.
    pub fn from_name(name: &str) -> Option<FaultKind> {
        FaultKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Happens at one instant (its duration is 0).
    pub fn is_instant(self) -> bool {
        matches!(self, FaultKind::BallPush | FaultKind::ControllerReset)
    }

    fn bit(self) -> u16 {
        1 << (self as u16)
    }
}

/// The faults active in one control period, for the trace.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FaultSet(u16);

impl FaultSet {
    /// Adds `kind`.
    pub fn insert(&mut self, kind: FaultKind) {
        self.0 |= kind.bit();
    }

    /// Whether `kind` acts.
    pub fn contains(&self, kind: FaultKind) -> bool {
        self.0 & kind.bit() != 0
    }

    /// No fault acts.
    pub fn is_empty(&self) -> bool {
        self.0 == 0
    }

    /// The kinds' names joined with `+` (empty for none): the CSV's `fault` column.
    pub fn label(&self) -> String {
        FaultKind::ALL
            .into_iter()
            .filter(|k| self.contains(*k))
            .map(FaultKind::name)
            .collect::<Vec<_>>()
            .join("+")
    }

    /// Reads [`FaultSet::label`]; `None` for an unknown name.
    pub fn from_label(label: &str) -> Option<FaultSet> {
        let mut set = FaultSet::default();
        for name in label.split('+').filter(|n| !n.is_empty()) {
            set.insert(FaultKind::from_name(name)?);
        }
        Some(set)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_labels_round_trip() {
        for k in FaultKind::ALL {
            assert_eq!(FaultKind::from_name(k.name()), Some(k));
        }
        let mut set = FaultSet::default();
        set.insert(FaultKind::BallPush);
        set.insert(FaultKind::PanelDrift);
        assert_eq!(set.label(), "panel_drift+ball_push");
        assert_eq!(FaultSet::from_label(&set.label()), Some(set));
        assert_eq!(FaultSet::from_label(""), Some(FaultSet::default()));
        assert_eq!(FaultSet::from_label("panel_drift+nonsense"), None);
    }
}
