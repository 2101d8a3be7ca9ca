//! Comparing laws over the plausible rigs: will a law beat another on the real rig, when the
//! rig's data leave many plants open? Two or more laws run one scene on every rig of a
//! plausible-rig set (models weighted by their held-out scores, draws inside their 90 %
//! intervals, panel-noise seeds); the verdict of each pair is the weighted share of rigs the
//! one beats the other on, the margin's spread, the worst rig as a plant file, and which drawn
//! parameter predicts the margin.

pub mod case;
pub mod law;
pub mod lhs;
pub mod make_rigs;
pub mod report;
pub mod rig_set;
pub mod row;
pub mod run;
pub mod shard;
pub mod stats;
pub mod summary;
pub mod verdict;
pub mod write;

pub use law::{Law, OwnLaw, parse_law};
pub use make_rigs::{MakeRigs, Rule, Selection, make_rigs};
pub use rig_set::{Rig, RigSet};
pub use run::{
    CompareInput, CompareOptions, Comparison, ShardDone, compare, compare_merged, compare_shard,
};
