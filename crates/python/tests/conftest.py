import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
SCENES = ROOT / "scenes"
MPC3 = SCENES / "paper" / "fig05_mpc3.toml"
PID = SCENES / "paper" / "fig09_pid.toml"


@pytest.fixture
def mpc3():
    return MPC3


# A short scene for the environment tests: 2 s of the paper's MPC3 lab.
SHORT = {"duration_s": 2.0}
