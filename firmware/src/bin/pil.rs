//! Processor in the loop: the firmware's `ControlLoop::tick` on an emulated Cortex-M4F
//! (QEMU's netduinoplus2), driven in lock-step by the twin on the host over semihosting.
//!
//! One line per message, each a command letter and hexadecimal 32-bit words (floats as their
//! IEEE-754 bits, so nothing is rounded on the way; see `ballplate_control::wire`):
//!
//! - `C w…`: a loop configuration; builds the control loop. Reply `OK` or `ERR`.
//! - `M ux uy`: servo-arm angles for an open-loop controller. Reply `OK`.
//! - `T sp_x sp_y n x₀ y₀ … x_{n−1} y_{n−1}`: one control period; reply `U` and the tick's
//!   output words.
//! - `Q`: exit.
//!
//! Lines are parsed as they arrive, so no buffer holds a whole configuration line. Only the
//! core's semihosting is used: the same image would run on the board under a debugger.
//!
//! After each tick the image also sends the rig's telemetry frame
//! (`ballplate_control::telemetry`) on USART1, as the rig firmware does; QEMU writes it wherever
//! `-serial` points (the PIL runner: `$BALLPLATE_PIL_TELEMETRY`, else nowhere).
#![no_std]
#![no_main]

use ballplate_control::ControlLoop;
use ballplate_control::telemetry::{FRAME_MAX, Record, encode_frame};
use ballplate_control::wire::{CONFIG_WORDS_MAX, TICK_WORDS, decode_config, encode_tick};
use ballplate_firmware::pil_link::{Console, hex_line};
use ballplate_firmware::telemetry_link::Usart1Registers;
use cortex_m_rt::entry;
use cortex_m_semihosting::debug;
use panic_halt as _;

/// Most panel samples one `T` message may carry (the control crate averages up to 128).
const SAMPLES_MAX: usize = ballplate_control::filters::SAMPLES_MAX;
const WORDS_MAX: usize = if CONFIG_WORDS_MAX > 3 + 2 * SAMPLES_MAX {
    CONFIG_WORDS_MAX
} else {
    3 + 2 * SAMPLES_MAX
};

static mut WORDS: [u32; WORDS_MAX] = [0; WORDS_MAX];
static mut LOOP: Option<ControlLoop> = None;

#[entry]
fn main() -> ! {
    let mut console = Console::open();
    // SAFETY: single-threaded, no interrupts use these statics.
    let words = unsafe { &mut *core::ptr::addr_of_mut!(WORDS) };
    let control = unsafe { &mut *core::ptr::addr_of_mut!(LOOP) };
    let mut out = [0u8; 2 + 9 * TICK_WORDS];
    let mut samples = [[0.0f32; 2]; SAMPLES_MAX];
    let mut frame = [0u8; FRAME_MAX];
    let mut tick = 0u32;
    while let Some((command, n)) = console.message(words) {
        let words = words.get(..n).unwrap_or(&[]);
        match (command, control.as_mut()) {
            (b'C', _) => {
                *control = decode_config(words).map(ControlLoop::new);
                tick = 0;
                console.write(if control.is_some() { b"OK\n" } else { b"ERR\n" });
            }
            (b'M', Some(c)) if words.len() == 2 => {
                c.set_manual_input([f32::from_bits(words[0]), f32::from_bits(words[1])]);
                console.write(b"OK\n");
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
