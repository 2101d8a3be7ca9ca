//! The paper's ledger: every statement the paper makes about behaviour, as a check with its
//! section, a metric and a threshold argued in one line from the text, judged on the replay's
//! runs. Three kinds (one file each): the nine table-level claims of the figures
//! ([`table`], also `crate::verdict`), the signal claims on the same runs — the arms at the
//! set-point, overshoot, vibration, the readings — that a plant model must never break
//! ([`signals`]), and the claims about loops the paper tried and dropped, judged on variant
//! runs ([`variants`]).

pub mod entry;
pub mod signals;
pub mod table;
pub mod variants;

pub use entry::Entry;

use crate::metrics::Metrics;

/// What the design itself says of a claim, printed beside what the twin measured: a claim the
/// design model breaks with the state known exactly no plant near it can hold.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DesignFacts {
    /// MPC3's overshoot [x, y] of a set-point step on its design model, % (`None`: not known).
    pub mpc3_step_overshoot_pct: Option<[f64; 2]>,
}

/// The whole ledger: figure runs named by controller, variant runs by their
/// [`variants::Variant`] name, and what the design says (`design`).
pub fn ledger(
    figures: &[(String, Metrics)],
    variants: &[(String, Metrics)],
    design: &DesignFacts,
) -> Vec<Entry> {
    let mut out = table::entries(figures);
    out.extend(signals::entries_with(figures, design));
    out.extend(variants::entries(figures, variants));
    out
}

/// Metrics of an empty run, for tests to fill in by hand.
#[cfg(test)]
pub(crate) fn blank() -> Metrics {
    crate::metrics::compute(&[], &[], &crate::metrics::MetricSettings::default(), true)
}
