//! The flown MPC3 tick without the preset enum: the same loop around the explicit MPC law
//! itself (`ControlLoop<ExplicitMpc>`, what an image that flies one law builds), so that the
//! difference to `tick_bench`'s `mpc3 reduced` line is what the enum's dispatch costs per
//! tick. A separate image, so that neither bench changes how the other's tick is inlined.
#![no_std]
#![no_main]

#[path = "tick_bench/measure.rs"]
mod measure;

use ballplate_control::controllers::mpc::ExplicitMpc;
use ballplate_control::{ControlLoop, ControllerGains};
use ballplate_firmware::gains;
use cortex_m_rt::entry;
use cortex_m_semihosting::debug;
use panic_halt as _;

#[entry]
fn main() -> ! {
    let per_insn = measure::start();
    if let ControllerGains::Mpc(law) = gains::LOOP_CONFIG.controller {
        let flown = ControlLoop::with_law(gains::LOOP_CONFIG.settings(), ExplicitMpc::new(law));
        measure::bench_loop(
            gains::PRESET,
            "no-enum",
            &gains::LOOP_CONFIG,
            flown,
            per_insn,
        );
    }
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}
