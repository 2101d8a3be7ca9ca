//! The comparison as the printed table: each law over the set, then each pair's verdict with
//! its worst rig, the models' shares and the keys that best predict the margin.

use super::run::Comparison;
use std::fmt::Write as _;

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or("–".into(), |v| format!("{v:.prec$}"))
}

fn pct(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| format!("{:+.1} %", 100.0 * v))
}

/// The table `ballplate compare` prints.
pub fn table(c: &Comparison) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} rigs × {} seeds, {} laws on {}{}",
        c.rigs.len(),
        c.seeds.len(),
        c.laws.len(),
        c.scene.display(),
        if c.backend == "pil" {
            ", each flown on the emulated M4"
        } else {
            ""
        }
    );
    let _ = writeln!(
        s,
        "\n| law | completed | settled | ISE | settling s | overshoot % | settled RMS Δu ° | effort ° |\n|---|---|---|---|---|---|---|---|"
    );
    for m in &c.summaries {
        let _ = writeln!(
            s,
            "| {} `{}` | {:.3} | {:.3} | {} | {} | {} | {} | {} |",
            m.law,
            m.spec,
            m.completed,
            m.settled,
            opt(m.ise, 1),
            opt(m.settling_s, 2),
            opt(m.overshoot_pct, 1),
            opt(m.settled_rms_du_deg, 3),
            opt(m.effort_deg, 0)
        );
    }
    let _ = writeln!(
        s,
        "\n| A vs B | A wins (90 %) | B wins | margin ISE_A/ISE_B−1, median (5-95 %) | worst rig for A |\n|---|---|---|---|---|"
    );
    for v in c.verdicts.iter().filter(|v| v.a < v.b) {
        let worst = v.worst.as_ref().map_or("–".into(), |w| {
            format!(
                "{} draw {} seed {}: {}",
                w.model,
                w.draw,
                w.seed,
                w.margin.map_or("A fails".into(), |m| pct(Some(m)))
            )
        });
        let _ = writeln!(
            s,
            "| {} vs {} | {:.3} ({:.3}-{:.3}) | {:.3} | {} ({} to {}) | {worst} |",
            v.a,
            v.b,
            v.a_beats,
            v.a_beats_interval[0],
            v.a_beats_interval[1],
            v.b_beats,
            pct(v.margin_median),
            pct(v.margin_range[0]),
            pct(v.margin_range[1]),
        );
    }
    for v in c.verdicts.iter().filter(|v| v.a < v.b) {
        let models: Vec<String> = v
            .by_model
            .iter()
            .map(|m| format!("{} {:.3} (weight {:.2})", m.model, m.a_beats, m.weight))
            .collect();
        let keys: Vec<String> = v
            .sensitivity
            .iter()
            .take(3)
            .map(|k| format!("{} ρ {}", k.key, opt(k.rho, 2)))
            .collect();
        let _ = writeln!(
            s,
            "\n{} vs {}: A wins by model: {}; the margin follows: {}",
            v.a,
            v.b,
            models.join(", "),
            if keys.is_empty() {
                "–".into()
            } else {
                keys.join(", ")
            }
        );
    }
    s
}
