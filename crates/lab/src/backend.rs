//! Where a preset's controller runs: on the host, or in the firmware image under QEMU.

use std::path::Path;

/// Where the controller runs.
pub enum Backend<'a> {
    /// Software in the loop: the shared tick on the host.
    Sil,
    /// Processor in the loop: the shared tick in the firmware's `pil` image under QEMU.
    Pil {
        /// The firmware's `pil` image.
        elf: &'a Path,
    },
}
