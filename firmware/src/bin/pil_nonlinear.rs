//! Processor in the loop for the nonlinear MPC (`ballplate_control::controllers::
//! nonlinear_mpc`, the preset's explicit law predicting with sin ϕ) in the core's loop, on the
//! emulated Cortex-M4F, through the same message loop as every image
//! (`ballplate_firmware::pil_loop`). The configuration builds it: it carries the preset's MPC
//! law, the design model and the Kalman gain.
#![no_std]
#![no_main]

use panic_halt as _;

ballplate_firmware::pil_image!(ballplate_control::controllers::nonlinear_mpc::NonlinearMpc);
