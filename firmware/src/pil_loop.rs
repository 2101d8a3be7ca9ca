//! The processor-in-the-loop image's message loop, written once for every law the images fly
//! (`src/bin/pil.rs`: the paper's presets; `src/bin/pil_lqi.rs`: the LQI of `crates/lqi`;
//! `src/bin/pil_qp.rs`: the constrained MPC; `src/bin/pil_lag.rs`: the lag-aware MPC;
//! `src/bin/pil_nonlinear.rs`: the nonlinear MPC; `src/bin/pil_policy.rs`: a learned policy),
//! each image one line ([`pil_image!`]). The
//! loop around the law is the core's [`ControlLoop`], the very code the twin runs; what differs
//! between images is only how a law is built from the link's messages ([`PilLaw`]).
//!
//! One line per message, each a command letter and hexadecimal 32-bit words (floats as their
//! IEEE-754 bits, so nothing is rounded on the way; see `ballplate_control::wire`):
//!
//! - `C w…`: a loop configuration. Reply `OK` or `ERR`. A law built from the configuration
//!   alone (the presets) starts at once, at power-up; any other law takes it with its own
//!   message.
//! - a law's own messages ([`PilLaw::from_message`], [`PilLaw::adjust`]): `G w…` the LQI's or
//!   the constrained MPC's gains (builds it at power-up from the last configuration), `M ux uy` the open loop's
//!   servo-arm angles. Reply `OK` or `ERR`.
//! - `T sp_x sp_y n x₀ y₀ … x_{n−1} y_{n−1}`: one control period; reply `U` and the tick's
//!   output words.
//! - `Q`: exit.
//!
//! Lines are parsed as they arrive, so no buffer holds a whole configuration line. Only the
//! core's semihosting is used: the same image would run on the board under a debugger. After
//! each tick the image also sends the rig's telemetry frame (`ballplate_control::telemetry`)
//! on USART1, as the rig firmware does; QEMU writes it wherever `-serial` points (the PIL
//! runner: `$BALLPLATE_PIL_TELEMETRY`, else nowhere). No allocation; a malformed message is
//! answered `ERR`.

use crate::pil_link::{Console, hex_line};
use crate::telemetry_link::Usart1Registers;
use ballplate_control::config::ControllerGains;
use ballplate_control::controllers::constrained_mpc::{ConstrainedMpc, MpcQpGains};
use ballplate_control::controllers::lag_aware_mpc::{LagAwareMpc, LagAwareMpcGains};
use ballplate_control::controllers::nonlinear_mpc::NonlinearMpc;
use ballplate_control::controllers::open_loop::OpenLoop;
use ballplate_control::controllers::policy::{Mlp, POLICY_WORDS_MAX, PolicyLaw};
use ballplate_control::controllers::preset::PresetLaw;
use ballplate_control::law::ControlLaw;
use ballplate_control::telemetry::{FRAME_MAX, Record, encode_frame};
use ballplate_control::wire::{CONFIG_WORDS_MAX, TICK_WORDS, decode_config_into, encode_tick};
use ballplate_control::{ControlLoop, LoopConfig, LoopSettings};
use ballplate_lqi::{LqiGains, LqiLaw};

/// Most panel samples one `T` message may carry (the control crate averages up to 128).
const SAMPLES_MAX: usize = ballplate_control::filters::SAMPLES_MAX;

/// Words of the longest message: a configuration, a policy's network, or a period of the
/// most samples.
pub const WORDS_MAX: usize = max(max(CONFIG_WORDS_MAX, POLICY_WORDS_MAX), 3 + 2 * SAMPLES_MAX);

const fn max(a: usize, b: usize) -> usize {
    if a > b { a } else { b }
}

/// How a flown law is built from the link's messages.
pub trait PilLaw: ControlLaw + Sized {
    /// The configuration message alone builds the law (from its gains): `C` restarts it.
    const BUILT_BY_CONFIG: bool;

    /// Starts the law of `config` in `control`, when [`PilLaw::BUILT_BY_CONFIG`].
    fn configure(_config: &LoopConfig, _control: &mut Option<ControlLoop<Self>>) {}

    /// The law a message of its own builds (`command` and its words), or `None` when this is
    /// no such message or its words make none.
    fn from_message(_command: u8, _words: &[u32]) -> Option<Self> {
        None
    }

    /// A message that changes the running law's settings; `false` when it is none.
    fn adjust(&mut self, _command: u8, _words: &[u32]) -> bool {
        false
    }
}

/// The paper's presets: a configuration carries their gains; `M` sets the open loop's angles.
impl PilLaw for PresetLaw {
    const BUILT_BY_CONFIG: bool = true;

    fn configure(config: &LoopConfig, control: &mut Option<ControlLoop<Self>>) {
        // In place, in two steps out of line so their temporaries never share the stack with
        // each other: a loop around a small law first (unless one runs), then the preset's
        // gains written into it. Built in one go, the 64 kB of RAM overflowed.
        if control.is_none() {
            start_small(config.settings(), control);
        }
        if let Some(lp) = control {
            set_preset(lp, config);
        }
    }

    fn adjust(&mut self, command: u8, words: &[u32]) -> bool {
        match (command, words) {
            (b'M', &[ux, uy]) => {
                self.set_manual_input([f32::from_bits(ux), f32::from_bits(uy)]);
                true
            }
            _ => false,
        }
    }
}

#[inline(never)]
fn start_small(settings: LoopSettings, control: &mut Option<ControlLoop<PresetLaw>>) {
    *control = Some(ControlLoop::with_law(
        settings,
        PresetLaw::OpenLoop(OpenLoop::default()),
    ));
}

#[inline(never)]
fn set_preset(lp: &mut ControlLoop<PresetLaw>, config: &LoopConfig) {
    lp.reconfigure(config.settings(), |law| law.set_gains(&config.controller));
}

/// A law built by its own `G` message, its gains (or network) as their f32 bits, on the last
/// configuration: so the image runs the very gains the host's SIL run runs.
macro_rules! built_by_gains {
    ($(#[$doc:meta])* $law:ty, $from_words:path, $new:path) => {
        $(#[$doc])*
        impl PilLaw for $law {
            const BUILT_BY_CONFIG: bool = false;

            fn from_message(command: u8, words: &[u32]) -> Option<Self> {
                match command {
                    b'G' => $from_words(words).map($new),
                    _ => None,
                }
            }
        }
    };
}

built_by_gains!(
    /// The LQI of `crates/lqi` (`LqiGains::to_words`).
    LqiLaw, LqiGains::from_words, LqiLaw::new
);
built_by_gains!(
    /// The constrained MPC, a QP each period (`MpcQpGains::to_words`).
    ConstrainedMpc, MpcQpGains::from_words, ConstrainedMpc::new
);
built_by_gains!(
    /// The lag-aware MPC: its augmented models and gains (`LagAwareMpcGains::to_words`).
    LagAwareMpc, LagAwareMpcGains::from_words, LagAwareMpc::new
);
built_by_gains!(
    /// A learned policy: its network, as the host read it from the policy file (`Mlp::to_words`).
    PolicyLaw, Mlp::from_words, PolicyLaw::new
);

/// The nonlinear MPC: the configuration carries all it needs (the preset's explicit MPC law,
/// the design model and the Kalman gain), so `C` builds it as it builds a preset. A
/// configuration of another controller leaves no law running (every tick answers `ERR`).
impl PilLaw for NonlinearMpc {
    const BUILT_BY_CONFIG: bool = true;

    fn configure(config: &LoopConfig, control: &mut Option<ControlLoop<Self>>) {
        start_nonlinear(config, control);
    }
}

// Out of line, so that the law's 11 kB are on the stack only while it is built.
#[inline(never)]
fn start_nonlinear(config: &LoopConfig, control: &mut Option<ControlLoop<NonlinearMpc>>) {
    *control = match &config.controller {
        ControllerGains::Mpc(law) => Some(ControlLoop::with_law(
            config.settings(),
            NonlinearMpc::new(*law, config.model, config.kalman),
        )),
        _ => None,
    };
}

/// A PIL image for the law `$law`: its statics (the message buffer, the configuration and the
/// loop, too large for the stack of a 64 kB part) and its entry point, which serves the link
/// ([`serve`]) and then ends QEMU. Each image is this one line and its law's [`PilLaw`].
#[macro_export]
macro_rules! pil_image {
    ($law:ty) => {
        static mut WORDS: [u32; $crate::pil_loop::WORDS_MAX] = [0; $crate::pil_loop::WORDS_MAX];
        static mut CONFIG: ballplate_control::LoopConfig = ballplate_control::LoopConfig::EMPTY;
        static mut LOOP: Option<ballplate_control::ControlLoop<$law>> = None;

        #[cortex_m_rt::entry]
        fn main() -> ! {
            // SAFETY: single-threaded, no interrupts use these statics.
            let words = unsafe { &mut *core::ptr::addr_of_mut!(WORDS) };
            let config = unsafe { &mut *core::ptr::addr_of_mut!(CONFIG) };
            let control = unsafe { &mut *core::ptr::addr_of_mut!(LOOP) };
            $crate::pil_loop::serve(words, config, control);
            cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_SUCCESS);
            loop {
                cortex_m::asm::wfi();
            }
        }
    };
}

/// The configuration message: its settings kept, and a law built by the configuration alone
/// started in `control`. Out of line, so that the configuration's 12 kB (the literal MPC law's
/// room) are on the stack only while it is read; the loop is built in place
/// ([`PilLaw::configure`]).
#[inline(never)]
fn configure<L: PilLaw>(
    words: &[u32],
    config: &mut LoopConfig,
    control: &mut Option<ControlLoop<L>>,
    settings: &mut Option<LoopSettings>,
) -> bool {
    let ok = decode_config_into(words, config);
    *settings = ok.then(|| config.settings());
    if L::BUILT_BY_CONFIG {
        if ok {
            L::configure(config, control);
        } else {
            *control = None;
        }
    }
    ok
}

/// Serves the link until `Q` or the end of input. `words` (at least [`WORDS_MAX`]), `config`
/// (where a configuration is read) and `control` are the image's statics: a configuration or
/// a loop with a literal MPC law is some 12 kB, too much for the stack of a 64 kB part.
pub fn serve<L: PilLaw>(
    words: &mut [u32],
    config: &mut LoopConfig,
    control: &mut Option<ControlLoop<L>>,
) {
    let mut console = Console::open();
    let mut out = [0u8; 2 + 9 * TICK_WORDS];
    let mut samples = [[0.0f32; 2]; SAMPLES_MAX];
    let mut frame = [0u8; FRAME_MAX];
    let mut settings: Option<LoopSettings> = None;
    let mut tick = 0u32;
    while let Some((command, n)) = console.message(words) {
        let words = words.get(..n).unwrap_or(&[]);
        let ok = match (command, control.as_mut()) {
            (b'C', _) => {
                tick = 0;
                configure(words, config, control, &mut settings)
            }
            (b'T', Some(c)) if words.len() >= 3 && words.len() == 3 + 2 * words[2] as usize => {
                let k = (words[2] as usize).min(SAMPLES_MAX);
                for (i, s) in samples[..k].iter_mut().enumerate() {
                    *s = [
                        f32::from_bits(words[3 + 2 * i]),
                        f32::from_bits(words[4 + 2 * i]),
                    ];
                }
                let sp = [f32::from_bits(words[0]), f32::from_bits(words[1])];
                let start = cortex_m::peripheral::DWT::cycle_count();
                let t = c.tick(&samples[..k], sp);
                let cycles = cortex_m::peripheral::DWT::cycle_count().wrapping_sub(start);
                let record = Record {
                    tick,
                    ts: c.settings().model.ts,
                    setpoint: sp,
                    output: t,
                    cycles,
                };
                let len = encode_frame(&record, &mut frame);
                Usart1Registers.send(&frame[..len]);
                tick = tick.wrapping_add(1);
                let len = hex_line(b'U', &encode_tick(&t), &mut out);
                console.write(&out[..len]);
                continue;
            }
            (b'Q', _) => break,
            (_, running) => {
                if running.is_some_and(|c| c.law_mut().adjust(command, words)) {
                    true
                } else if let (Some(s), Some(law)) = (settings, L::from_message(command, words)) {
                    *control = Some(ControlLoop::with_law(s, law));
                    tick = 0;
                    true
                } else {
                    false
                }
            }
        };
        console.write(if ok { b"OK\n" } else { b"ERR\n" });
    }
}
