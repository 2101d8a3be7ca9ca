//! A run's faults over time. The runner asks, period by period: what changes in the plant
//! now, does the controller restart, which compare values reach the timer, and what did the
//! panel read. Servo, ball and controller faults act on whole control periods (from the
//! first period that starts at or after `t_s`); panel faults act on each 1 ms sample.

use super::panel::{PanelFaultState, corrupt};
use super::spec::Fault;
use super::{FaultKind, FaultSet};
use ballplate_control::PanelCalibration;
use ballplate_twin::{Plant, ServoCondition};
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::SeedableRng;
use std::collections::VecDeque;

/// Time below which two instants count as one (the period grid is k · T_s in f64).
const EPS_S: f64 = 1e-9;

/// What the controller meets at the start of a period.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ControllerEvent {
    /// The loop's state starts again before this period's tick.
    pub reset: bool,
}

/// The state of a run's faults.
pub struct Injector {
    faults: Vec<Fault>,
    panel: Vec<PanelFaultState>,
    fired: Vec<bool>,
    lifted: Vec<bool>,
    /// The tick's latest outputs, newest last (for overruns).
    outputs: VecDeque<[u16; 2]>,
    dt: f64,
}

impl Injector {
    /// The faults of a run seeded `seed` (each fault draws from its own stream), with physics
    /// steps of `dt` seconds.
    pub fn new(faults: Vec<Fault>, seed: u64, dt: f64) -> Self {
        let panel = (0..faults.len())
            .map(|i| {
                let stream =
                    seed ^ 0x6661_756c_7473_0000 ^ (i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
                PanelFaultState::new(Xoshiro256PlusPlus::seed_from_u64(stream))
            })
            .collect();
        let n = faults.len();
        Self {
            faults,
            panel,
            fired: vec![false; n],
            lifted: vec![false; n],
            outputs: VecDeque::new(),
            dt,
        }
    }

    /// True when the run has no faults (the runner then skips every step here).
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    /// At the start of the period beginning at `t`: sets the servos' condition and the PWM
    /// frames' fate, pushes, lifts or drops the ball; says whether the controller restarts.
    pub fn before_period(&mut self, t: f64, plant: &mut Plant) -> ControllerEvent {
        let mut event = ControllerEvent::default();
        let mut servo = [ServoCondition::HEALTHY; 2];
        let mut frames_lost = [false; 2];
        for (i, f) in self.faults.iter().enumerate() {
            let active = f.active_at(t + EPS_S);
            let due = f.kind.is_instant() && !self.fired[i] && t + EPS_S >= f.t_s;
            for axis in 0..2 {
                if !(active && f.axes[axis]) {
                    continue;
                }
                let s = &mut servo[axis];
                match f.kind {
                    FaultKind::ServoStuck => s.stuck = true,
                    FaultKind::ServoSlowed => s.speed_factor = s.speed_factor.min(f.factor),
                    FaultKind::ServoDeadband => s.extra_deadband_us += f.deadband_us,
                    FaultKind::ServoLostFrames => frames_lost[axis] = true,
                    _ => {}
                }
            }
            match f.kind {
                FaultKind::BallPush if due => plant.push_ball(f.impulse_ns),
                FaultKind::ControllerReset if due => event.reset = true,
                FaultKind::BallLift if active && !self.lifted[i] => {
                    plant.lift_ball(f.height_m);
                    self.lifted[i] = true;
                }
                FaultKind::BallLift if !active && self.lifted[i] => {
                    plant.release_ball();
                    self.lifted[i] = false;
                }
                _ => {}
            }
            if due {
                self.fired[i] = true;
            }
        }
        for (axis, c) in servo.into_iter().enumerate() {
            plant.set_servo_condition(axis, c);
        }
        plant.set_pwm_frames_lost(frames_lost);
        event
    }

    /// The compare values that reach the timer in the period beginning at `t`, given what the
    /// tick just wrote: during an overrun, the output of `periods` ticks ago (the oldest kept
    /// when the run is younger than that).
    pub fn deliver(&mut self, t: f64, compare: [u16; 2]) -> [u16; 2] {
        const KEPT: usize = 21;
        self.outputs.push_back(compare);
        if self.outputs.len() > KEPT {
            self.outputs.pop_front();
        }
        let late = self
            .faults
            .iter()
            .filter(|f| f.kind == FaultKind::ControllerOverrun && f.active_at(t + EPS_S))
            .map(|f| f.periods as usize)
            .max();
        match late {
            Some(n) => {
                let newest = self.outputs.len() - 1;
                self.outputs[newest.saturating_sub(n)]
            }
            None => compare,
        }
    }

    /// Corrupts the samples the panel took over the period beginning at `t` (sample j at
    /// t + (j + 1) · dt).
    pub fn corrupt_samples(&mut self, t: f64, samples: &mut [[f32; 2]], cal: &PanelCalibration) {
        for (i, f) in self.faults.iter().enumerate() {
            if !is_panel(f.kind) || !f.overlaps(t, samples.len() as f64 * self.dt + EPS_S) {
                continue;
            }
            for (j, sample) in samples.iter_mut().enumerate() {
                let ts = t + (j + 1) as f64 * self.dt;
                if f.active_at(ts) {
                    corrupt(f, &mut self.panel[i], cal, ts, sample);
                }
            }
        }
    }

    /// The faults acting in the period [t, t + `period`): the trace's `fault` column. The
    /// period's ends are taken `EPS_S` inwards, so a fault from 8 s to 11 s marks the periods
    /// starting at 8.00 … 10.95 s and no neighbour.
    pub fn active(&self, t: f64, period: f64) -> FaultSet {
        let (from, to) = (t - EPS_S, t + period - EPS_S);
        let mut set = FaultSet::default();
        for f in &self.faults {
            let acts = if f.kind.is_instant() {
                f.t_s >= from && f.t_s < to
            } else {
                f.t_s < to && f.t_s + f.duration_s > t + EPS_S
            };
            if acts {
                set.insert(f.kind);
            }
        }
        set
    }
}

fn is_panel(kind: FaultKind) -> bool {
    matches!(
        kind,
        FaultKind::PanelDeadAxis
            | FaultKind::PanelNanStorm
            | FaultKind::PanelDropoutBurst
            | FaultKind::PanelStuck
            | FaultKind::PanelJumps
            | FaultKind::PanelDrift
    )
}
