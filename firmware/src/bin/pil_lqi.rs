//! Processor in the loop for a user's law: the LQI of `ballplate-lqi` in the core's loop, on
//! the emulated Cortex-M4F, driven in lock-step by the twin over semihosting as `pil` drives
//! the presets, through the same message loop (`ballplate_firmware::pil_loop`). The law is
//! built by its own message: `G w…`, the LQI's gains as their f32 bits
//! (`ballplate_lqi::LqiGains::to_words`), on the last configuration (`C`).
#![no_std]
#![no_main]

use ballplate_control::{ControlLoop, LoopConfig};
use ballplate_firmware::pil_loop::{WORDS_MAX, serve};
use ballplate_lqi::LqiLaw;
use cortex_m_rt::entry;
use cortex_m_semihosting::debug;
use panic_halt as _;

static mut WORDS: [u32; WORDS_MAX] = [0; WORDS_MAX];
static mut CONFIG: LoopConfig = LoopConfig::EMPTY;
static mut LOOP: Option<ControlLoop<LqiLaw>> = None;

#[entry]
fn main() -> ! {
    // SAFETY: single-threaded, no interrupts use these statics.
    let words = unsafe { &mut *core::ptr::addr_of_mut!(WORDS) };
    let config = unsafe { &mut *core::ptr::addr_of_mut!(CONFIG) };
    let control = unsafe { &mut *core::ptr::addr_of_mut!(LOOP) };
    serve(words, config, control);
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}
