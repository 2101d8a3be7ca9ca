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
use ballplate_firmware::telemetry_link::Usart1Registers;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, nr, syscall};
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

/// The host's console through semihosting.
struct Console {
    read: usize,
    write: usize,
    buf: [u8; 512],
    len: usize,
    at: usize,
}

impl Console {
    fn open() -> Self {
        let tt = b":tt\0";
        // SAFETY: semihosting calls with a NUL-terminated name of the given length.
        let (read, write) = unsafe {
            (
                syscall!(OPEN, tt.as_ptr(), nr::open::R, 3),
                syscall!(OPEN, tt.as_ptr(), nr::open::W_TRUNC, 3),
            )
        };
        Self {
            read,
            write,
            buf: [0; 512],
            len: 0,
            at: 0,
        }
    }

    /// The next byte, or `None` at the end of input.
    fn byte(&mut self) -> Option<u8> {
        if self.at == self.len {
            // SAFETY: the buffer is ours and its length is passed along.
            let left = unsafe { syscall!(READ, self.read, self.buf.as_mut_ptr(), self.buf.len()) };
            self.len = self.buf.len().saturating_sub(left);
            self.at = 0;
            if self.len == 0 {
                return None;
            }
        }
        self.at += 1;
        Some(self.buf[self.at - 1])
    }

    fn write(&mut self, bytes: &[u8]) {
        // SAFETY: as above.
        unsafe { syscall!(WRITE, self.write, bytes.as_ptr(), bytes.len()) };
    }

    /// Reads one message into `words`: the command letter and the number of words, or `None`
    /// at the end of input. Malformed words make the count `usize::MAX`.
    fn message(&mut self, words: &mut [u32]) -> Option<(u8, usize)> {
        let mut command = 0u8;
        let mut n = 0usize;
        let mut word: Option<u32> = None;
        let mut bad = false;
        loop {
            let b = self.byte()?;
            match b {
                b'\n' | b' ' | b'\r' => {
                    if let Some(w) = word.take() {
                        match words.get_mut(n) {
                            Some(slot) => *slot = w,
                            None => bad = true,
                        }
                        n += 1;
                    }
                    if b == b'\n' && command != 0 {
                        return Some((command, if bad { usize::MAX } else { n }));
                    }
                }
                b'A'..=b'Z' if command == 0 => command = b,
                _ => match (b as char).to_digit(16) {
                    Some(d) if command != 0 => {
                        let w = word.unwrap_or(0);
                        bad |= w > 0x0FFF_FFFF;
                        word = Some((w << 4) | d);
                    }
                    _ => bad = true,
                },
            }
        }
    }
}

fn hex_line(prefix: u8, words: &[u32], out: &mut [u8]) -> usize {
    let mut at = 0;
    out[at] = prefix;
    at += 1;
    for &w in words {
        out[at] = b' ';
        at += 1;
        for shift in (0..8).rev() {
            out[at] = b"0123456789abcdef"[((w >> (4 * shift)) & 0xF) as usize];
            at += 1;
        }
    }
    out[at] = b'\n';
    at + 1
}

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
