//! Recording a run: a Rerun `.rrd` file with a blueprint laid out like the paper's figures,
//! and a CSV table of the same series. This is the only crate that depends on rerun.
//!
//! Both writers go through `<path>.partial` and rename only a complete file, so a half-written
//! file is never presented as good. [`read_rrd_summary`] decodes a recording with Rerun's own
//! decoder, for tests and checks; [`read_rrd_data`] reads all of a recording's data, to compare
//! two recordings whatever their ids and chunking.
//!
//! A run can also be watched in a Rerun viewer while its file is written ([`live`]): streamed
//! to a running viewer (`ballplate run --connect`) or served to a browser (`--serve`).

// Every public item says what it is (CI's clippy turns the warning into an error).
#![warn(missing_docs)]

mod blueprint;
pub mod csv;
mod error;
pub mod geometry;
pub mod high_rate;
pub mod live;
pub mod readback;
pub mod rrd;
mod run_files;

pub use ballplate_lab::files::{folder_of, partial_path, probe_folder, write_atomically};
pub use csv::{CSV_HEADER, write_csv};
pub use error::RecordError;
pub use geometry::{Geometry, RunMeta};
pub use high_rate::{PHYSICS_STEP, read_rrd_scalars};
pub use live::{Live, LiveError, Watched};
pub use readback::{EntitySummary, RrdData, RrdSummary, read_rrd_data, read_rrd_summary};
pub use rrd::{APPLICATION_ID, SIM_TIME, stream_rrd, write_rrd, write_rrd_with_steps};
pub use run_files::{write_run_files, write_run_files_live};
