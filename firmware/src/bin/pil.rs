//! Processor in the loop: the paper's presets, the firmware's `ControlLoop::tick`, on an
//! emulated Cortex-M4F (QEMU's netduinoplus2), driven in lock-step by the twin on the host
//! over semihosting. The protocol and the message loop are `ballplate_firmware::pil_loop`'s;
//! this image's law is the preset of the configuration message (`C`), and `M` sets the open
//! loop's servo-arm angles.
#![no_std]
#![no_main]

use ballplate_control::{ControlLoop, LoopConfig, PresetLaw};
use ballplate_firmware::pil_loop::{WORDS_MAX, serve};
use cortex_m_rt::entry;
use cortex_m_semihosting::debug;
use panic_halt as _;

static mut WORDS: [u32; WORDS_MAX] = [0; WORDS_MAX];
static mut CONFIG: LoopConfig = LoopConfig::EMPTY;
static mut LOOP: Option<ControlLoop<PresetLaw>> = None;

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
