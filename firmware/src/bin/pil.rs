//! Processor in the loop: the paper's presets, the firmware's `ControlLoop::tick`, on an
//! emulated Cortex-M4F (QEMU's netduinoplus2), driven in lock-step by the twin on the host
//! over semihosting. The protocol and the message loop are `ballplate_firmware::pil_loop`'s;
//! this image's law is the preset of the configuration message (`C`), and `M` sets the open
//! loop's servo-arm angles.
#![no_std]
#![no_main]

use panic_halt as _;

ballplate_firmware::pil_image!(ballplate_control::PresetLaw);
