//! The trace as a CSV table for spreadsheet users: one line per control period, the units in
//! the column names, positions in mm and angles in degrees like the paper's figures.
//!
//! Numbers are written with Rust's `{}` for f64 (shortest text that reads back to the same
//! value), so the same rows always give the same bytes. A missing value (a NaN panel reading)
//! is an empty field.

use std::fmt::Write as _;
use std::path::Path;

use ballplate_lab::trace::TraceRow;

use crate::RecordError;
use ballplate_lab::files::write_atomically;

/// The header line, without the line end (the schema lives with the trace it writes).
pub use ballplate_lab::trace::CSV_HEADER;

const MM: f64 = 1000.0;

/// Writes `rows` as CSV to `path` (through `<path>.partial`, renamed when complete).
pub fn write_csv(path: &Path, rows: &[TraceRow]) -> Result<(), RecordError> {
    write_atomically(path, csv_text(rows).as_bytes()).map_err(|e| RecordError::write_csv(path, e))
}

/// The CSV text of `rows`, header included, `\n` line ends.
pub fn csv_text(rows: &[TraceRow]) -> String {
    let mut out = String::with_capacity(64 + rows.len() * 320);
    out.push_str(CSV_HEADER);
    out.push('\n');
    for r in rows {
        let numbers = [
            r.t,
            r.setpoint[0] * MM,
            r.setpoint[1] * MM,
            r.true_pos[0] * MM,
            r.true_pos[1] * MM,
            r.true_vel[0] * MM,
            r.true_vel[1] * MM,
            r.panel_pos[0] * MM,
            r.panel_pos[1] * MM,
            r.filtered_pos[0] * MM,
            r.filtered_pos[1] * MM,
            r.kalman[0] * MM,
            r.kalman[1] * MM,
            r.kalman[2] * MM,
            r.kalman[3] * MM,
            r.u_cmd[0].to_degrees(),
            r.u_cmd[1].to_degrees(),
            r.u_actual[0].to_degrees(),
            r.u_actual[1].to_degrees(),
        ];
        let mut first = true;
        for v in numbers {
            if !first {
                out.push(',');
            }
            first = false;
            push_f64(&mut out, v);
        }
        let _ = write!(out, ",{},{},", r.compare[0], r.compare[1]);
        push_f64(&mut out, r.plate_tilt[0].to_degrees());
        out.push(',');
        push_f64(&mut out, r.plate_tilt[1].to_degrees());
        out.push(',');
        push_f64(&mut out, r.normal_force);
        let _ = write!(
            out,
            ",{},{},{},{},{}",
            r.dropouts,
            r.rejected,
            r.displaced,
            u8::from(r.stalled),
            u8::from(r.contact)
        );
        for v in r.ball_world {
            out.push(',');
            push_f64(&mut out, v);
        }
        let _ = write!(
            out,
            ",{},{},{},{}",
            r.fault.label(),
            u8::from(r.flags.ball_lost),
            u8::from(r.flags.dead_axis[0]),
            u8::from(r.flags.dead_axis[1])
        );
        out.push('\n');
    }
    out
}

fn push_f64(out: &mut String, v: f64) {
    if v.is_finite() {
        let _ = write!(out, "{v}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_line_has_as_many_fields_as_the_header() {
        let row = TraceRow {
            panel_pos: [f64::NAN, f64::NAN],
            ..TraceRow::default()
        };
        let text = csv_text(&[row, TraceRow::default()]);
        let n = CSV_HEADER.split(',').count();
        for line in text.lines() {
            assert_eq!(line.split(',').count(), n, "{line}");
        }
    }
}
