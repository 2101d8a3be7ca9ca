//! Panel faults: what the firmware's ADC reads while the panel misbehaves. They act on the raw
//! samples in ADC counts, between the twin's panel and the tick, so the controller meets them
//! exactly as it would on the rig.

use super::FaultKind;
use super::spec::Fault;
use ballplate_control::PanelCalibration;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::RngCore;

/// What a panel fault keeps between samples.
#[derive(Clone, Debug)]
pub struct PanelFaultState {
    rng: Xoshiro256PlusPlus,
    /// The reading the panel froze at (`panel_stuck`), from the fault's first sample.
    frozen: Option<[f32; 2]>,
}

impl PanelFaultState {
    /// No reading frozen yet; the random draws (which samples, which side) from `rng`.
    pub fn new(rng: Xoshiro256PlusPlus) -> Self {
        Self { rng, frozen: None }
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// Applies `fault` to one raw `sample` [x, y] taken at time `t` (the fault is active then).
pub fn corrupt(
    fault: &Fault,
    state: &mut PanelFaultState,
    cal: &PanelCalibration,
    t: f64,
    sample: &mut [f32; 2],
) {
    let counts = |axis: usize, metres: f64| metres / f64::from(cal.metres_per_count[axis]);
    // A reading off the ball is still a reading the ADC can return.
    let on_panel = |c: f64| c.clamp(1.0, f64::from(cal.full_scale_counts)) as f32;
    match fault.kind {
        FaultKind::PanelDeadAxis => {
            for (axis, v) in sample.iter_mut().enumerate() {
                if fault.axes[axis] {
                    *v = 0.0;
                }
            }
        }
        // Each guard draws one number per sample (the guards run only for their own kind).
        FaultKind::PanelNanStorm if state.uniform() < fault.fraction => {
            *sample = [f32::NAN; 2];
        }
        FaultKind::PanelDropoutBurst if state.uniform() < fault.fraction => {
            *sample = [0.0; 2];
        }
        FaultKind::PanelStuck => {
            *sample = *state.frozen.get_or_insert(*sample);
        }
        FaultKind::PanelJumps if state.uniform() < fault.fraction => {
            let axis = usize::from(state.uniform() < 0.5);
            let side = if state.uniform() < 0.5 { -1.0 } else { 1.0 };
            let c = &mut sample[axis];
            // A no-touch sample stays one: a false reading needs a touch.
            if *c > 0.0 && c.is_finite() {
                *c = on_panel(f64::from(*c) + side * counts(axis, fault.size_m));
            }
        }
        FaultKind::PanelDrift => {
            let offset = fault.rate_m_s * (t - fault.t_s);
            for (axis, c) in sample.iter_mut().enumerate() {
                if fault.axes[axis] && *c > 0.0 && c.is_finite() {
                    *c = on_panel(f64::from(*c) + counts(axis, offset));
                }
            }
        }
        _ => {}
    }
}
