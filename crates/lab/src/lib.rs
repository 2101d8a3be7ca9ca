//! Closed-loop experiments: scenes, set-point schedules, the software-in-the-loop runner,
//! the metrics that compare with the paper's Tables 3 and 4, fault tables and sweeps. Calibration,
//! which runs scenes here for every candidate plant, is its own crate (`ballplate-calibrate`).

// Every public item says what it is (CI's clippy turns the warning into an error).
#![warn(missing_docs)]
// Loops over the two axes [x, y] index several arrays at once; indices read best there.
#![allow(clippy::needless_range_loop)]
pub mod backend;
pub mod check;
pub mod compare;
pub mod controller;
pub mod design_model;
pub mod error;
pub mod fault_outcome;
pub mod fault_table;
pub mod faults;
pub mod files;
pub mod ledger;
pub mod metrics;
pub mod overrides;
pub mod paper;
pub mod parallel;
pub mod pil;
pub mod policy_env;
pub mod policy_file;
pub mod ranking;
pub mod replay;
pub mod rig_log;
pub mod run_result;
pub mod runner;
pub mod scene;
pub mod schedule;
pub mod schema;
pub mod scratch;
pub mod session;
pub mod sweep;
pub mod trace;
pub mod verdict;

pub use backend::Backend;
pub use error::{ErrorKind, LabError};
pub use run_result::{End, RunResult};
pub use runner::{RunOptions, drive, run, run_on, run_with};
pub use scene::{Scene, SceneError};
pub use session::{Command, Twin};
