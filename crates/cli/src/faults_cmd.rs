//! `ballplate faults [DIR] [--out DIR] [--jobs N]`: runs every scene of a folder of fault
//! scenes (default `scenes/faults`) and prints the fault table (`ballplate_lab::fault_table`).
//! With `--out`, each run's recording and CSV and the table (`faults.md`) go there.

use crate::Failure;
use crate::output::{ready_dir, write_atomically};
use crate::parallel::LazyProgress;
use crate::run_cmd::write_outputs;
use ballplate_lab::fault_table::{fault_rows, markdown};
use ballplate_lab::overrides::Override;
use std::path::Path;

pub fn run(
    dir: &Path,
    out: Option<&Path>,
    jobs: Option<usize>,
    overrides: &[Override],
) -> Result<(), Failure> {
    if let Some(out) = out {
        ready_dir(out)?;
    }
    let progress = LazyProgress::new("fault runs");
    let on_done = |n: usize, total: usize| progress.done(n, total);
    let rows = fault_rows(dir, overrides, jobs, &on_done);
    progress.finish();
    let rows = rows.map_err(Failure::from)?;
    let table = markdown(&rows);
    if let Some(out) = out {
        for r in &rows {
            let stem = r.file.strip_suffix(".toml").unwrap_or(&r.file);
            let rrd = out.join(format!("{stem}.rrd"));
            let csv = out.join(format!("{stem}.csv"));
            write_outputs(&r.scene, &r.result, Some(&rrd), Some(&csv))?;
        }
        write_atomically(&out.join("faults.md"), table.as_bytes())?;
    }
    print!("{table}");
    Ok(())
}
