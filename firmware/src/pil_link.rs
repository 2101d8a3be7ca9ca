//! The image's end of the processor-in-the-loop link: the host's console over semihosting and
//! the hex lines of the PIL protocol (see `src/bin/pil.rs`), shared by every PIL image.

use cortex_m_semihosting::{nr, syscall};

/// The host's console through semihosting.
pub struct Console {
    read: usize,
    write: usize,
    buf: [u8; 512],
    len: usize,
    at: usize,
}

impl Console {
    /// Opens the host's console (`:tt`) for reading and writing.
    pub fn open() -> Self {
        let tt = b":tt\0";
        // SAFETY: semihosting calls with a NUL-terminated name of the given length.
        let (read, write) = unsafe {
            (
                syscall!(OPEN, tt.as_ptr(), nr::open::R, 3),
                syscall!(OPEN, tt.as_ptr(), nr::open::W_TRUNC, 3),
            )
        };
        Self {
            read,
            write,
            buf: [0; 512],
            len: 0,
            at: 0,
        }
    }

    /// The next byte, or `None` at the end of input.
    pub fn byte(&mut self) -> Option<u8> {
        if self.at == self.len {
            // SAFETY: the buffer is ours and its length is passed along.
            let left = unsafe { syscall!(READ, self.read, self.buf.as_mut_ptr(), self.buf.len()) };
            self.len = self.buf.len().saturating_sub(left);
            self.at = 0;
            if self.len == 0 {
                return None;
            }
        }
        self.at += 1;
        Some(self.buf[self.at - 1])
    }

    /// Writes `bytes` to the host's console.
    pub fn write(&mut self, bytes: &[u8]) {
        // SAFETY: as above.
        unsafe { syscall!(WRITE, self.write, bytes.as_ptr(), bytes.len()) };
    }

    /// Reads one message into `words`: the command letter and the number of words, or `None`
    /// at the end of input. Malformed words make the count `usize::MAX`.
    pub fn message(&mut self, words: &mut [u32]) -> Option<(u8, usize)> {
        let mut command = 0u8;
        let mut n = 0usize;
        let mut word: Option<u32> = None;
        let mut bad = false;
        loop {
            let b = self.byte()?;
            match b {
                b'\n' | b' ' | b'\r' => {
                    if let Some(w) = word.take() {
                        match words.get_mut(n) {
                            Some(slot) => *slot = w,
                            None => bad = true,
                        }
                        n += 1;
                    }
                    if b == b'\n' && command != 0 {
                        return Some((command, if bad { usize::MAX } else { n }));
                    }
                }
                b'A'..=b'Z' if command == 0 => command = b,
                _ => match (b as char).to_digit(16) {
                    Some(d) if command != 0 => {
                        let w = word.unwrap_or(0);
                        bad |= w > 0x0FFF_FFFF;
                        word = Some((w << 4) | d);
                    }
                    _ => bad = true,
                },
            }
        }
    }
}

/// Writes `prefix` and `words` in hexadecimal, space-separated, and a newline into `out`
/// (at least 2 + 9 · `words.len()` bytes); returns the length.
pub fn hex_line(prefix: u8, words: &[u32], out: &mut [u8]) -> usize {
    let mut at = 0;
    out[at] = prefix;
    at += 1;
    for &w in words {
        out[at] = b' ';
        at += 1;
        for shift in (0..8).rev() {
            out[at] = b"0123456789abcdef"[((w >> (4 * shift)) & 0xF) as usize];
            at += 1;
        }
    }
    out[at] = b'\n';
    at + 1
}
