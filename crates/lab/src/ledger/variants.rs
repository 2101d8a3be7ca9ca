//! The ledger's variant runs: the loop changed as the paper says it tried (§4, §5), each on a
//! figure's scene and lab, and the claims judged on them. Nine runs beside the replay's nine:
//! the P controller at three gains, PID and PD with the derivative on the measurement, Fig. 5
//! with 25 samples per period, and PID, LQR2 and MPC3 (one of each of §4.2's three algorithms)
//! without the mean filter.

use super::entry::{Entry, VARIANTS};
use super::signals::{DEAD_BAND_DEG, larger, pair};
use super::table::{settles, total_ise};
use crate::metrics::Metrics;
use crate::scene::Scene;

/// How a variant changes its figure's scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Change {
    /// The P controller with gain K (°/mm) on both axes.
    ProportionalGain(f64),
    /// The PID's derivative on the filtered measurement instead of the Kalman estimate.
    DerivativeOnMeasurement,
    /// n panel samples per period for the mean filter (1: no mean filter).
    SamplesPerPeriod(usize),
}

/// One variant run: its name, the figure scene it changes, and the change.
#[derive(Clone, Copy, Debug)]
pub struct Variant {
    /// The run's name in the ledger (`p_k0.09`).
    pub name: &'static str,
    /// The figure scene's stem it starts from.
    pub figure: &'static str,
    /// The change.
    pub change: Change,
}

/// The P sweep's gains, °/mm: the PD's and PID's K = 0.09 (§5), a third of it and three times.
pub const P_GAINS: [f64; 3] = [0.03, 0.09, 0.27];

/// Samples per period of the "fewer samples" variant: half the paper's n = 50 (§4.2).
pub const FEWER_SAMPLES: usize = 25;

/// The variants, in ledger order.
pub const VARIANT_RUNS: [Variant; 9] = [
    Variant {
        name: "p_k0.03",
        figure: "fig09_pid",
        change: Change::ProportionalGain(P_GAINS[0]),
    },
    Variant {
        name: "p_k0.09",
        figure: "fig09_pid",
        change: Change::ProportionalGain(P_GAINS[1]),
    },
    Variant {
        name: "p_k0.27",
        figure: "fig09_pid",
        change: Change::ProportionalGain(P_GAINS[2]),
    },
    Variant {
        name: "pid_derivative_on_measurement",
        figure: "fig09_pid",
        change: Change::DerivativeOnMeasurement,
    },
    Variant {
        name: "pd_derivative_on_measurement",
        figure: "fig08_pd",
        change: Change::DerivativeOnMeasurement,
    },
    Variant {
        name: "mpc3_n25",
        figure: "fig05_mpc3",
        change: Change::SamplesPerPeriod(FEWER_SAMPLES),
    },
    Variant {
        name: "mpc3_no_mean_filter",
        figure: "fig05_mpc3",
        change: Change::SamplesPerPeriod(1),
    },
    Variant {
        name: "pid_no_mean_filter",
        figure: "fig09_pid",
        change: Change::SamplesPerPeriod(1),
    },
    Variant {
        name: "lqr2_no_mean_filter",
        figure: "fig11_lqr2",
        change: Change::SamplesPerPeriod(1),
    },
];

impl Change {
    /// `scene` with the change.
    pub fn apply(self, mut scene: Scene) -> Scene {
        match self {
            Change::ProportionalGain(k) => {
                let c = &mut scene.controller;
                c.preset = "p".into();
                c.k = Some([k, k]);
                c.ti = None;
                c.td = None;
                c.derivative = None;
            }
            Change::DerivativeOnMeasurement => {
                scene.controller.derivative = Some("measurement".into());
            }
            Change::SamplesPerPeriod(n) => scene.filters.samples_per_period = Some(n),
        }
        scene
    }
}

/// The variant scenes (name, scene) from the figure scenes (stem, scene) they change; a
/// variant whose figure is missing is left out.
pub fn scenes(figures: &[(String, Scene)]) -> Vec<(String, Scene)> {
    VARIANT_RUNS
        .iter()
        .filter_map(|v| {
            let (_, base) = figures.iter().find(|(stem, _)| stem == v.figure)?;
            let mut scene = v.change.apply(base.clone());
            scene.name = format!("{} ({})", scene.name, v.name);
            Some((v.name.to_string(), scene))
        })
        .collect()
}

/// A claim judged on variant runs; `signal` for the vibration, which a plant model must not
/// break either.
fn on_variants(e: Entry, signal: bool) -> Entry {
    Entry {
        signal,
        runs: VARIANTS,
        ..e
    }
}

/// The claims on the variant runs (name, metrics), against the figure runs (controller,
/// metrics); a claim whose runs are missing is left out.
pub fn entries(figures: &[(String, Metrics)], variants: &[(String, Metrics)]) -> Vec<Entry> {
    let fig = |name: &str| figures.iter().find(|(c, _)| c == name).map(|(_, m)| m);
    let var = |name: &str| variants.iter().find(|(c, _)| c == name).map(|(_, m)| m);
    let mut out = Vec::new();
    for (controller, section) in [("pid", "§5, Fig. 9"), ("pd", "§5, Fig. 8")] {
        let name = format!("{controller}_derivative_on_measurement");
        if let (Some(v), Some(k)) = (var(&name), fig(controller)) {
            let (dv, dk) = (larger(v.settled_rms_du_deg), larger(k.settled_rms_du_deg));
            let e = Entry::judged(
                section,
                &controller.to_uppercase(),
                "with the derivative on the measurement \"the derivative part causes the whole system to vibrate strongly, even when the ball reaches the set-points\"",
                "settled RMS Δu (larger axis), derivative on the measurement against on the Kalman estimate",
                "> 0.5° (the servo's dead band: the arm moves) and ≥ 2 × the estimate's: the estimate \"eliminates\" it",
                format!(
                    "{} vs on the estimate {}",
                    pair(v.settled_rms_du_deg, 2, "°"),
                    pair(k.settled_rms_du_deg, 2, "°")
                ),
                match (dv, dk) {
                    (Some(dv), Some(dk)) => dv > DEAD_BAND_DEG && dv >= 2.0 * dk,
                    _ => false,
                },
            );
            out.push(on_variants(e, true));
        }
    }
    let sweep: Vec<(f64, &Metrics)> = VARIANT_RUNS
        .iter()
        .filter_map(|v| match v.change {
            Change::ProportionalGain(k) => var(v.name).map(|m| (k, m)),
            _ => None,
        })
        .collect();
    if !sweep.is_empty() {
        let text: Vec<String> = sweep
            .iter()
            .map(|(k, m)| {
                let what = if !m.completed {
                    "the ball left the plate"
                } else if settles(m) {
                    "settles"
                } else {
                    "never settles"
                };
                format!("K {k}: {what}")
            })
            .collect();
        let e = Entry::judged(
            "§5",
            "P",
            "\"the P controller is unable to stabilize the system. Regardless of the used parameter K, the ball oscillates endlessly\"",
            "settling on Fig. 9's schedule, K = 0.03, 0.09, 0.27 °/mm (a third of, equal to and three times PID's K)",
            "no K settles on either axis (Table 4's \"impossible to determine\")",
            text.join(", "),
            sweep.iter().all(|(_, m)| !settles(m)),
        );
        out.push(on_variants(e, false));
    }
    if let (Some(few), Some(full)) = (var("mpc3_n25"), fig("mpc3")) {
        let (a, b) = (few.reading_error_share, full.reading_error_share);
        let e = Entry::judged(
            "§4.2",
            "MPC3",
            "\"for lower values of n, measurement errors are frequent\"",
            "share of periods with a measurement error (> 0.5 mm off), Fig. 5 at n = 25 against n = 50",
            "≥ 1 % (one period in 100, every 5 s) and above n = 50's: \"frequent\", and 50 the smallest n without",
            format!("{:.2} % vs n = 50 {:.2} %", 100.0 * a, 100.0 * b),
            a >= 0.01 && a > b,
        );
        out.push(on_variants(e, false));
    }
    let unfiltered: Vec<(&str, &Metrics, &Metrics)> = [
        ("pid", "pid_no_mean_filter"),
        ("lqr2", "lqr2_no_mean_filter"),
        ("mpc3", "mpc3_no_mean_filter"),
    ]
    .iter()
    .filter_map(|(c, v)| Some((*c, var(v)?, fig(c)?)))
    .collect();
    if !unfiltered.is_empty() {
        let unstable =
            |v: &Metrics, f: &Metrics| !v.completed || total_ise(v) >= 2.0 * total_ise(f);
        let text: Vec<String> = unfiltered
            .iter()
            .map(|(c, v, f)| {
                if v.completed {
                    format!(
                        "{} ISE {:.0} vs {:.0}",
                        c.to_uppercase(),
                        total_ise(v),
                        total_ise(f)
                    )
                } else {
                    format!("{} lost the ball", c.to_uppercase())
                }
            })
            .collect();
        let e = Entry::judged(
            "§4.1",
            "PID, LQR2, MPC3",
            "without the mean filter \"the measurement errors destabilize all control algorithms\"",
            "one sample per period (no mean), each of §4.2's three algorithms on its figure: end of run, ISE sum against n = 50",
            "each loses the ball or at least doubles its ISE: unstable, not merely noisier",
            text.join(", "),
            unfiltered.iter().all(|(_, v, f)| unstable(v, f)),
        );
        out.push(on_variants(e, false));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ledger::blank;
    use crate::metrics::{Settling, Xy};

    fn figures() -> Vec<(String, Scene)> {
        crate::replay::paper_scenes(None, &[]).unwrap()
    }

    #[test]
    fn every_variant_is_a_valid_scene_of_its_figure_with_its_change() {
        let figs = figures();
        let v = scenes(&figs);
        assert_eq!(v.len(), VARIANT_RUNS.len());
        for ((name, scene), variant) in v.iter().zip(VARIANT_RUNS) {
            assert_eq!(name, variant.name);
            scene.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
            let base = &figs.iter().find(|(s, _)| s == variant.figure).unwrap().1;
            assert_ne!(scene, base, "{name} changes its figure");
            assert_eq!(scene.plant, base.plant, "{name} keeps the figure's lab");
        }
        let p = &v[1].1;
        assert_eq!(
            (p.controller.preset.as_str(), p.controller.k),
            ("p", Some([0.09; 2]))
        );
        assert_eq!(v[3].1.controller.derivative.as_deref(), Some("measurement"));
        assert_eq!(v[6].1.filters.samples_per_period, Some(1));
        // Without its figure a variant is left out.
        assert!(scenes(&figs[..2]).is_empty());
    }

    fn settled(m: &mut Metrics) {
        let s = Some(Settling { avg: 2.0, max: 3.0 });
        m.settling_s = Xy { x: s, y: s };
    }

    fn claim<'a>(e: &'a [Entry], part: &str) -> &'a Entry {
        e.iter().find(|e| e.claim.contains(part)).unwrap()
    }

    #[test]
    fn the_p_sweep_holds_only_if_no_gain_settles() {
        let mut runs: Vec<(String, Metrics)> = VARIANT_RUNS[..3]
            .iter()
            .map(|v| (v.name.to_string(), blank()))
            .collect();
        assert!(claim(&entries(&[], &runs), "oscillates endlessly").holds);
        settled(&mut runs[2].1);
        let e = entries(&[], &runs);
        let p = claim(&e, "oscillates endlessly");
        assert!(!p.holds && p.measured.contains("K 0.27: settles"), "{p:?}");
    }

    #[test]
    fn vibration_needs_the_dead_band_and_twice_the_estimates() {
        let (mut k, mut v) = (blank(), blank());
        k.settled_rms_du_deg = Xy {
            x: Some(0.3),
            y: Some(0.2),
        };
        v.settled_rms_du_deg = Xy {
            x: Some(0.7),
            y: Some(0.2),
        };
        let figs = vec![("pid".to_string(), k.clone())];
        let run = |v: &Metrics| vec![("pid_derivative_on_measurement".to_string(), v.clone())];
        assert!(claim(&entries(&figs, &run(&v)), "vibrate strongly").holds);
        v.settled_rms_du_deg.x = Some(0.55); // past the dead band, not twice 0.3
        assert!(!claim(&entries(&figs, &run(&v)), "vibrate strongly").holds);
        v.settled_rms_du_deg = Xy {
            x: Some(0.45),
            y: Some(0.1),
        };
        k.settled_rms_du_deg.x = Some(0.1); // four times, inside the dead band
        let figs = vec![("pid".to_string(), k)];
        assert!(!claim(&entries(&figs, &run(&v)), "vibrate strongly").holds);
    }

    #[test]
    fn fewer_samples_and_no_mean_filter_are_judged_against_n_50() {
        let (mut few, full) = (blank(), blank());
        few.reading_error_share = 0.02;
        let mut figs: Vec<(String, Metrics)> = ["pid", "lqr2", "mpc3"]
            .iter()
            .map(|c| (c.to_string(), full.clone()))
            .collect();
        for (_, m) in figs.iter_mut() {
            m.ise = Xy { x: 100.0, y: 100.0 };
        }
        let mut vars = vec![("mpc3_n25".to_string(), few.clone())];
        for name in [
            "pid_no_mean_filter",
            "lqr2_no_mean_filter",
            "mpc3_no_mean_filter",
        ] {
            let mut m = blank();
            m.ise = Xy { x: 250.0, y: 150.0 };
            vars.push((name.to_string(), m));
        }
        vars[1].1.completed = false;
        let e = entries(&figs, &vars);
        assert!(claim(&e, "frequent").holds);
        assert!(claim(&e, "destabilize").holds, "{e:?}");
        vars[0].1.reading_error_share = 0.005;
        vars[3].1.ise.x = 200.0; // 350 < 2 × 200
        let e = entries(&figs, &vars);
        assert!(!claim(&e, "frequent").holds);
        assert!(!claim(&e, "destabilize").holds);
    }
}
