//! Scratch folders for the tests of every crate (and for examples that write files): one
//! type, so that each suite leaves nothing behind in the same way.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

/// An empty folder of its own under the system's temporary one, removed when dropped (a test
/// that ends, passed or failed), so that runs of a suite leave nothing behind.
pub struct Scratch(PathBuf);

impl Scratch {
    /// The folder `name`, made unique to this process, emptied if a killed run left it.
    ///
    /// # Panics
    /// When the folder cannot be made: scratch space is what tests stand on.
    pub fn new(name: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir)
            .unwrap_or_else(|e| panic!("cannot make {}: {e}", dir.display()));
        Scratch(dir)
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<OsStr> for Scratch {
    fn as_ref(&self) -> &OsStr {
        self.0.as_os_str()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[cfg(test)]
mod tests {
    use super::Scratch;

    #[test]
    fn a_scratch_folder_starts_empty_and_is_gone_once_dropped() {
        let path = {
            let s = Scratch::new("ballplate-scratch-self");
            assert!(std::fs::read_dir(&*s).unwrap().next().is_none());
            std::fs::write(s.join("a.txt"), b"x").unwrap();
            s.to_path_buf()
        };
        assert!(!path.exists());
        // A folder a killed run left behind is emptied.
        std::fs::create_dir_all(&path).unwrap();
        std::fs::write(path.join("stale.txt"), b"x").unwrap();
        let s = Scratch::new("ballplate-scratch-self");
        assert!(std::fs::read_dir(&*s).unwrap().next().is_none());
    }
}
