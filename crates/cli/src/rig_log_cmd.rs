//! `ballplate rig-log SOURCE --csv OUT.csv [--records N]`: the rig's telemetry decoded into
//! the run CSV schema (`ballplate_lab::rig_log`).

use crate::Failure;
use crate::output::{ready_file, write_atomically};
use ballplate_lab::rig_log::{csv_text, decode_source, missing_ticks};
use std::path::Path;

pub fn run(source: &Path, csv: &Path, records_max: Option<usize>) -> Result<(), Failure> {
    if records_max == Some(0) {
        return Err(Failure::input("--records: expected at least 1"));
    }
    ready_file(csv)?;
    if std::fs::metadata(source).is_ok_and(|m| !m.is_file()) {
        eprintln!(
            "rig-log: reading {} until it is idle for 2 s{}",
            source.display(),
            match records_max {
                Some(n) => format!(" or {n} records have arrived"),
                None => String::new(),
            }
        );
    }
    let (decoded, _) = decode_source(source, records_max).map_err(Failure::from)?;
    write_atomically(csv, csv_text(&decoded.records).as_bytes())?;
    let missing = missing_ticks(&decoded.records);
    println!(
        "rig-log: {} records ({} ticks missing), {} corrupt frames dropped (stuffing {}, length {}, checksum {}, version {}), {} trailing bytes of an unterminated frame; written to {}",
        decoded.records.len(),
        missing,
        decoded.corrupt(),
        decoded.stuffing,
        decoded.length,
        decoded.checksum,
        decoded.version,
        decoded.unterminated,
        csv.display()
    );
    Ok(())
}
