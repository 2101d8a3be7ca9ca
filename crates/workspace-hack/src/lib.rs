//! No code: this crate exists for its `Cargo.toml`, which turns on, for the command line and
//! the Python extension, the features of shared dependencies that the workspace's test build
//! turns on, so that `cargo run -p ballplate` and `cargo test --workspace` share one build.
#![no_std]
