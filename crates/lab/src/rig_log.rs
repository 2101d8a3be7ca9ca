//! The rig's telemetry (a captured byte file, or the serial device of the USB-serial adapter)
//! decoded into ballplate's run CSV schema, so that plots and calibration's `[[trajectory]]`
//! read a rig's run as they read the twin's.
//!
//! Frames are split at their zero delimiter and decoded by
//! `ballplate_control::telemetry::decode_frame`; a frame that fails (bad stuffing, length,
//! checksum or version: a flipped, lost or truncated byte) is dropped and counted, and the
//! others are kept. Columns the rig cannot measure (the true ball state, the raw panel
//! reading, the servos' actual angles, the plate tilt, the normal force, the twin's flags and
//! the ball's world position) are left empty.

use crate::error::LabError;
use crate::trace::CSV_HEADER;
use ballplate_control::telemetry::{FRAME_MAX, FrameError, Record, decode_frame};
use std::fmt::Write as _;
use std::io::Read;
use std::path::Path;

/// What a byte stream held.
#[derive(Debug, Default)]
pub struct Decoded {
    /// The records decoded, in stream order.
    pub records: Vec<Record>,
    /// Frames dropped for bad byte stuffing.
    pub stuffing: usize,
    /// Frames dropped for a bad length.
    pub length: usize,
    /// Frames dropped for a bad checksum.
    pub checksum: usize,
    /// Frames dropped for an unknown version.
    pub version: usize,
    /// Bytes after the last delimiter (a frame cut off by the end of the capture).
    pub unterminated: usize,
}

impl Decoded {
    /// Frames dropped, for any reason.
    pub fn corrupt(&self) -> usize {
        self.stuffing + self.length + self.checksum + self.version
    }
}

/// Splits a byte stream into frames and decodes them as the bytes arrive.
#[derive(Default)]
pub struct FrameReader {
    frame: Vec<u8>,
    /// The current frame grew past any valid one; it is dropped at its delimiter.
    overlong: bool,
    /// What was decoded so far.
    pub decoded: Decoded,
}

impl FrameReader {
    /// Takes the next bytes of the stream.
    pub fn push(&mut self, bytes: &[u8]) {
        for &b in bytes {
            if b != 0 {
                if self.frame.len() < FRAME_MAX {
                    self.frame.push(b);
                } else {
                    self.overlong = true;
                }
                continue;
            }
            if self.overlong {
                self.decoded.stuffing += 1;
            } else if !self.frame.is_empty() {
                match decode_frame(&self.frame) {
                    Ok(r) => self.decoded.records.push(r),
                    Err(FrameError::Stuffing) => self.decoded.stuffing += 1,
                    Err(FrameError::Length) => self.decoded.length += 1,
                    Err(FrameError::Checksum) => self.decoded.checksum += 1,
                    Err(FrameError::Version) => self.decoded.version += 1,
                }
            }
            self.frame.clear();
            self.overlong = false;
        }
    }

    /// The end of the stream: an unterminated frame is counted, not decoded.
    pub fn finish(mut self) -> Decoded {
        self.decoded.unterminated = self.frame.len();
        self.decoded
    }
}

/// Reads the telemetry of `source` (a byte file, or a serial device read until it is idle for
/// 2 s) until its end or `records_max` records, and decodes it; `bytes` counts what was read.
pub fn decode_source(
    source: &Path,
    records_max: Option<usize>,
) -> Result<(Decoded, usize), LabError> {
    if records_max == Some(0) {
        return Err(LabError::input("--records: expected at least 1"));
    }
    let name = source.display();
    let mut file = std::fs::File::open(source)
        .map_err(|e| LabError::input(format!("{name}: cannot open: {e}")))?;
    let is_device = file
        .metadata()
        .map(|m| !m.is_file())
        .map_err(|e| LabError::input(format!("{name}: cannot read: {e}")))?;
    if is_device {
        serial::configure(&file).map_err(|e| {
            LabError::input(format!(
                "{name}: cannot set up the serial port (115200 8N1 raw): {e}"
            ))
        })?;
    }
    let mut reader = FrameReader::default();
    let mut buf = [0u8; 4096];
    let mut bytes = 0usize;
    loop {
        if records_max.is_some_and(|n| reader.decoded.records.len() >= n) {
            break;
        }
        match file.read(&mut buf) {
            // End of file, or a serial port idle past its read timeout.
            Ok(0) => break,
            Ok(n) => {
                bytes += n;
                reader.push(&buf[..n]);
            }
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(LabError::input(format!("{name}: cannot read: {e}"))),
        }
    }
    let mut decoded = reader.finish();
    if let Some(n) = records_max {
        decoded.records.truncate(n);
    }
    if decoded.records.is_empty() {
        return Err(LabError::input(format!(
            "{name}: no telemetry frame decoded from {bytes} bytes ({} corrupt frames); expected the rig's COBS frames (firmware/README.md, \"Telemetry\")",
            decoded.corrupt()
        )));
    }
    Ok((decoded, bytes))
}

/// Ticks skipped between consecutive records (frames lost on the wire or never sent).
pub fn missing_ticks(records: &[Record]) -> u64 {
    records
        .windows(2)
        .map(|w| u64::from(w[1].tick.wrapping_sub(w[0].tick).saturating_sub(1)))
        .sum()
}

/// The run CSV of `records`, numbers written as `ballplate run --csv` writes them (the same
/// f32 values give the same text).
pub fn csv_text(records: &[Record]) -> String {
    let names: Vec<&str> = CSV_HEADER.split(',').collect();
    let mut out = String::with_capacity(CSV_HEADER.len() + 1 + records.len() * 200);
    out.push_str(CSV_HEADER);
    out.push('\n');
    let mut fields = vec![String::new(); names.len()];
    for r in records {
        fields.iter_mut().for_each(String::clear);
        let mut set = |column: &str, v: String| {
            if let Some(i) = names.iter().position(|&n| n == column) {
                fields[i] = v;
            }
        };
        let o = &r.output;
        let mm = |v: f32| number(f64::from(v) * 1000.0);
        set("t_s", number(f64::from(r.tick) * f64::from(r.ts)));
        set("x_sp_mm", decimal_mm(r.setpoint[0]));
        set("y_sp_mm", decimal_mm(r.setpoint[1]));
        let [fx, fy] = o.filtered.position;
        set("x_filtered_mm", fx.map(mm).unwrap_or_default());
        set("y_filtered_mm", fy.map(mm).unwrap_or_default());
        if let Some(e) = o.estimate {
            for (column, v) in [
                "x_kalman_mm",
                "vx_kalman_mm_s",
                "y_kalman_mm",
                "vy_kalman_mm_s",
            ]
            .into_iter()
            .zip(e)
            {
                set(column, mm(v));
            }
        }
        set("u1_cmd_deg", number(f64::from(o.u[0]).to_degrees()));
        set("u2_cmd_deg", number(f64::from(o.u[1]).to_degrees()));
        set("compare_x_ticks", o.compare[0].to_string());
        set("compare_y_ticks", o.compare[1].to_string());
        set("dropouts", o.filtered.no_touch.to_string());
        set("rejected", o.filtered.rejected.to_string());
        set("ball_lost", u8::from(o.flags.ball_lost).to_string());
        set("dead_axis_x", u8::from(o.flags.dead_axis[0]).to_string());
        set("dead_axis_y", u8::from(o.flags.dead_axis[1]).to_string());
        let _ = writeln!(out, "{}", fields.join(","));
    }
    out
}

/// A set-point in mm from the f32 the rig holds, through that f32's shortest decimal: a
/// set-point is a decimal someone wrote (25 mm, not 25.000000372529 mm, which is f32(0.025)
/// widened), and the twin's CSV writes it from the same decimal in f64.
fn decimal_mm(v: f32) -> String {
    let decimal: f64 = v.to_string().parse().unwrap_or(f64::NAN);
    number(decimal * 1000.0)
}

/// Shortest text that reads back to `v` (as the run CSV writes numbers), empty if not finite.
fn number(v: f64) -> String {
    if v.is_finite() {
        v.to_string()
    } else {
        String::new()
    }
}

#[cfg(unix)]
mod serial {
    use std::os::fd::AsRawFd;

    /// Raw 115 200 8N1, and reads that return after 2 s without a byte (the capture's end).
    pub fn configure(file: &std::fs::File) -> std::io::Result<()> {
        let fd = file.as_raw_fd();
        // SAFETY: termios calls on an open descriptor with a zero-initialised struct that
        // tcgetattr fills before it is changed.
        unsafe {
            let mut t: libc::termios = std::mem::zeroed();
            if libc::tcgetattr(fd, &mut t) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            libc::cfmakeraw(&mut t);
            libc::cfsetispeed(&mut t, libc::B115200);
            libc::cfsetospeed(&mut t, libc::B115200);
            t.c_cflag |= libc::CLOCAL | libc::CREAD;
            t.c_cc[libc::VMIN] = 0;
            t.c_cc[libc::VTIME] = 20;
            if libc::tcsetattr(fd, libc::TCSANOW, &t) != 0 {
                return Err(std::io::Error::last_os_error());
            }
        }
        Ok(())
    }
}

#[cfg(not(unix))]
mod serial {
    pub fn configure(_: &std::fs::File) -> std::io::Result<()> {
        Err(std::io::Error::other(
            "serial devices are read on Unix only",
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ballplate_control::TickOutput;
    use ballplate_control::filters::FilteredPosition;
    use ballplate_control::telemetry::encode_frame;

    fn record(tick: u32) -> Record {
        Record {
            tick,
            ts: 0.05,
            setpoint: [0.025, 0.02],
            output: TickOutput {
                compare: [1150 + tick as u16, 1100],
                u: [0.01, -0.02],
                filtered: FilteredPosition {
                    position: [Some(0.001 * tick as f32), None],
                    no_touch: 2,
                    no_touch_axis: [1, 2],
                    rejected: 0,
                },
                estimate: Some([0.01, 0.0, -0.01, 0.1]),
                flags: Default::default(),
            },
            cycles: 0,
        }
    }

    fn stream(n: u32) -> (Vec<u8>, Vec<usize>) {
        let mut bytes = Vec::new();
        let mut starts = Vec::new();
        let mut frame = [0u8; FRAME_MAX];
        for k in 0..n {
            starts.push(bytes.len());
            let len = encode_frame(&record(k), &mut frame);
            bytes.extend_from_slice(&frame[..len]);
        }
        (bytes, starts)
    }

    #[test]
    fn flipped_and_truncated_frames_are_counted_and_skipped() {
        let (mut bytes, starts) = stream(20);
        // Frame 3: one byte flipped. Frame 7: a zero flipped in, splitting it in two.
        // Frame 11: its bytes from the 40th to its delimiter lost. Frame 19: cut off by the
        // end of the capture.
        bytes[starts[3] + 20] ^= 0x10;
        bytes[starts[7] + 30] = 0;
        let cut = starts[11] + 40..starts[12] - 1;
        let truncated_end = starts[19] + 25;
        bytes.truncate(truncated_end);
        bytes.drain(cut);
        let mut reader = FrameReader::default();
        // Fed in odd-sized pieces, as a serial port delivers them.
        for piece in bytes.chunks(37) {
            reader.push(piece);
        }
        let d = reader.finish();
        let ticks: Vec<u32> = d.records.iter().map(|r| r.tick).collect();
        let expect: Vec<u32> = (0..19).filter(|k| ![3, 7, 11].contains(k)).collect();
        assert_eq!(ticks, expect);
        // Frame 3 fails its checksum; frame 7's two halves and the shortened frame 11 are bad
        // lengths or stuffing; none of them is taken for a record.
        assert_eq!(d.corrupt(), 4, "{d:?}");
        assert!(d.checksum >= 1, "{d:?}");
        assert_eq!(d.unterminated, 25);
        assert_eq!(missing_ticks(&d.records), 3);
        for r in &d.records {
            assert_eq!(r, &record(r.tick));
        }
    }

    #[test]
    fn the_csv_has_the_run_schema_and_leaves_what_a_rig_cannot_measure_empty() {
        let text = csv_text(&[record(0), record(1)]);
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(CSV_HEADER));
        let names: Vec<&str> = CSV_HEADER.split(',').collect();
        let row: Vec<&str> = lines.nth(1).unwrap().split(',').collect();
        assert_eq!(row.len(), names.len());
        let get = |n: &str| row[names.iter().position(|&c| c == n).unwrap()];
        assert_eq!(get("t_s"), (0.05f32 as f64).to_string());
        assert_eq!(get("compare_x_ticks"), "1151");
        assert_eq!(get("dropouts"), "2");
        assert_eq!(get("y_filtered_mm"), "");
        for empty in [
            "x_true_mm",
            "u1_actual_deg",
            "normal_force_n",
            "contact",
            "ball_world_z_m",
            "fault",
        ] {
            assert_eq!(get(empty), "", "{empty}");
        }
        assert_eq!(
            [get("ball_lost"), get("dead_axis_x"), get("dead_axis_y")],
            ["0", "0", "0"]
        );
        assert_eq!(
            get("x_filtered_mm"),
            (f64::from(0.001f32) * 1000.0).to_string()
        );
    }
}
