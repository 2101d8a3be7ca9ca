//! End-to-end tests of ballplate live in `tests/`; this library holds what they share.

use std::path::PathBuf;

/// A path inside the repository. The package folder comes from the environment cargo sets
/// when it runs a test, not from the compile-time value: a target folder shared between
/// checkouts (as CI's is) can hold a test binary built in another checkout, and its baked-in
/// path would read that checkout's files.
pub fn repo_path(relative: &str) -> PathBuf {
    let package = std::env::var_os("CARGO_MANIFEST_DIR")
        .map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")), PathBuf::from);
    package.join("..").join(relative)
}
