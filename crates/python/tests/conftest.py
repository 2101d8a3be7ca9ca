import contextlib
import os
import pathlib
import re
import shutil
import signal

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
SCENES = ROOT / "scenes"
MPC3 = SCENES / "paper" / "fig05_mpc3.toml"
PID = SCENES / "paper" / "fig09_pid.toml"
# Small sweep and calibration files of the tests.
DATA = pathlib.Path(__file__).resolve().parent / "data"


@pytest.fixture
def mpc3():
    return MPC3


# A short scene for the environment tests: 2 s of the paper's MPC3 lab.
SHORT = {"duration_s": 2.0}


def cli():
    """The `ballplate` command to compare with ($BALLPLATE_BIN or on PATH); skips without."""
    exe = os.environ.get("BALLPLATE_BIN") or shutil.which("ballplate")
    if not exe:
        pytest.skip("no ballplate binary (set BALLPLATE_BIN) to compare with")
    return exe


@contextlib.contextmanager
def interrupt_after(seconds):
    """Sends this process SIGINT (Ctrl-C) `seconds` into the block."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    alarm = signal.signal(signal.SIGALRM, lambda *_: os.kill(os.getpid(), signal.SIGINT))
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, alarm)
        signal.signal(signal.SIGINT, old)


def readme_block(readme, marker):
    """The first ```python block after `marker` in `readme`."""
    text = readme.read_text()
    block = re.search(r"```python\n(.*?)```", text[text.index(marker):], re.S)
    assert block, f"{readme}: no python block after {marker!r}"
    return block.group(1)


def run_as_written(code, name, tmp_path):
    """Runs `code` from `tmp_path`, which holds the repository's scenes/, as a reader would;
    returns its variables."""
    (tmp_path / "scenes").symlink_to(SCENES)
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        scope: dict = {}
        exec(compile(code, name, "exec"), scope)
    finally:
        os.chdir(here)
    return scope
