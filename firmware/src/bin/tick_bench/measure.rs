//! What both tick benches share: the clock set-up and its calibration, the synthetic panel
//! input, the measurement of one loop and the digest of its outputs.
//!
//! QEMU models no DWT cycle counter and no pipeline, so cycles cannot be measured there.
//! With `-icount shift=0` its virtual clock advances a fixed step per executed instruction;
//! SysTick runs on that clock, so SysTick ticks, calibrated against a loop of known length,
//! count instructions. See firmware/README.md for the command line.

use ballplate_control::wire::encode_tick;
use ballplate_control::{ControlLaw, ControlLoop, LoopConfig};
use ballplate_firmware::SAMPLES_PER_PERIOD;
use ballplate_firmware::schedule::setpoint_at_tick;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::{DWT, SYST};
use cortex_m_semihosting::hprintln;

/// Ticks per controller: 20 s of the schedule, two set-point changes.
const TICKS: u32 = 400;
/// Iterations of the calibration loop (two instructions each).
const CALIBRATION_LOOPS: u32 = 1_000_000;

/// Starts the counters, prints the calibration and the table's header; returns SysTick ticks
/// per instruction.
pub fn start() -> f32 {
    let per_insn = start_clock();
    hprintln!("controller        insns/tick mean        max  DWT cycles max  output digest");
    per_insn
}

/// Starts the counters and prints the calibration; returns SysTick ticks per instruction.
pub fn start_clock() -> f32 {
    let mut cp = cortex_m::Peripherals::take().unwrap();
    cp.DCB.enable_trace();
    cp.DWT.enable_cycle_counter();
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(0x00FF_FFFF);
    cp.SYST.clear_current();
    cp.SYST.enable_counter();
    let per_insn = systick_per_instruction();
    hprintln!(
        "calibration: {} SysTick ticks per 1000 instructions",
        (per_insn * 1000.0) as u32
    );
    per_insn
}

/// Runs `TICKS` ticks of `control`, the loop around any law, on a synthetic ball path (in the
/// panel calibration of `config`) and prints mean and worst instruction counts and a digest
/// of every output.
#[inline(never)]
pub fn bench_loop<L: ControlLaw>(
    preset: &str,
    variant: &str,
    config: &LoopConfig,
    mut control: ControlLoop<L>,
    per_insn: f32,
) {
    let mut samples = [[0.0f32; 2]; SAMPLES_PER_PERIOD];
    let (mut sum, mut max, mut dwt_max) = (0u64, 0u32, 0u32);
    let mut digest = Fnv1a::new();
    for k in 0..TICKS {
        synthetic_samples(config, k, &mut samples);
        let setpoint = setpoint_at_tick(k);
        let (s0, d0) = (SYST::get_current(), DWT::cycle_count());
        // black_box: the whole tick is computed here, between the two clock readings.
        let out = core::hint::black_box(control.tick(&samples, setpoint));
        let (s1, d1) = (SYST::get_current(), DWT::cycle_count());
        // Every output word, so a change to the tick that alters any bit shows in the digest.
        encode_tick(&out).iter().for_each(|&w| digest.word(w));
        // SysTick counts down and wraps at 24 bits.
        let ticks = s0.wrapping_sub(s1) & 0x00FF_FFFF;
        sum += u64::from(ticks);
        max = max.max(ticks);
        dwt_max = dwt_max.max(d1.wrapping_sub(d0));
    }
    let mean = sum as f32 / TICKS as f32 / per_insn;
    let worst = max as f32 / per_insn;
    hprintln!(
        "{:<6} {:<9} {:>10} {:>10} {:>10}       {:016x}",
        preset,
        variant,
        mean as u32,
        worst as u32,
        dwt_max,
        digest.0
    );
}

/// FNV-1a over 32-bit words: a digest of all outputs of one run, to compare two builds.
pub struct Fnv1a(pub u64);

impl Fnv1a {
    pub fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    pub fn word(&mut self, w: u32) {
        for b in w.to_le_bytes() {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// SysTick ticks per executed instruction, from a loop of exactly two instructions per pass.
fn systick_per_instruction() -> f32 {
    let s0 = SYST::get_current();
    // SAFETY: a register-only countdown loop; touches no memory.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {n}, #1",
            "bne 2b",
            n = inout(reg) CALIBRATION_LOOPS => _,
            options(nomem, nostack),
        );
    }
    let s1 = SYST::get_current();
    let ticks = s0.wrapping_sub(s1) & 0x00FF_FFFF;
    ticks as f32 / (2 * CALIBRATION_LOOPS) as f32
}

/// A ball sliding back and forth (triangle waves, 4 s and 6 s per sweep, ±40 mm and ±30 mm)
/// read 50 times a period, with every 9th sample a dropout and every 23rd a false far reading,
/// so the no-touch hold and the jump rejection both run.
pub fn synthetic_samples(config: &LoopConfig, k: u32, out: &mut [[f32; 2]]) {
    let cal = &config.calibration;
    let n = out.len() as u32;
    for (i, s) in out.iter_mut().enumerate() {
        let j = k * n + i as u32;
        let idx = i as u32 + k;
        if idx.is_multiple_of(9) {
            *s = [0.0, 0.0];
            continue;
        }
        let t = j as f32 * (0.05 / n as f32);
        let pos = [0.040 * triangle(t, 4.0), 0.030 * triangle(t, 6.0)];
        let mut counts = [0.0f32; 2];
        for a in 0..2 {
            counts[a] = cal.count_at_centre[a] + pos[a] / cal.metres_per_count[a];
        }
        if idx.is_multiple_of(23) {
            counts[0] = cal.full_scale_counts - 100.0;
        }
        *s = counts;
    }
}

/// A triangle wave in [−1, 1] with the given period.
fn triangle(t: f32, period: f32) -> f32 {
    let phase = t / period - (t / period) as u32 as f32;
    if phase < 0.5 {
        4.0 * phase - 1.0
    } else {
        3.0 - 4.0 * phase
    }
}
