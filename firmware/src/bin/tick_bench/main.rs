//! Instruction counts of one `ControlLoop::tick` per controller, under QEMU (netduinoplus2,
//! a Cortex-M4F STM32F405) with semihosting output. No peripheral but the core's is touched,
//! so the same image runs on the F401 board too (with a debugger attached for semihosting),
//! where the DWT column is the real cycle count.
//!
//! QEMU models no DWT cycle counter and no pipeline, so cycles cannot be measured there.
//! With `-icount shift=0` its virtual clock advances a fixed step per executed instruction;
//! SysTick runs on that clock, so SysTick ticks, calibrated against a loop of known length,
//! count instructions. See firmware/README.md for the command line.
//!
//! Gains: `mpc3` is the flown `gains` (reduced law); the others (MPC3 with the literal law,
//! LQR2, PID) are generated beside it by the firmware's `build.rs`.
#![no_std]
#![no_main]

mod lqr2 {
    include!(concat!(env!("OUT_DIR"), "/bench_lqr2.rs"));
}
mod mpc3_literal {
    include!(concat!(env!("OUT_DIR"), "/bench_mpc3_literal.rs"));
}
mod pid {
    include!(concat!(env!("OUT_DIR"), "/bench_pid.rs"));
}

mod measure;

use ballplate_control::{Averaging, ControlLoop, LoopConfig};
use ballplate_firmware::gains;
use cortex_m_rt::entry;
use cortex_m_semihosting::debug;
use panic_halt as _;

// The synthetic input and the schedule assume the flown design's period.
const _: () =
    assert!(mpc3_literal::TS == gains::TS && lqr2::TS == gains::TS && pid::TS == gains::TS);

#[entry]
fn main() -> ! {
    let per_insn = measure::start();
    let mut median = gains::LOOP_CONFIG;
    median.filters.averaging = Averaging::Median;
    bench(gains::PRESET, "reduced", &gains::LOOP_CONFIG, per_insn);
    bench(gains::PRESET, "median", &median, per_insn);
    bench(
        mpc3_literal::PRESET,
        "literal",
        &mpc3_literal::LOOP_CONFIG,
        per_insn,
    );
    bench(lqr2::PRESET, "", &lqr2::LOOP_CONFIG, per_insn);
    bench(pid::PRESET, "", &pid::LOOP_CONFIG, per_insn);

    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}

/// Runs the preset of `config` (the loop around the preset enum, as the `ballplate` and `pil`
/// images fly it).
#[inline(never)]
fn bench(preset: &str, variant: &str, config: &LoopConfig, per_insn: f32) {
    measure::bench_loop(preset, variant, config, ControlLoop::new(*config), per_insn);
}
