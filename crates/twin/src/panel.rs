//! The 4-wire resistive touch panel and the MCU's 12-bit ADC.
//!
//! A 4-wire panel is two resistive films (ITO on the glass, ITO under the PET top film) kept
//! apart by spacer dots. To read x the firmware drives one film as a voltage divider across
//! its x edges (Table 1: PA2 = 1, PB0 = 0) and reads the other, floating film (PA3 → ADC): where
//! the films touch, the floating film takes the divider's voltage at that point, so the
//! ADC count is proportional to the touch position. y is read the same way with the roles
//! swapped. The films only touch where something presses the top film through the gap hard
//! enough: the ball must weigh ≥ 70 g (§4.1).
//!
//! What the model does with that, one sample per physics step:
//! - the touch point is the ball's contact point: its centre projected onto the plate, in the
//!   plate frame; counts = reading/size · 2^bits + 2^bits/2, plus Gaussian noise, rounded and
//!   clamped to 0 … 2^bits − 1, where the reading is the position with the panel's scale and
//!   linearity error (both 0 by default: the firmware's counts-to-metres conversion is exact);
//! - in flight (no contact in Rapier) or below the touch threshold force: no touch, the
//!   reading is 0 or NaN (both occur, §4.1), chosen per draw;
//! - in a marginal band above the threshold, a high contact resistance lets the floating film
//!   drift, so readings are often displaced (reported at a random point of the panel) or lost;
//! - a small base rate of both while resting, growing with rolling speed (§4.1: very rare at
//!   rest, frequent while rolling even with 100 g+, as the ball skips on the film).
//!
//! - a slow read noise (off by default) adds to every reading an Ornstein-Uhlenbeck process
//!   per axis, s ← a s + σ √(1 − a²) ξ with a = e^(−Δt/τ) per sample, stationary from the
//!   first sample: interference slower than the samples, which their mean does not remove.
//!
//! - a motion noise (off by default) adds a second Ornstein-Uhlenbeck process per axis whose
//!   innovation is scaled by the ball's speed, s ← a s + k v √(1 − a²) ξ: it wanders while
//!   the ball rolls (σ = k v at a steady speed) and dies away at rest, where the slow noise
//!   is the same at rest as in motion.
//!
//! - a mains hum (off by default) adds a sinusoid per axis, A sin(2π f t + φ), φ drawn per
//!   axis and seed: bounded, the same at rest as in motion, and aliased by the 20 Hz period
//!   onto the loop's Nyquist frequency, where a derivative gains most and the Kalman filter
//!   least.
//!
//! Every draw comes from one seeded PCG generator, a fixed number of draws per sample, so the
//! same seed gives bit-identical readings whatever happens. The slow noise and the motion
//! noise each draw from a generator of their own, and only when they are on, so the first
//! stream, and every run without them, stay as they were.

use crate::params::PanelParams;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;

/// What a sample turned out to be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReadingKind {
    /// The films touch at the ball: true position plus noise.
    Touch,
    /// Reported at a wrong, random location.
    Displaced,
    /// No touch detected: 0 or NaN.
    NoTouch,
}

/// Contact state the panel sees during one sample.
#[derive(Clone, Copy, Debug)]
pub struct PanelInput {
    /// Contact point in the plate frame [m], origin at the panel centre.
    pub position: [f64; 2],
    /// Whether Rapier has the ball touching the plate.
    pub contact: bool,
    /// Normal force on the panel [N].
    pub normal_force: f64,
    /// Ball speed over the panel [m/s].
    pub speed: f64,
}

/// The panel + ADC with its random generator.
#[derive(Clone, Debug)]
pub struct Panel {
    params: PanelParams,
    size: [f64; 2],
    full: f64,
    rng: Pcg64,
    slow: SlowNoise,
    motion: SlowNoise,
    hum: Hum,
}

/// The mains hum: a sinusoid per axis, its phases drawn once.
#[derive(Clone, Debug)]
struct Hum {
    /// Amplitude [counts]; 0 for off.
    amplitude: f64,
    /// 2π f Δt: the phase it advances per sample.
    step: f64,
    phase: [f64; 2],
    /// Samples so far.
    k: u64,
}

impl Hum {
    fn new(params: &PanelParams, seed: u64, sample_interval_s: f64) -> Self {
        let amplitude = params.hum_counts;
        // Drawn only when on, from a generator of its own: the other streams stay as they were.
        let phase = if amplitude > 0.0 {
            let mut rng = Pcg64::seed_from_u64(seed ^ HUM_STREAM);
            std::array::from_fn(|_| std::f64::consts::TAU * rng.random::<f64>())
        } else {
            [0.0; 2]
        };
        Hum {
            amplitude,
            step: std::f64::consts::TAU * params.hum_hz * sample_interval_s,
            phase,
            k: 0,
        }
    }

    /// This sample's hum [counts], [0, 0] when it is off; time moves on either way.
    fn next(&mut self) -> [f64; 2] {
        let t = self.k as f64 * self.step;
        self.k += 1;
        if self.amplitude <= 0.0 {
            return [0.0; 2];
        }
        self.phase.map(|phi| self.amplitude * (t + phi).sin())
    }
}

/// A slow read noise: one Ornstein-Uhlenbeck state per axis [counts].
#[derive(Clone, Debug)]
struct SlowNoise {
    rng: Pcg64,
    /// e^(−Δt/τ): what is left of the state after one sample interval.
    decay: f64,
    state: [f64; 2],
    started: bool,
}

impl SlowNoise {
    fn new(seed: u64, sample_interval_s: f64, time_s: f64) -> Self {
        SlowNoise {
            rng: Pcg64::seed_from_u64(seed),
            decay: (-sample_interval_s / time_s).exp(),
            state: [0.0; 2],
            started: false,
        }
    }

    /// One step with innovation σ `sigma` [counts]; the first draws from the stationary
    /// distribution of that σ.
    fn step(&mut self, sigma: f64) -> [f64; 2] {
        let (keep, fresh) = if self.started {
            (self.decay, (1.0 - self.decay * self.decay).sqrt())
        } else {
            self.started = true;
            (0.0, 1.0)
        };
        for state in &mut self.state {
            let xi: f64 = self.rng.sample(StandardNormal);
            *state = keep * *state + sigma * fresh * xi;
        }
        self.state
    }
}

/// Seed offset of the slow noise's own generator: apart from the first stream's seed.
const SLOW_NOISE_STREAM: u64 = 0x510e_0015_e5ee_d000;
/// Seed offset of the motion noise's own generator.
const MOTION_NOISE_STREAM: u64 = 0x3071_0000_0015_e5ee;
/// Seed offset of the mains hum's phases.
const HUM_STREAM: u64 = 0x4a11_5000_0000_0050;

impl Panel {
    /// A panel of `size` [m] = [width along x, height along y], sampled every
    /// `sample_interval_s` (the physics step), seeded.
    pub fn new(params: &PanelParams, size: [f64; 2], sample_interval_s: f64, seed: u64) -> Self {
        Self {
            params: params.clone(),
            size,
            full: f64::from(1u32 << params.adc_bits),
            rng: Pcg64::seed_from_u64(seed),
            slow: SlowNoise::new(
                seed ^ SLOW_NOISE_STREAM,
                sample_interval_s,
                params.slow_noise_time_s,
            ),
            motion: SlowNoise::new(
                seed ^ MOTION_NOISE_STREAM,
                sample_interval_s,
                params.motion_noise_time_s,
            ),
            hum: Hum::new(params, seed, sample_interval_s),
        }
    }

    /// The slow noise for this sample [counts], [0, 0] when it is off (no draw then).
    fn slow_noise(&mut self) -> [f64; 2] {
        let sigma = self.params.slow_noise_counts;
        if sigma <= 0.0 {
            return [0.0; 2];
        }
        self.slow.step(sigma)
    }

    /// The motion noise for this sample at ball speed `speed` [counts], [0, 0] when it is
    /// off (no draw then).
    fn motion_noise(&mut self, speed: f64) -> [f64; 2] {
        let k = self.params.motion_noise_counts_per_m_s;
        if k <= 0.0 {
            return [0.0; 2];
        }
        self.motion.step(k * speed)
    }

    /// Where the panel reads a plate-frame position [m] on `axis`: (1 + s) x plus the bow
    /// e · size · (ξ³ − ξ) / (2 / 3√3), ξ = x / (size / 2), whose largest magnitude on the
    /// panel is |e| · size (at ξ = ±1/√3) and which is 0 at the centre and at both edges.
    pub fn reading_of(&self, axis: usize, x: f64) -> f64 {
        // 2 / (3√3): the largest |ξ³ − ξ| on [−1, 1].
        const BOW_PEAK: f64 = 0.384_900_179_459_750_5;
        let size = self.size[axis];
        let xi = x / (0.5 * size);
        let bow = self.params.linearity_error.of(axis) * size * (xi * xi * xi - xi) / BOW_PEAK;
        x * (1.0 + self.params.scale_error.of(axis)) + bow
    }

    /// Counts for a plate-frame position, without noise (not rounded).
    pub fn counts_of(&self, position: [f64; 2]) -> [f64; 2] {
        [
            self.reading_of(0, position[0]) / self.size[0] * self.full + 0.5 * self.full,
            self.reading_of(1, position[1]) / self.size[1] * self.full + 0.5 * self.full,
        ]
    }

    /// Plate-frame position [m] the firmware takes a count pair for: the nominal conversion,
    /// the inverse of [`Panel::counts_of`] when the panel has no scale or linearity error.
    pub fn position_of(&self, counts: [f64; 2]) -> [f64; 2] {
        [
            (counts[0] - 0.5 * self.full) / self.full * self.size[0],
            (counts[1] - 0.5 * self.full) / self.full * self.size[1],
        ]
    }

    /// One ADC sample of both axes.
    pub fn sample(&mut self, input: &PanelInput) -> ([f32; 2], ReadingKind) {
        // Fixed draw count per sample keeps the stream aligned across runs.
        let u_event: f64 = self.rng.random();
        let u_nan: f64 = self.rng.random();
        let noise_x: f64 = self.rng.sample(StandardNormal);
        let noise_y: f64 = self.rng.sample(StandardNormal);
        let wild_x: f64 = self.rng.random();
        let wild_y: f64 = self.rng.random();
        let speed = if input.speed.is_finite() {
            input.speed.max(0.0)
        } else {
            0.0
        };
        // Time processes: they move on whatever this sample reads.
        let slow = self.slow_noise();
        let motion = self.motion_noise(speed);
        let hum = self.hum.next();

        let p = &self.params;
        let no_touch = if u_nan < p.nan_fraction {
            [f32::NAN; 2]
        } else {
            [0.0; 2]
        };
        // A NaN force counts as no touch.
        let pressed = input.normal_force >= p.touch_threshold_n;
        if !input.contact || !pressed {
            return (no_touch, ReadingKind::NoTouch);
        }
        let marginal = if p.marginal_band_n > 0.0 {
            (1.0 - (input.normal_force - p.touch_threshold_n) / p.marginal_band_n).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let p_drop = (p.rest_dropout_prob
            + p.dropout_per_speed * speed
            + p.marginal_dropout_prob * marginal)
            .clamp(0.0, 1.0);
        let p_wild = (p.rest_displaced_prob
            + p.displaced_per_speed * speed
            + p.marginal_displaced_prob * marginal)
            .clamp(0.0, 1.0 - p_drop);
        let max = self.full - 1.0;
        if u_event < p_drop {
            (no_touch, ReadingKind::NoTouch)
        } else if u_event < p_drop + p_wild {
            let x = (wild_x * self.full).floor().min(max);
            let y = (wild_y * self.full).floor().min(max);
            ([x as f32, y as f32], ReadingKind::Displaced)
        } else {
            let c = self.counts_of(input.position);
            let x = (c[0] + p.noise_counts * noise_x + slow[0] + motion[0] + hum[0])
                .round()
                .clamp(0.0, max);
            let y = (c[1] + p.noise_counts * noise_y + slow[1] + motion[1] + hum[1])
                .round()
                .clamp(0.0, max);
            ([x as f32, y as f32], ReadingKind::Touch)
        }
    }
}
