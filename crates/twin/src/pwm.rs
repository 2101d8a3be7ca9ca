//! The timer PWM: integer compare values, latched once per 20 ms frame.
//!
//! TIM2 counts 1 µs ticks (Listing 1 writes the pulse width in µs to CCR2/CCR3), so the
//! pulse width is the compare value times one tick: a control move smaller than one tick
//! never reaches the servo. The compare register is preloaded: a value written during a
//! frame takes effect at the start of the next one.

use crate::params::PwmParams;

/// Two PWM channels, [x, y].
#[derive(Clone, Debug)]
pub struct Pwm {
    params: PwmParams,
    pending: [u16; 2],
    written: bool,
    active: [u16; 2],
    next_frame_s: f64,
}

impl Pwm {
    /// A PWM that starts out sending `initial` (ticks) on both channels.
    pub fn new(params: &PwmParams, initial: [u16; 2]) -> Self {
        let mut next_frame_s = params.frame_phase_s;
        while next_frame_s <= 0.0 {
            next_frame_s += params.frame_period_s;
        }
        Self {
            params: params.clone(),
            pending: initial,
            written: false,
            active: initial,
            next_frame_s,
        }
    }

    /// The firmware writes new compare values (they wait for the next frame).
    pub fn write(&mut self, compare: [u16; 2]) {
        self.pending = compare;
        self.written = true;
    }

    /// Sets both the pending and the active values at once, as if they had always been sent.
    pub fn set_now(&mut self, compare: [u16; 2]) {
        self.pending = compare;
        self.active = compare;
        self.written = false;
    }

    /// Advances the PWM clock to `t_s`; returns true when a frame began in the elapsed time
    /// with values written since the last frame (the servo gets a new command). A frame
    /// without a write repeats the same pulse, which changes nothing. `tol_s` absorbs
    /// rounding of the step clock.
    pub fn advance_to(&mut self, t_s: f64, tol_s: f64) -> bool {
        let mut latched = false;
        while t_s + tol_s >= self.next_frame_s {
            self.active = self.pending;
            self.next_frame_s += self.params.frame_period_s;
            latched |= self.written;
            self.written = false;
        }
        latched
    }

    /// Compare values the current frame is sending.
    pub fn active(&self) -> [u16; 2] {
        self.active
    }

    /// Pulse width of the current frame on `axis` [µs], clamped to what the servo accepts.
    pub fn pulse_us(&self, axis: usize) -> f64 {
        (f64::from(self.active[axis]) * self.params.tick_us)
            .clamp(self.params.min_pulse_us, self.params.max_pulse_us)
    }

    /// Time of the next frame boundary [s].
    pub fn next_frame_s(&self) -> f64 {
        self.next_frame_s
    }
}

/// Compare value the firmware writes for a pulse width (µs at 1 µs ticks): C's float → integer
/// conversion truncates toward zero, and the register holds no fraction of a tick.
pub fn compare_from_pulse_us(pulse_us: f64, tick_us: f64) -> u16 {
    let ticks = pulse_us / tick_us;
    if ticks.is_nan() || ticks <= 0.0 {
        0
    } else if ticks >= f64::from(u16::MAX) {
        u16::MAX
    } else {
        ticks.trunc() as u16
    }
}
