//! One entry of the paper's ledger: a statement of the paper about behaviour, where it is,
//! what the twin measures for it, the threshold argued from the text, and the outcome.

use serde::Serialize;

/// `runs` of an entry judged on the nine figure runs.
pub const FIGURES: &str = "figures";
/// `runs` of an entry judged on the ledger's variant runs (with the figure runs).
pub const VARIANTS: &str = "variants";

/// One claim of the paper, checked.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Entry {
    /// Where the paper says it (`§5, Fig. 5`).
    pub section: &'static str,
    /// The controller (or controllers) it is about, upper case as in the paper.
    pub controller: String,
    /// What the paper says, in its words where they are short.
    pub claim: &'static str,
    /// What the twin measures for it.
    pub metric: &'static str,
    /// The threshold, and in one line why the text gives it.
    pub threshold: &'static str,
    /// What the twin measured.
    pub measured: String,
    /// Whether the measurement meets the threshold.
    pub holds: bool,
    /// A signal claim (the arms at the set-point, overshoot, vibration, the readings): what a
    /// plant model must never break, as against the nine table-level claims and the claims
    /// about variants of the loop.
    pub signal: bool,
    /// The runs it is judged on: [`FIGURES`] or [`VARIANTS`].
    pub runs: &'static str,
}

impl Entry {
    /// A judged signal claim on the figure runs (other kinds change `signal` and `runs`).
    pub fn judged(
        section: &'static str,
        controller: &str,
        claim: &'static str,
        metric: &'static str,
        threshold: &'static str,
        measured: String,
        holds: bool,
    ) -> Entry {
        Entry {
            section,
            controller: controller.into(),
            claim,
            metric,
            threshold,
            measured,
            holds,
            signal: true,
            runs: FIGURES,
        }
    }
}
