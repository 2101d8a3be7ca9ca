#!/usr/bin/env bash
# Every test of ballplate in one command: the Rust workspace (unit, integration, property and
# end-to-end tests, in the release profile the run command builds), then the Python package's
# pytest suite (crates/python/ci.sh: a venv with what it needs, the extension built and
# installed, pytest). Exits non-zero when anything fails. Run it from anywhere, with or
# without CARGO_TARGET_DIR: the build directory is cargo's own answer, made absolute, because
# the Python part changes directory before it builds and tests.
set -euo pipefail
cd "$(dirname "$0")/.."

# A relative CARGO_TARGET_DIR means "relative to where cargo runs"; pin it to the root here so
# the Python build below (run from crates/python) reuses the same directory.
if [[ -n "${CARGO_TARGET_DIR:-}" && "$CARGO_TARGET_DIR" != /* ]]; then
    export CARGO_TARGET_DIR="$PWD/$CARGO_TARGET_DIR"
fi

cargo test --release --workspace

# The Python tests check `ballplate.run` against the command line built above. cargo knows
# where that is (CARGO_TARGET_DIR, a config file's build.target-dir, or ./target).
target="$(cargo metadata --format-version 1 --no-deps --offline \
    | python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')"
export CARGO_TARGET_DIR="$target"
export BALLPLATE_BIN="$target/release/ballplate"
if [[ ! -x "$BALLPLATE_BIN" ]]; then
    echo "tests/all.sh: $BALLPLATE_BIN was not built by the tests above" >&2
    exit 1
fi
bash crates/python/ci.sh
