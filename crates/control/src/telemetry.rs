//! Telemetry: one record per control period from the rig (or the PIL image) to the host, in a
//! byte stream that survives lost and corrupted bytes. `ballplate rig-log` decodes it into the
//! run CSV schema.
//!
//! A frame is the record's payload (little-endian, layout below) followed by its CRC-16
//! (CRC-16/IBM-3740, "CCITT-FALSE", over the payload, little-endian), COBS-encoded so that it
//! holds no zero byte, and then one zero byte as the delimiter. A receiver that starts in the
//! middle of a frame, or loses bytes, resynchronises at the next zero; a frame whose length,
//! checksum or version is wrong is dropped and counted. No allocation, no panic.
//!
//! | bytes | field |
//! |---|---|
//! | 1 | version (2) |
//! | 1 | flags: bit 0 filtered x present, bit 1 filtered y present, bit 2 estimate present, bit 3 ball lost, bit 4 dead x axis, bit 5 dead y axis (`supervision`) |
//! | 4 | tick k (u32), the period's index since start |
//! | 4 | T_s (f32, s): the period, so that t = k · T_s |
//! | 8 | set-point [x, y] (f32, m) |
//! | 8 | filtered position [x, y] (f32, m; 0 when absent) |
//! | 16 | Kalman estimate [x, ẋ, y, ẏ] (f32, m, m/s; 0 when absent) |
//! | 8 | u(k) after projection [ϕ, θ] (f32, rad) |
//! | 4 | compare values [x, y] (u16, timer ticks) |
//! | 2 | samples of the period without a touch (u16) |
//! | 2 | samples of the period rejected as jumps (u16) |
//! | 4 | samples of the period without a touch per axis [x, y] (u16) |
//! | 4 | the tick's cost in core cycles (u32, DWT CYCCNT; 0 where there is none) |

use crate::filters::FilteredPosition;
use crate::supervision::LoopFlags;
use crate::tick::TickOutput;

/// Layout version carried in every frame.
pub const VERSION: u8 = 2;
/// Bytes of one record's payload.
pub const PAYLOAD_BYTES: usize = 66;
/// Bytes of payload and checksum, before byte stuffing.
const RAW_BYTES: usize = PAYLOAD_BYTES + 2;
/// Most bytes one frame takes on the wire, delimiter included.
pub const FRAME_MAX: usize = cobs::max_encoding_length(RAW_BYTES) + 1;

const CRC: crc::Crc<u16> = crc::Crc::<u16>::new(&crc::CRC_16_IBM_3740);

/// What the rig reports about one control period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Record {
    /// Index of the period since start (0 for the first tick).
    pub tick: u32,
    /// The control period T_s, s.
    pub ts: f32,
    /// Set-point [x, y] handed to the tick, m.
    pub setpoint: [f32; 2],
    /// What the tick produced.
    pub output: TickOutput,
    /// Core cycles the tick took (DWT CYCCNT), 0 where the core has no cycle counter.
    pub cycles: u32,
}

/// Why a frame was dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// Not valid COBS, or longer than any record.
    Stuffing,
    /// Decoded to the wrong number of bytes (a truncated or merged frame).
    Length,
    /// The checksum does not match the payload.
    Checksum,
    /// A layout version this decoder does not know.
    Version,
}

struct Put<'a> {
    out: &'a mut [u8; RAW_BYTES],
    at: usize,
}

impl Put<'_> {
    fn bytes<const N: usize>(&mut self, b: [u8; N]) {
        if let Some(slot) = self.out.get_mut(self.at..self.at + N) {
            slot.copy_from_slice(&b);
        }
        self.at += N;
    }
    fn f32s(&mut self, v: &[f32]) {
        v.iter().for_each(|x| self.bytes(x.to_le_bytes()));
    }
}

struct Take<'a> {
    raw: &'a [u8],
    at: usize,
}

impl Take<'_> {
    fn bytes<const N: usize>(&mut self) -> [u8; N] {
        let mut b = [0; N];
        if let Some(src) = self.raw.get(self.at..self.at + N) {
            b.copy_from_slice(src);
        }
        self.at += N;
        b
    }
    fn f32s<const N: usize>(&mut self) -> [f32; N] {
        core::array::from_fn(|_| f32::from_le_bytes(self.bytes()))
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.bytes())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.bytes())
    }
}

/// Writes `r` as one frame, delimiter included, into `out`; returns its length.
pub fn encode_frame(r: &Record, out: &mut [u8; FRAME_MAX]) -> usize {
    let mut raw = [0u8; RAW_BYTES];
    let mut put = Put {
        out: &mut raw,
        at: 0,
    };
    let o = &r.output;
    let [px, py] = o.filtered.position;
    let flags = u8::from(px.is_some())
        | u8::from(py.is_some()) << 1
        | u8::from(o.estimate.is_some()) << 2
        | o.flags.bits() << 3;
    put.bytes([VERSION, flags]);
    put.bytes(r.tick.to_le_bytes());
    put.f32s(&[r.ts]);
    put.f32s(&r.setpoint);
    put.f32s(&[px.unwrap_or(0.0), py.unwrap_or(0.0)]);
    put.f32s(&o.estimate.unwrap_or([0.0; 4]));
    put.f32s(&o.u);
    put.bytes(o.compare[0].to_le_bytes());
    put.bytes(o.compare[1].to_le_bytes());
    put.bytes(o.filtered.no_touch.to_le_bytes());
    put.bytes(o.filtered.rejected.to_le_bytes());
    put.bytes(o.filtered.no_touch_axis[0].to_le_bytes());
    put.bytes(o.filtered.no_touch_axis[1].to_le_bytes());
    put.bytes(r.cycles.to_le_bytes());
    let crc = CRC.checksum(&raw[..PAYLOAD_BYTES]);
    raw[PAYLOAD_BYTES..].copy_from_slice(&crc.to_le_bytes());
    // The buffer is sized for the worst case, so this cannot fail; if it did, nothing is sent.
    match cobs::try_encode(&raw, &mut out[..FRAME_MAX - 1]) {
        Ok(n) => {
            out[n] = 0;
            n + 1
        }
        Err(_) => 0,
    }
}

/// Reads one frame (its bytes between two delimiters, without them).
pub fn decode_frame(frame: &[u8]) -> Result<Record, FrameError> {
    let mut raw = [0u8; RAW_BYTES + 1];
    let n = match cobs::decode(frame, &mut raw) {
        Ok(report) => report.frame_size(),
        Err(_) => return Err(FrameError::Stuffing),
    };
    if n != RAW_BYTES {
        return Err(FrameError::Length);
    }
    let (payload, crc) = raw[..RAW_BYTES].split_at(PAYLOAD_BYTES);
    if CRC.checksum(payload).to_le_bytes() != crc {
        return Err(FrameError::Checksum);
    }
    let mut t = Take {
        raw: payload,
        at: 0,
    };
    let [version, flags] = t.bytes();
    if version != VERSION {
        return Err(FrameError::Version);
    }
    let tick = t.u32();
    let [ts] = t.f32s();
    let setpoint = t.f32s();
    let [px, py] = t.f32s();
    let estimate: [f32; 4] = t.f32s();
    let u = t.f32s();
    let compare = [t.u16(), t.u16()];
    let (no_touch, rejected) = (t.u16(), t.u16());
    let no_touch_axis = [t.u16(), t.u16()];
    let cycles = t.u32();
    let bit = |n: u8| flags & (1 << n) != 0;
    Ok(Record {
        tick,
        ts,
        setpoint,
        output: TickOutput {
            compare,
            u,
            filtered: FilteredPosition {
                position: [bit(0).then_some(px), bit(1).then_some(py)],
                no_touch,
                no_touch_axis,
                rejected,
            },
            estimate: bit(2).then_some(estimate),
            flags: LoopFlags::from_bits(flags >> 3),
        },
        cycles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(tick: u32) -> Record {
        Record {
            tick,
            ts: 0.05,
            setpoint: [0.025, -0.01],
            output: TickOutput {
                compare: [1150, 1300],
                u: [0.1, -0.2],
                filtered: FilteredPosition {
                    position: [Some(0.012), None],
                    no_touch: 5,
                    no_touch_axis: [1, 5],
                    rejected: 1,
                },
                estimate: tick
                    .is_multiple_of(2)
                    .then_some([0.01, -0.2, f32::NAN, -0.0]),
                flags: LoopFlags::from_bits((tick % 8) as u8),
            },
            cycles: tick.wrapping_add(0x0100_0000),
        }
    }

    fn bits(r: &Record) -> ([u32; 4], Option<[u32; 4]>, [Option<u32>; 2]) {
        (
            [r.tick, r.ts.to_bits(), r.setpoint[0].to_bits(), r.cycles],
            r.output.estimate.map(|e| e.map(f32::to_bits)),
            r.output.filtered.position.map(|p| p.map(f32::to_bits)),
        )
    }

    #[test]
    fn a_record_round_trips_bit_for_bit() {
        let mut frame = [0u8; FRAME_MAX];
        for tick in [0, 1, 0xFFFF_FFFF] {
            let r = record(tick);
            let n = encode_frame(&r, &mut frame);
            assert!(n > PAYLOAD_BYTES && n <= FRAME_MAX);
            // Only the delimiter is zero.
            assert_eq!(frame[..n].iter().position(|&b| b == 0), Some(n - 1));
            let back = decode_frame(&frame[..n - 1]).unwrap();
            assert_eq!(bits(&back), bits(&r));
            assert_eq!(back.output.compare, r.output.compare);
            assert_eq!(back.output.filtered.no_touch, 5);
            assert_eq!(back.output.filtered.no_touch_axis, [1, 5]);
            assert_eq!(back.output.flags, r.output.flags);
        }
    }

    #[test]
    fn every_single_byte_flip_is_caught() {
        let mut frame = [0u8; FRAME_MAX];
        let n = encode_frame(&record(7), &mut frame);
        for i in 0..n - 1 {
            for flip in [0x01u8, 0x80, 0xFF] {
                let mut bad = frame;
                bad[i] ^= flip;
                // A flip to zero splits the frame: the receiver sees the two halves.
                for part in bad[..n - 1].split(|&b| b == 0) {
                    assert!(decode_frame(part).is_err(), "byte {i} ^ {flip:#x} passed");
                }
            }
        }
        for len in 0..n - 1 {
            assert!(decode_frame(&frame[..len]).is_err(), "truncated to {len}");
        }
    }
}
