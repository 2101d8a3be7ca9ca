//! Processor in the loop for the constrained MPC (`ballplate_control::controllers::
//! constrained_mpc`, a QP per axis each period) in the core's loop, on the emulated Cortex-M4F,
//! driven in lock-step by the twin over semihosting as `pil` drives the presets, through the
//! same message loop (`ballplate_firmware::pil_loop`). The law is built by its own message:
//! `G w…`, its gains as their f32 bits (`MpcQpGains::to_words`), on the last configuration.
#![no_std]
#![no_main]

use panic_halt as _;

ballplate_firmware::pil_image!(ballplate_control::controllers::constrained_mpc::ConstrainedMpc);
