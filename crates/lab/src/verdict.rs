//! The nine figure-level verdicts (§5), kept in the paper's ledger ([`crate::ledger`]) with the
//! other claims; this path stays for their users.

pub use crate::ledger::table::{Verdict, verdicts};
