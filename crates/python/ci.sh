#!/usr/bin/env bash
# The Python package's tests on a fresh machine: a venv at ${BALLPLATE_VENV:-~/.cache/ballplate-venv}
# with what the tests need, the extension built in release (reusing CARGO_TARGET_DIR's
# workspace build when set) and installed into it, then pytest. Exits non-zero on failure.
# BALLPLATE_BIN=path/to/ballplate also checks `run`, `replay`, `sweep` and `calibrate` against
# the command line.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="${BALLPLATE_VENV:-$HOME/.cache/ballplate-venv}"
python="${PYTHON:-python3}"

if [[ ! -x "$venv/bin/python" ]]; then
    "$python" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet "maturin>=1.9.4,<2" numpy pandas "gymnasium>=1.0,<2" pytest
# Ray for tests/test_ray.py (a local ray.init(num_cpus=2)): current ray has wheels for CPython
# >= 3.10 (this machine's 3.11: about 30 s to install, 250 MB); on an older Python the test
# skips, saying so.
if "$venv/bin/python" -c 'import sys; sys.exit(sys.version_info < (3, 10))'; then
    "$venv/bin/python" -m pip install --quiet "ray>=2.9"
else
    echo "ci.sh: no ray for Python < 3.10; tests/test_ray.py will skip" >&2
fi

# maturin builds with cargo, so CARGO_TARGET_DIR (when set) is where the build goes and what
# it reuses. `maturin develop` installs into the venv it runs in.
cd "$here"
VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" \
    "$venv/bin/maturin" develop --release --quiet

cd "$here/tests"
exec "$venv/bin/python" -m pytest -q "$@"
