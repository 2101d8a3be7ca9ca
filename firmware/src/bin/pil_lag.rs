//! Processor in the loop for the lag-aware MPC (`ballplate_control::controllers::
//! lag_aware_mpc`, the explicit law on each axis's model with the servo's lag) in the core's
//! loop, on the emulated Cortex-M4F, through the same message loop as every image
//! (`ballplate_firmware::pil_loop`). The law is built by its own message: `G w…`, its models
//! and gains as their f32 bits (`LagAwareMpcGains::to_words`), on the last configuration.
#![no_std]
#![no_main]

use panic_halt as _;

ballplate_firmware::pil_image!(ballplate_control::controllers::lag_aware_mpc::LagAwareMpc);
