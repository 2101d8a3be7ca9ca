//! A learned policy's tick on the M4 (`ControlLoop<PolicyLaw>`: the flown MPC3 design's
//! filters, Kalman gain and limits around a network): a linear map (the random-search
//! baseline's shape), and a network of 16 tanh units (`libm::tanhf`) before its linear
//! output, the largest hidden layer the core holds beside one more. The weights are fixed
//! numbers of the right size; the count depends on the shapes, not on the values (but for
//! tanhf's few branches). A separate image, so that it changes nothing of how the flown tick
//! is inlined.
#![no_std]
#![no_main]

#[path = "tick_bench/measure.rs"]
mod measure;

use ballplate_control::controllers::policy::{
    Activation, Mlp, OBSERVATION_LEN, PolicyLaw, WIDTH_MAX,
};
use ballplate_control::{ControlLoop, LoopConfig};
use ballplate_firmware::gains;
use cortex_m_rt::entry;
use cortex_m_semihosting::debug;
use panic_halt as _;

#[entry]
fn main() -> ! {
    let per_insn = measure::start();
    let config = gains::LOOP_CONFIG;
    linear(&config, per_insn);
    tanh16(&config, per_insn);
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}

/// Weights of order 0.1 that vary with their place.
fn weight(r: usize, c: usize) -> f32 {
    ((r * 7 + c * 3) % 11) as f32 * 0.02 - 0.1
}

#[inline(never)]
fn linear(config: &LoopConfig, per_insn: f32) {
    let mut net = Mlp::empty();
    let ok = net.push_layer(2, OBSERVATION_LEN, weight, |_| 0.0, Activation::Linear);
    if let (Ok(()), Ok(net)) = (ok, net.finish()) {
        let lp = ControlLoop::with_law(config.settings(), PolicyLaw::new(net));
        measure::bench_loop("policy", "linear", config, lp, per_insn);
    }
}

#[inline(never)]
fn tanh16(config: &LoopConfig, per_insn: f32) {
    let mut net = Mlp::empty();
    let a = net.push_layer(
        WIDTH_MAX,
        OBSERVATION_LEN,
        weight,
        |r| r as f32 * 0.01,
        Activation::Tanh,
    );
    let b = net.push_layer(2, WIDTH_MAX, weight, |_| 0.0, Activation::Linear);
    if let (Ok(()), Ok(()), Ok(net)) = (a, b, net.finish()) {
        let lp = ControlLoop::with_law(config.settings(), PolicyLaw::new(net));
        measure::bench_loop("policy", "tanh-16", config, lp, per_insn);
    }
}
