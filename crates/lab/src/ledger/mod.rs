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

/// The whole ledger: figure runs named by controller, variant runs by their
/// [`variants::Variant`] name.
pub fn ledger(figures: &[(String, Metrics)], variants: &[(String, Metrics)]) -> Vec<Entry> {
    let mut out = table::entries(figures);
    out.extend(signals::entries(figures));
    out.extend(variants::entries(figures, variants));
    out
}

/// Metrics of an empty run, for tests to fill in by hand.
#[cfg(test)]
pub(crate) fn blank() -> Metrics {
    crate::metrics::compute(&[], &[], &crate::metrics::MetricSettings::default(), true)
}
