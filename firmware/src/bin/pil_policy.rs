//! Processor in the loop for a learned policy (`ballplate_control::controllers::policy`) in
//! the core's loop, on the emulated Cortex-M4F, driven in lock-step by the twin over
//! semihosting as `pil` drives the presets, through the same message loop
//! (`ballplate_firmware::pil_loop`). The network is built by its own message: `G w…`, its
//! layers as their f32 bits (`Mlp::to_words`), on the last configuration, so the image flies
//! the very weights of the policy file the host read.
#![no_std]
#![no_main]

use panic_halt as _;

ballplate_firmware::pil_image!(ballplate_control::controllers::policy::PolicyLaw);
