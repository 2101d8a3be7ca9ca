#!/usr/bin/env bash
# Every test of ballplate in one command: the Rust workspace (unit, integration, property and
# end-to-end tests, in the release profile the run command builds), then the Python package's
# pytest suite (crates/python/ci.sh: a venv with what it needs, the extension built and
# installed, pytest). Exits non-zero when anything fails.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo test --release --workspace

# The Python tests check `ballplate.run` against the command line built above.
target="${CARGO_TARGET_DIR:-target}"
export BALLPLATE_BIN="$target/release/ballplate"
bash crates/python/ci.sh
