//! Processor in the loop for a user's controller: the LQI of `ballplate-lqi` on the emulated
//! Cortex-M4F, driven in lock-step by the twin over semihosting, as `pil` drives the paper's
//! loop. The protocol is `pil`'s (see `src/bin/pil.rs`) with one more message:
//!
//! - `C w…`: the loop configuration (model, filters, Kalman gain, limits, PWM); reply `OK`
//!   or `ERR`. It takes effect with the gains.
//! - `G w…`: the LQI's gains (`ballplate_lqi::LqiGains::to_words`); builds the controller
//!   from the last configuration, at power-up. Reply `OK` or `ERR`.
//! - `T sp_x sp_y n x₀ y₀ …`: one control period; reply `U` and the tick's output words.
//! - `Q`: exit.
//!
//! The gains arrive as their f32 bits, so the image runs the very gains the host's SIL run
//! runs. No allocation; a malformed message is answered `ERR` and changes nothing.
#![no_std]
#![no_main]

use ballplate_control::telemetry::{FRAME_MAX, Record, encode_frame};
use ballplate_control::wire::{CONFIG_WORDS_MAX, TICK_WORDS, decode_config, encode_tick};
use ballplate_control::{Controller, LoopConfig};
use ballplate_firmware::pil_link::{Console, hex_line};
use ballplate_firmware::telemetry_link::Usart1Registers;
use ballplate_lqi::{Lqi, LqiGains};
use cortex_m_rt::entry;
use cortex_m_semihosting::debug;
use panic_halt as _;

const SAMPLES_MAX: usize = ballplate_control::filters::SAMPLES_MAX;
const WORDS_MAX: usize = if CONFIG_WORDS_MAX > 3 + 2 * SAMPLES_MAX {
    CONFIG_WORDS_MAX
} else {
    3 + 2 * SAMPLES_MAX
};

static mut WORDS: [u32; WORDS_MAX] = [0; WORDS_MAX];
static mut CONFIG: Option<LoopConfig> = None;
static mut LQI: Option<Lqi> = None;

#[entry]
fn main() -> ! {
    let mut console = Console::open();
    // SAFETY: single-threaded, no interrupts use these statics.
    let words = unsafe { &mut *core::ptr::addr_of_mut!(WORDS) };
    let config = unsafe { &mut *core::ptr::addr_of_mut!(CONFIG) };
    let control = unsafe { &mut *core::ptr::addr_of_mut!(LQI) };
    let mut out = [0u8; 2 + 9 * TICK_WORDS];
    let mut samples = [[0.0f32; 2]; SAMPLES_MAX];
    let mut frame = [0u8; FRAME_MAX];
    let mut tick = 0u32;
    while let Some((command, n)) = console.message(words) {
        let words = words.get(..n).unwrap_or(&[]);
        match (command, control.as_mut()) {
            (b'C', _) => {
                *config = decode_config(words);
                console.write(if config.is_some() { b"OK\n" } else { b"ERR\n" });
            }
            (b'G', _) => {
                let built = match (config.as_ref(), LqiGains::from_words(words)) {
                    (Some(c), Some(g)) => Some(Lqi::new(c, g)),
                    _ => None,
                };
                if built.is_some() {
                    *control = built;
                    tick = 0;
                }
                console.write(if built.is_some() { b"OK\n" } else { b"ERR\n" });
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
                    ts: c.config().model.ts,
                    setpoint: sp,
                    output: t,
                    cycles,
                };
                let len = encode_frame(&record, &mut frame);
                Usart1Registers.send(&frame[..len]);
                tick = tick.wrapping_add(1);
                let len = hex_line(b'U', &encode_tick(&t), &mut out);
                console.write(&out[..len]);
            }
            (b'Q', _) => break,
            _ => console.write(b"ERR\n"),
        }
    }
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}
