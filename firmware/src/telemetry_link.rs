//! The telemetry link: USART1 transmitting on PB6 (AF7) at 115 200 baud, 8N1, to a 3.3 V
//! USB-serial adapter. One frame of `ballplate_control::telemetry` per control period.
//!
//! Only the transmit side is used, and only from the idle loop (the rig) or between ticks (the
//! PIL image), never from the TIM3 handler, so sending cannot delay a control period. The
//! bytes are written to the data register directly, so the rig and the PIL image (QEMU models
//! USART1 but not the clock tree the HAL waits for) send through the same code.

/// Line rate, baud.
pub const BAUD: u32 = 115_200;

/// USART1 status and data registers (RM0368 §19.6: base 0x4001_1000, SR at 0x00, DR at 0x04).
const USART1_SR: *const u32 = 0x4001_1000 as *const u32;
const USART1_DR: *mut u32 = 0x4001_1004 as *mut u32;
/// SR bit 7: the transmit data register is empty.
const SR_TXE: u32 = 1 << 7;
/// Polls of TXE before a frame is given up: one byte takes 87 µs at 115 200 baud, about
/// 7 300 core cycles at 84 MHz, and a poll takes a few cycles, so this is several byte times.
/// A stuck or unclocked USART costs a bounded wait and a lost frame, never a hang.
const TXE_POLLS_MAX: u32 = 20_000;

/// Transmit access to USART1 (configured by the caller: the rig through the HAL).
pub struct Usart1Registers;

impl Usart1Registers {
    /// Sends `bytes`, waiting for the transmitter between bytes; drops the rest of the frame if
    /// the transmitter does not become ready in time (the receiver resynchronises at the next
    /// delimiter).
    pub fn send(&self, bytes: &[u8]) {
        for &b in bytes {
            let mut polls = 0;
            // SAFETY: reads of USART1's status register, a valid MMIO address on the F401 and
            // on QEMU's netduinoplus2 (F405); the register has no read side effect on TXE.
            while unsafe { core::ptr::read_volatile(USART1_SR) } & SR_TXE == 0 {
                polls += 1;
                if polls == TXE_POLLS_MAX {
                    return;
                }
            }
            // SAFETY: a write of one data byte to USART1's data register.
            unsafe { core::ptr::write_volatile(USART1_DR, u32::from(b)) };
        }
    }
}
