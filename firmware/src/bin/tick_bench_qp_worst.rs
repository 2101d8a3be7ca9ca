//! The pieces of the constrained MPC's bound on the M4: what one solve costs before its
//! first active-set change (the setup), what each change costs, and what the tick costs
//! outside its two solves, so that setup + `MAX_QP_STEPS` × the dearest change, per axis,
//! bounds a solve whatever its numbers (firmware/README.md, "The constrained MPC on the M4").
//!
//! A solve capped at s changes stops at the same test as one capped at s − 1, one change
//! later, so the difference of their instruction counts is the cost of change s exactly
//! (with the violation scan that follows an add). Each count is the mean of `REPS` calls,
//! which makes SysTick's grain of 6 instructions (168 MHz on QEMU's 1 ns per instruction)
//! a fraction of one.
//!
//! Cases: the QPs of `tick_bench_qp`'s path at ±5° and 1° per period, rebuilt from each
//! tick's report; MPC3's axis problems at inputs that need the most changes found;
//! problems of the same size (5 moves, 10 rows) that need more changes than the cap;
//! one built for the longer branches of the setup and the first change; random ones.
#![no_std]
#![no_main]

// Only the clock and the synthetic input of the tick benches are used here.
#[allow(dead_code)]
#[path = "tick_bench/measure.rs"]
mod measure;

#[allow(dead_code)]
mod mpc3_qp {
    include!(concat!(env!("OUT_DIR"), "/bench_mpc3_qp.rs"));
}

use ballplate_control::controllers::constrained_mpc::{
    ConstrainedMpc, LIMIT_TOLERANCE_RAD, MAX_QP_STEPS, axis_problem,
};
use ballplate_control::qp::{QP_N_MAX, Qp, QpStatus, solve};
use ballplate_control::wire::encode_tick;
use ballplate_control::{Constraints, ControlLoop, LoopConfig};
use ballplate_firmware::SAMPLES_PER_PERIOD;
use ballplate_firmware::gains;
use ballplate_firmware::schedule::setpoint_at_tick;
use core::hint::black_box;
use cortex_m::peripheral::SYST;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprint, hprintln};
use panic_halt as _;

// The synthetic input and the schedule assume the flown design's period.
const _: () = assert!(mpc3_qp::TS == gains::TS);

/// Calls per count.
const REPS: u32 = 8;
/// Ticks of the path, as `tick_bench_qp`.
const TICKS: u32 = 400;
/// A cap no problem here reaches: the solve's own end.
const UNCAPPED: u32 = 1000;
/// The axis problem's size: MPC3's control horizon and its two rows per move.
const N: usize = 5;
const ROWS: usize = 2 * N;

/// Problems of MPC3's size that need more active-set changes than the cap (65, 63 and 63),
/// found by a hill climb on the step count: the unconstrained optimum in 32nds, then per row
/// aᵢ in 32nds, its centre cᵢ and half-width wᵢ in 128ths (cᵢ − wᵢ ≤ aᵢ·z ≤ cᵢ + wᵢ); H is
/// MPC3's x-axis Hessian, so J is dense as in the loop's own QPs.
const OVER_CAP: [([i8; N], [[i8; N + 2]; ROWS]); 3] = [
    (
        [-6, 32, 32, -32, 32],
        [
            [6, -8, -4, 16, 14, 3, 10],
            [-32, 32, -32, -32, 12, 4, 19],
            [-19, 7, -4, -32, -32, 23, 4],
            [32, -13, -16, 16, 21, -20, 7],
            [-32, 32, 32, -32, -19, -1, 33],
            [12, 32, 15, 14, 2, -13, 33],
            [-13, -14, -32, -17, -25, 12, 8],
            [32, -11, 22, 2, 32, -27, 16],
            [-32, -16, -32, 32, 32, -26, 13],
            [32, 32, -32, 32, -14, 32, 33],
        ],
    ),
    (
        [-32, 32, 32, 32, 32],
        [
            [28, -8, -17, 3, 1, -22, 4],
            [-4, 19, 21, -12, -26, 29, 20],
            [-32, 24, 4, 32, -26, -18, 33],
            [-11, -14, -12, 10, 22, 5, 1],
            [-8, 32, 16, -32, -24, -1, 4],
            [32, -32, 29, 32, -32, 32, 18],
            [-24, -15, 8, -11, -32, -15, 33],
            [-32, 10, 16, 18, -32, 15, 33],
            [12, -18, -23, -10, -5, -19, 8],
            [32, -8, 32, 7, -32, -9, 33],
        ],
    ),
    (
        [-32, 11, 32, 32, 32],
        [
            [-20, -20, 13, -1, 18, -9, 25],
            [-19, -12, -20, -8, -32, 21, 19],
            [-1, 15, -15, 4, 32, -28, 2],
            [13, 32, -32, 5, 20, -14, 26],
            [13, -16, 6, -7, 32, 10, 33],
            [2, 8, -4, 9, -32, -32, 33],
            [32, -32, -4, 32, -32, 32, 16],
            [31, -13, 13, 27, 18, 4, 5],
            [-32, -26, -32, 21, 32, 10, 33],
            [-25, -29, 23, -5, 32, 32, 3],
        ],
    ),
];

/// MPC3's x-axis problem at ±5° and 1° per period where it needs the most changes found by
/// a hill climb over its inputs (21): Δu* in 64ths of a radian, u(k−1) in 64ths of 5°.
const MPC_MOST: [([i8; N], i8); 2] = [([-45, -27, 7, 54, 64], -2), ([44, 22, -6, -54, -64], 30)];

/// The largest of each piece over the cases.
#[derive(Clone, Copy, Default)]
struct Pieces {
    /// Solves measured.
    qps: u32,
    /// Most changes a solve made uncapped.
    most_steps: u32,
    /// Solves that reach the cap.
    capped: u32,
    /// A solve stopped at its first change: the checks, H's factor, the first scan.
    setup: f32,
    /// The first change (always an add to an empty active set).
    first: f32,
    /// Any change.
    step: f32,
    /// A whole solve at the cap.
    solve: f32,
}

impl Pieces {
    fn merge(&mut self, o: &Pieces) {
        self.qps += o.qps;
        self.most_steps = self.most_steps.max(o.most_steps);
        self.capped += o.capped;
        self.setup = self.setup.max(o.setup);
        self.first = self.first.max(o.first);
        self.step = self.step.max(o.step);
        self.solve = self.solve.max(o.solve);
    }

    fn print(&self, case: &str) {
        hprintln!(
            "{:<14} {:>5} {:>6} {:>7} {:>7} {:>7} {:>7} {:>9}",
            case,
            self.qps,
            self.most_steps,
            self.capped,
            up(self.setup),
            up(self.first),
            up(self.step),
            up(self.solve)
        );
    }
}

#[entry]
fn main() -> ! {
    let per_insn = measure::start_clock();
    hprintln!("case             QPs  steps  capped   setup  step 1    step  solve@40");
    let mut all = Pieces::default();
    let tight = tight_limits();
    let gains = &mpc3_qp::QP_GAINS;

    let rest = path(&tight, per_insn, &mut all);

    let mut most = Pieces::default();
    for (z, u_prev) in MPC_MOST {
        let z0 = scaled(&z, 64.0);
        let u_prev = tight.u_max[0] * (f32::from(u_prev) / 64.0);
        let qp = axis_problem(gains, &z0, u_prev, &tight, 0);
        most.merge(&pieces(&qp, &z0, per_insn, None));
    }
    most.print("mpc-most");
    all.merge(&most);

    let mut over = Pieces::default();
    for (i, (z, rows)) in OVER_CAP.iter().enumerate() {
        let z0 = scaled(z, 32.0);
        let mut qp = with_hessian(&gains.hessian[0], &z0);
        for row in rows {
            let a = scaled(&[row[0], row[1], row[2], row[3], row[4]], 32.0);
            let (c, w) = (i16::from(row[5]), i16::from(row[6]));
            qp.push_row(&a[..N], f32::from(c - w) / 128.0, f32::from(c + w) / 128.0);
        }
        // The first one's changes one by one: an add (with the scan after it) against a drop.
        over.merge(&pieces(
            &qp,
            &z0,
            per_insn,
            (i == 0).then_some("over-cap-1"),
        ));
    }
    over.print("over-cap");
    all.merge(&over);

    let branches = pieces(&longest_branches(), &[0.0; QP_N_MAX], per_insn, None);
    branches.print("branches");
    all.merge(&branches);

    let mut random = Pieces::default();
    let mut rng = XorShift(0x2545_f491);
    for k in 0..RANDOM {
        let (qp, z0) = random_problem(&mut rng, &gains.hessian[(k % 2) as usize]);
        random.merge(&pieces(&qp, &z0, per_insn, None));
    }
    random.print("random");
    all.merge(&random);

    all.print("all");
    let (setup, step, rest) = (up(all.setup), up(all.step), up(rest));
    let axis = setup + MAX_QP_STEPS * step;
    hprintln!(
        "bound setup {} step {} cap {} axis {} rest {} tick {}",
        setup,
        step,
        MAX_QP_STEPS,
        axis,
        rest,
        rest + 2 * axis
    );
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}

/// ±5° and 1° per period, as `tick_bench_qp`'s "qp-5".
fn tight_limits() -> Constraints {
    let (u, du) = (5.0f32.to_radians(), 1.0f32.to_radians());
    Constraints {
        u_min: [-u, -u],
        u_max: [u, u],
        du_min: [-du, -du],
        du_max: [du, du],
    }
}

/// `tick_bench_qp`'s "qp-5" path: prints its tick's mean and largest with the digest of its
/// outputs (which the two images share), then the QPs' pieces, each rebuilt from the tick's
/// report and solved again; returns the largest tick less its solves.
#[inline(never)]
fn path(tight: &Constraints, per_insn: f32, all: &mut Pieces) -> f32 {
    let mut config: LoopConfig = mpc3_qp::LOOP_CONFIG;
    config.constraints = *tight;
    let gains = &mpc3_qp::QP_GAINS;
    let mut lp = ControlLoop::with_law(config.settings(), ConstrainedMpc::new(*gains));
    let mut samples = [[0.0f32; 2]; SAMPLES_PER_PERIOD];
    let mut digest = measure::Fnv1a::new();
    let (mut sum, mut max, mut rest) = (0.0f32, 0.0f32, 0.0f32);
    let mut p = Pieces::default();
    for k in 0..TICKS {
        measure::synthetic_samples(&config, k, &mut samples);
        let setpoint = setpoint_at_tick(k);
        let s0 = SYST::get_current();
        let out = black_box(lp.tick(&samples, setpoint));
        let s1 = SYST::get_current();
        encode_tick(&out).iter().for_each(|&w| digest.word(w));
        let tick = (s0.wrapping_sub(s1) & 0x00FF_FFFF) as f32 / per_insn;
        sum += tick;
        max = max.max(tick);
        let report = lp.law().last_report();
        let mut solves = 0.0;
        for a in 0..2 {
            if !report.solved[a] {
                continue;
            }
            let z0 = report.unconstrained[a];
            let qp = axis_problem(gains, &z0, report.u_prev[a], tight, a);
            let one = pieces(&qp, &z0, per_insn, None);
            solves += one.solve;
            p.merge(&one);
        }
        rest = rest.max(tick - solves);
    }
    hprintln!(
        "path qp-5: tick mean {}, largest {}, outside the solves largest {}; digest {:016x}",
        up(sum / TICKS as f32),
        up(max),
        up(rest),
        digest.0
    );
    p.print("path");
    all.merge(&p);
    rest
}

/// The pieces of one problem: its setup, each change up to the cap, the capped solve.
#[inline(never)]
fn pieces(qp: &Qp, z0: &[f32; QP_N_MAX], per_insn: f32, each: Option<&str>) -> Pieces {
    let uncapped = solve(black_box(qp), z0, LIMIT_TOLERANCE_RAD, UNCAPPED);
    let capped = solve(black_box(qp), z0, LIMIT_TOLERANCE_RAD, MAX_QP_STEPS);
    let mut p = Pieces {
        qps: 1,
        most_steps: uncapped.steps,
        capped: u32::from(capped.status == QpStatus::StepLimit),
        ..Pieces::default()
    };
    // One cap past the last change: a solve that ends Infeasible fails in an attempt it does
    // not count.
    let last = (uncapped.steps + 1).min(MAX_QP_STEPS);
    let mut before = insns(qp, z0, 0, per_insn);
    p.setup = before;
    if let Some(case) = each {
        hprint!("changes {}:", case);
    }
    for s in 1..=last {
        let now = insns(qp, z0, s, per_insn);
        let change = now - before;
        if each.is_some() {
            hprint!(" {}", up(change));
        }
        if s == 1 {
            p.first = change;
        }
        p.step = p.step.max(change);
        before = now;
    }
    if each.is_some() {
        hprintln!();
    }
    p.solve = insns(qp, z0, MAX_QP_STEPS, per_insn);
    p
}

/// Instructions of one `solve` of `qp` capped at `cap` changes, the mean of `REPS` calls.
#[inline(never)]
fn insns(qp: &Qp, z0: &[f32; QP_N_MAX], cap: u32, per_insn: f32) -> f32 {
    let s0 = SYST::get_current();
    for _ in 0..REPS {
        // black_box: every call is made, none hoisted out of the loop.
        black_box(solve(
            black_box(qp),
            black_box(z0),
            LIMIT_TOLERANCE_RAD,
            black_box(cap),
        ));
    }
    let s1 = SYST::get_current();
    (s0.wrapping_sub(s1) & 0x00FF_FFFF) as f32 / per_insn / REPS as f32
}

/// A count rounded up, so that a bound made of them is one.
fn up(v: f32) -> u32 {
    let whole = v as u32;
    whole + u32::from(v > whole as f32)
}

/// Values in units of 1/`unit`, padded to the solver's capacity.
fn scaled(v: &[i8; N], unit: f32) -> [f32; QP_N_MAX] {
    let mut out = [0.0; QP_N_MAX];
    for (o, &x) in out.iter_mut().zip(v.iter()) {
        *o = f32::from(x) / unit;
    }
    out
}

/// A problem of `N` moves with Hessian `h` and unconstrained optimum `z0`: g = −H z0, summed
/// as `axis_problem` sums it.
fn with_hessian(h: &[[f32; QP_N_MAX]; QP_N_MAX], z0: &[f32; QP_N_MAX]) -> Qp {
    let mut qp = Qp::new(N);
    qp.h = *h;
    for (g, h_row) in qp.g.iter_mut().zip(qp.h.iter()).take(N) {
        let mut s = 0.0;
        for (h, z) in h_row.iter().zip(z0.iter()).take(N) {
            s -= h * z;
        }
        *g = s;
    }
    qp
}

/// A problem that takes the longer way at each data-dependent branch of the setup and of the
/// first change: H = I, the unconstrained optimum 0, rows 0-8 with crossed limits so that
/// their 18 sides are broken (side k by k + 1), row 9's upper side the most broken. Its
/// normal, −(1, …, 1), leaves the four rotations of the first add no zero to skip; the other
/// rows are orthogonal to it, so the scan after that add finds the 18 sides as they were and
/// picks an upper one, whose normal is negated (a lower one's is not: 11 instructions less).
fn longest_branches() -> Qp {
    let mut qp = Qp::new(N);
    let shifts = |v: [f32; N], k: usize| core::array::from_fn::<f32, N, _>(|i| v[(i + k) % N]);
    for i in 0..ROWS - 1 {
        let a = if i < 5 {
            shifts([1.0, 2.0, -3.0, 4.0, -4.0], i)
        } else {
            shifts([3.0, -1.0, 2.0, -5.0, 1.0], i - 5)
        };
        let k = (2 * i) as f32;
        qp.push_row(&a, k + 1.0, -(k + 2.0));
    }
    qp.push_row(&[1.0; N], -1000.0, -20.0);
    qp
}

/// Random problems of MPC3's size: dense rows in [−1, 1], limits around a random centre,
/// one row in eight crossed.
const RANDOM: u32 = 200;

fn random_problem(rng: &mut XorShift, h: &[[f32; QP_N_MAX]; QP_N_MAX]) -> (Qp, [f32; QP_N_MAX]) {
    let mut z0 = [0.0; QP_N_MAX];
    for v in z0.iter_mut().take(N) {
        *v = rng.unit();
    }
    let mut qp = with_hessian(h, &z0);
    for _ in 0..ROWS {
        let a: [f32; N] = core::array::from_fn(|_| rng.unit());
        let (c, w) = (0.5 * rng.unit(), 0.3 * rng.unit());
        // |w| mostly; a negative half-width crosses the row's limits.
        let w = if rng.0.is_multiple_of(8) {
            w
        } else {
            w.abs() + 0.01
        };
        qp.push_row(&a, c - w, c + w);
    }
    (qp, z0)
}

/// Marsaglia's xorshift32: the same problems on every run.
struct XorShift(u32);

impl XorShift {
    /// Uniform in [−1, 1), in steps of 2⁻²³.
    fn unit(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 >> 8) as f32 / (1u32 << 22) as f32 - 1.0
    }
}
