"""The release binaries the bench scripts run, and the JSON they print.

Cargo's target directory (``CARGO_TARGET_DIR`` or the workspace's ``target``, as ``cargo
metadata`` says) holds them after ``cargo build --release -p ballplate`` (and ``-p ballplate-lqi
--examples`` for the example laws); an environment variable names another build.
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[1]


def target_dir() -> pathlib.Path:
    meta = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps", "--offline"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    )
    return pathlib.Path(json.loads(meta.stdout)["target_directory"])


def binaries(wanted: dict[str, tuple[str, str]]) -> dict[str, str]:
    """`wanted`: name -> (environment variable, path under the target directory). Exits with
    the build command to run when one is missing."""
    found, target = {}, None
    for name, (var, rel) in wanted.items():
        path = os.environ.get(var)
        if not path:
            target = target or target_dir()
            path = str(target / rel)
        if not os.access(path, os.X_OK):
            raise SystemExit(f"{path}: not built (cargo build --release -p ballplate; "
                             "cargo build --release -p ballplate-lqi --examples)")
        found[name] = path
    return found


BALLPLATE = ("BALLPLATE_BIN", "release/ballplate")
CUSTOM_CONTROLLER = ("CUSTOM_CONTROLLER_BIN", "release/examples/custom_controller")


def run_json(cmd: list[str]) -> dict:
    """Runs `cmd` and parses what it prints; exits with its last line of stderr on failure."""
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        last = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else f"exit {p.returncode}"
        raise SystemExit(f"{' '.join(cmd)}: {last}")
    return json.loads(p.stdout)
