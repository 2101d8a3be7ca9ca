//! A loop configuration and a tick's output as flat lists of 32-bit words, for handing them
//! across a boundary that carries no Rust types: the processor-in-the-loop link between the
//! twin and the firmware image in the emulator. Floats travel as their IEEE-754 bits, so
//! nothing is rounded on the way.

use crate::config::*;
use crate::filters::FilteredPosition;
use crate::supervision::LoopFlags;
use crate::tick::TickOutput;

/// Words of the largest configuration (the literal MPC law at N_MAX).
pub const CONFIG_WORDS_MAX: usize = 69 + 2 * STATE_ROWS_MAX * 4 + 2 * OUTPUT_ROWS_MAX;
/// Words of one [`TickOutput`].
pub const TICK_WORDS: usize = 16;

struct Writer<'a> {
    out: &'a mut [u32],
    at: usize,
    ok: bool,
}

impl Writer<'_> {
    fn word(&mut self, w: u32) {
        match self.out.get_mut(self.at) {
            Some(slot) => *slot = w,
            None => self.ok = false,
        }
        self.at += 1;
    }
    fn f(&mut self, v: f32) {
        self.word(v.to_bits());
    }
    fn fs(&mut self, v: &[f32]) {
        v.iter().for_each(|&x| self.f(x));
    }
}

struct Reader<'a> {
    words: &'a [u32],
    at: usize,
}

impl Reader<'_> {
    fn word(&mut self) -> Option<u32> {
        let w = *self.words.get(self.at)?;
        self.at += 1;
        Some(w)
    }
    fn f(&mut self) -> Option<f32> {
        self.word().map(f32::from_bits)
    }
    fn fs<const N: usize>(&mut self) -> Option<[f32; N]> {
        let mut out = [0.0; N];
        for v in out.iter_mut() {
            *v = self.f()?;
        }
        Some(out)
    }
    fn u16(&mut self) -> Option<u16> {
        u16::try_from(self.word()?).ok()
    }
}

/// Writes `cfg` into `out`; the number of words, or `None` if `out` is too short.
pub fn encode_config(cfg: &LoopConfig, out: &mut [u32]) -> Option<usize> {
    let mut w = Writer {
        out,
        at: 0,
        ok: true,
    };
    let m = &cfg.model;
    m.a.iter().for_each(|r| w.fs(r));
    m.b.iter().for_each(|r| w.fs(r));
    m.c.iter().for_each(|r| w.fs(r));
    w.f(m.ts);
    let c = &cfg.calibration;
    w.fs(&c.count_at_centre);
    w.fs(&c.metres_per_count);
    w.f(c.full_scale_counts);
    w.word(match cfg.filters.averaging {
        Averaging::Mean => 0,
        Averaging::Median => 1,
    });
    w.f(cfg.filters.jump_threshold_m);
    w.word(u32::from(cfg.filters.reacquire_after));
    cfg.kalman.l.iter().for_each(|r| w.fs(r));
    let k = &cfg.constraints;
    for v in [k.u_min, k.u_max, k.du_min, k.du_max] {
        w.fs(&v);
    }
    let p = &cfg.pwm;
    w.f(p.ticks_per_degree);
    w.fs(&p.offset);
    p.min_ticks
        .iter()
        .chain(&p.max_ticks)
        .for_each(|&t| w.word(u32::from(t)));
    let sv = &cfg.supervision;
    w.word(u32::from(sv.level_after_unseen_periods));
    w.word(u32::from(sv.dead_axis_after_periods));
    match &cfg.controller {
        ControllerGains::OpenLoop => w.word(0),
        ControllerGains::Pid(g) => {
            // The firmware's PID (the estimate's velocity, conditional integration) keeps its
            // words as they were (tag 1), and the derivative on the measurement its tag 5; any
            // other reading is tag 6 with its derivative and integral after the gains.
            let standard = g.integral == PidIntegral::ConditionalIntegration;
            let tag = match g.derivative {
                PidDerivative::Estimate if standard => 1,
                PidDerivative::Measurement if standard => 5,
                _ => 6,
            };
            w.word(tag);
            g.axes.iter().for_each(|a| w.fs(&[a.k, a.ti, a.td]));
            if tag == 6 {
                w.word(match g.derivative {
                    PidDerivative::Estimate => 0,
                    PidDerivative::Measurement => 1,
                    PidDerivative::EstimateDifference => 2,
                });
                w.word(match g.integral {
                    PidIntegral::ConditionalIntegration => 0,
                    PidIntegral::ResetAtStep => 1,
                });
            }
        }
        ControllerGains::StateFeedback(g) => {
            w.word(2);
            g.k.iter().for_each(|r| w.fs(r));
        }
        ControllerGains::Mpc(MpcLaw::Reduced(r)) => {
            w.word(3);
            r.k_sp.iter().for_each(|row| w.fs(row));
            r.k_x.iter().for_each(|row| w.fs(row));
            r.k_v.iter().for_each(|row| w.fs(row));
        }
        ControllerGains::Mpc(MpcLaw::Literal(l)) => {
            w.word(4);
            let n = l.n.min(N_MAX);
            w.word(n as u32);
            l.a_tilde[..4 * n].iter().for_each(|r| w.fs(r));
            l.v[..4 * n].iter().for_each(|r| w.fs(r));
            l.k_nu.iter().for_each(|r| w.fs(&r[..2 * n]));
        }
    }
    w.ok.then_some(w.at)
}

/// Reads a configuration written by [`encode_config`]; `None` for a malformed list.
pub fn decode_config(words: &[u32]) -> Option<LoopConfig> {
    let mut config = LoopConfig::EMPTY;
    decode_config_into(words, &mut config).then_some(config)
}

/// [`decode_config`] into `out`, in place: a microcontroller reads the literal MPC law's
/// 12 kB without a second copy on its stack. `false` for a malformed list (`out` is then
/// partly written).
pub fn decode_config_into(words: &[u32], out: &mut LoopConfig) -> bool {
    decode_into(words, out).is_some()
}

fn decode_into(words: &[u32], out: &mut LoopConfig) -> Option<()> {
    let mut r = Reader { words, at: 0 };
    let a = [r.fs()?, r.fs()?, r.fs()?, r.fs()?];
    let b = [r.fs()?, r.fs()?, r.fs()?, r.fs()?];
    let c = [r.fs()?, r.fs()?];
    let model = DiscreteModel {
        a,
        b,
        c,
        ts: r.f()?,
    };
    let calibration = PanelCalibration {
        count_at_centre: r.fs()?,
        metres_per_count: r.fs()?,
        full_scale_counts: r.f()?,
    };
    let averaging = match r.word()? {
        0 => Averaging::Mean,
        1 => Averaging::Median,
        _ => return None,
    };
    let filters = FilterConfig {
        averaging,
        jump_threshold_m: r.f()?,
        reacquire_after: r.u16()?,
    };
    let kalman = KalmanConfig {
        l: [r.fs()?, r.fs()?, r.fs()?, r.fs()?],
    };
    let constraints = Constraints {
        u_min: r.fs()?,
        u_max: r.fs()?,
        du_min: r.fs()?,
        du_max: r.fs()?,
    };
    let pwm = PwmScaling {
        ticks_per_degree: r.f()?,
        offset: r.fs()?,
        min_ticks: [r.u16()?, r.u16()?],
        max_ticks: [r.u16()?, r.u16()?],
    };
    let supervision = Supervision {
        level_after_unseen_periods: r.u16()?,
        dead_axis_after_periods: r.u16()?,
    };
    // The literal MPC law's rows are read into place: built apart and moved in, its 12 kB
    // would be on a microcontroller's stack two or three times.
    let config = out;
    config.model = model;
    config.calibration = calibration;
    config.filters = filters;
    config.kalman = kalman;
    config.constraints = constraints;
    config.pwm = pwm;
    config.supervision = supervision;
    config.controller = ControllerGains::OpenLoop;
    match r.word()? {
        0 => {}
        tag @ (1 | 5 | 6) => {
            let mut axes = [PidAxis {
                k: 0.0,
                ti: 0.0,
                td: 0.0,
            }; 2];
            for a in axes.iter_mut() {
                let [k, ti, td] = r.fs()?;
                *a = PidAxis { k, ti, td };
            }
            let (derivative, integral) = match tag {
                5 => (
                    PidDerivative::Measurement,
                    PidIntegral::ConditionalIntegration,
                ),
                6 => (
                    match r.word()? {
                        0 => PidDerivative::Estimate,
                        1 => PidDerivative::Measurement,
                        2 => PidDerivative::EstimateDifference,
                        _ => return None,
                    },
                    match r.word()? {
                        0 => PidIntegral::ConditionalIntegration,
                        1 => PidIntegral::ResetAtStep,
                        _ => return None,
                    },
                ),
                _ => (PidDerivative::Estimate, PidIntegral::ConditionalIntegration),
            };
            config.controller = ControllerGains::Pid(PidGains {
                axes,
                derivative,
                integral,
            });
        }
        2 => {
            config.controller = ControllerGains::StateFeedback(StateFeedbackGains {
                k: [r.fs()?, r.fs()?],
            });
        }
        3 => {
            config.controller = ControllerGains::Mpc(MpcLaw::Reduced(MpcReduced {
                k_sp: [r.fs()?, r.fs()?],
                k_x: [r.fs()?, r.fs()?],
                k_v: [r.fs()?, r.fs()?],
            }));
        }
        4 => {
            let n = r.word()? as usize;
            if n > N_MAX {
                return None;
            }
            config.controller = ControllerGains::Mpc(MpcLaw::Literal(MpcLiteral {
                n,
                a_tilde: [[0.0; 4]; STATE_ROWS_MAX],
                v: [[0.0; 4]; STATE_ROWS_MAX],
                k_nu: [[0.0; OUTPUT_ROWS_MAX]; 2],
            }));
            let ControllerGains::Mpc(MpcLaw::Literal(l)) = &mut config.controller else {
                return None;
            };
            for row in l.a_tilde[..4 * n].iter_mut() {
                *row = r.fs()?;
            }
            for row in l.v[..4 * n].iter_mut() {
                *row = r.fs()?;
            }
            for row in l.k_nu.iter_mut() {
                for v in row[..2 * n].iter_mut() {
                    *v = r.f()?;
                }
            }
        }
        _ => return None,
    }
    // Trailing words mean the two ends disagree on the layout.
    (r.at == words.len()).then_some(())
}

/// The words of a tick's output: compare values, u, filtered position (NaN = none),
/// no-touch and rejected counts, estimate (NaN = none yet), the supervision flags and the
/// per-axis no-touch counts.
pub fn encode_tick(t: &TickOutput) -> [u32; TICK_WORDS] {
    let nan = f32::NAN.to_bits();
    let est = t.estimate;
    [
        u32::from(t.compare[0]),
        u32::from(t.compare[1]),
        t.u[0].to_bits(),
        t.u[1].to_bits(),
        t.filtered.position[0].map_or(nan, f32::to_bits),
        t.filtered.position[1].map_or(nan, f32::to_bits),
        u32::from(t.filtered.no_touch),
        u32::from(t.filtered.rejected),
        u32::from(est.is_some()),
        est.map_or(nan, |x| x[0].to_bits()),
        est.map_or(nan, |x| x[1].to_bits()),
        est.map_or(nan, |x| x[2].to_bits()),
        est.map_or(nan, |x| x[3].to_bits()),
        u32::from(t.flags.bits()),
        u32::from(t.filtered.no_touch_axis[0]),
        u32::from(t.filtered.no_touch_axis[1]),
    ]
}

/// Reads what [`encode_tick`] wrote.
pub fn decode_tick(w: &[u32; TICK_WORDS]) -> Option<TickOutput> {
    let f = |i: usize| f32::from_bits(w[i]);
    let pos = |i: usize| Some(f(i)).filter(|v| !v.is_nan());
    Some(TickOutput {
        compare: [u16::try_from(w[0]).ok()?, u16::try_from(w[1]).ok()?],
        u: [f(2), f(3)],
        filtered: FilteredPosition {
            position: [pos(4), pos(5)],
            no_touch: u16::try_from(w[6]).ok()?,
            no_touch_axis: [u16::try_from(w[14]).ok()?, u16::try_from(w[15]).ok()?],
            rejected: u16::try_from(w[7]).ok()?,
        },
        estimate: (w[8] == 1).then(|| [f(9), f(10), f(11), f(12)]),
        flags: LoopFlags::from_bits(u8::try_from(w[13]).ok()?),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base(controller: ControllerGains) -> LoopConfig {
        LoopConfig {
            model: DiscreteModel {
                a: [
                    [1.0, 0.05, 0.0, 0.0],
                    [0.0, 1.0, 0.0, 0.0],
                    [0.0, 0.0, 1.0, 0.05],
                    [0.0, 0.0, 0.0, 1.0],
                ],
                b: [[0.001, 0.0], [0.05, 0.0], [0.0, 0.0016], [0.0, 0.062]],
                c: [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]],
                ts: 0.05,
            },
            calibration: PanelCalibration::paper(),
            filters: FilterConfig {
                averaging: Averaging::Median,
                ..FilterConfig::paper()
            },
            kalman: KalmanConfig {
                l: [[0.6, 0.0], [7.2, 0.0], [0.0, 0.6], [0.0, 7.2]],
            },
            controller,
            constraints: Constraints::paper(),
            pwm: PwmScaling::PAPER,
            supervision: Supervision {
                level_after_unseen_periods: 7,
                dead_axis_after_periods: 300,
            },
        }
    }

    #[test]
    fn every_controller_round_trips() {
        let mut lit = MpcLiteral {
            n: N_MAX,
            a_tilde: [[0.0; 4]; STATE_ROWS_MAX],
            v: [[0.0; 4]; STATE_ROWS_MAX],
            k_nu: [[0.0; OUTPUT_ROWS_MAX]; 2],
        };
        for (i, row) in lit.a_tilde.iter_mut().enumerate() {
            *row = [i as f32, -(i as f32), 0.5, f32::INFINITY];
        }
        lit.v[7] = [1.0, 2.0, 3.0, 4.0];
        lit.k_nu[1][OUTPUT_ROWS_MAX - 1] = -3.25;
        let pid = |derivative, integral| {
            ControllerGains::Pid(PidGains {
                axes: [PidAxis {
                    k: 0.09,
                    ti: f32::INFINITY,
                    td: 0.6,
                }; 2],
                derivative,
                integral,
            })
        };
        let conditional = PidIntegral::ConditionalIntegration;
        let controllers = [
            ControllerGains::OpenLoop,
            pid(PidDerivative::Estimate, conditional),
            pid(PidDerivative::Measurement, conditional),
            pid(PidDerivative::EstimateDifference, conditional),
            pid(PidDerivative::Estimate, PidIntegral::ResetAtStep),
            pid(PidDerivative::Measurement, PidIntegral::ResetAtStep),
            ControllerGains::StateFeedback(StateFeedbackGains {
                k: [[2.5, 2.2, 0.0, 0.0], [0.0, 0.0, 2.4, 1.9]],
            }),
            ControllerGains::Mpc(MpcLaw::Reduced(MpcReduced {
                k_sp: [[0.9, 0.0], [0.0, 0.3]],
                k_x: [[0.9, 0.7, 0.0, 0.0], [0.0, 0.0, 0.3, 0.33]],
                k_v: [[14.1, 5.3, 0.0, 0.0], [0.0, 0.0, 6.6, 4.0]],
            })),
            ControllerGains::Mpc(MpcLaw::Literal(lit)),
        ];
        let mut words = [0u32; CONFIG_WORDS_MAX];
        for c in controllers {
            let cfg = base(c);
            let n = encode_config(&cfg, &mut words).unwrap();
            assert_eq!(decode_config(&words[..n]), Some(cfg));
            // One word short or one too many is refused, not misread.
            assert_eq!(decode_config(&words[..n - 1]), None);
            assert_eq!(decode_config(&words[..n + 1]), None);
        }
    }

    #[test]
    fn a_short_buffer_is_refused() {
        let mut words = [0u32; 10];
        assert_eq!(
            encode_config(&base(ControllerGains::OpenLoop), &mut words),
            None
        );
    }

    #[test]
    fn tick_output_round_trips_with_missing_parts() {
        for (pos, est, flags) in [
            ([Some(0.01), None], None, 0b010),
            (
                [Some(-0.02), Some(0.03)],
                Some([1.0, 2.0, 3.0, -4.0]),
                0b101,
            ),
        ] {
            let t = TickOutput {
                compare: [1150, 1300],
                u: [0.1, -0.2],
                filtered: FilteredPosition {
                    position: pos,
                    no_touch: 3,
                    no_touch_axis: [2, 3],
                    rejected: 1,
                },
                estimate: est,
                flags: LoopFlags::from_bits(flags),
            };
            assert_eq!(decode_tick(&encode_tick(&t)), Some(t));
        }
    }
}
