//! Recording a run: a Rerun `.rrd` file with a blueprint laid out like the paper's figures,
//! and a CSV table of the same series. This is the only crate that depends on rerun.
//!
//! Both writers go through `<path>.partial` and rename only a complete file, so a half-written
//! file is never presented as good. [`read_rrd_summary`] decodes a recording with Rerun's own
//! decoder, for tests and checks.

mod blueprint;
pub mod csv;
mod error;
pub mod geometry;
pub mod high_rate;
pub mod readback;
pub mod rrd;
mod run_files;

pub use ballplate_lab::files::{folder_of, partial_path, probe_folder, write_atomically};
pub use csv::{CSV_HEADER, write_csv};
pub use error::RecordError;
pub use geometry::{Geometry, RunMeta};
pub use high_rate::{PHYSICS_STEP, read_rrd_scalars};
pub use readback::{EntitySummary, RrdSummary, read_rrd_summary};
pub use rrd::{APPLICATION_ID, SIM_TIME, write_rrd, write_rrd_with_steps};
pub use run_files::write_run_files;
