//! Processor in the loop for a user's law: the LQI of `ballplate-lqi` in the core's loop, on
//! the emulated Cortex-M4F, driven in lock-step by the twin over semihosting as `pil` drives
//! the presets, through the same message loop (`ballplate_firmware::pil_loop`). The law is
//! built by its own message: `G w…`, the LQI's gains as their f32 bits
//! (`ballplate_lqi::LqiGains::to_words`), on the last configuration (`C`).
#![no_std]
#![no_main]

use panic_halt as _;

ballplate_firmware::pil_image!(ballplate_lqi::LqiLaw);
