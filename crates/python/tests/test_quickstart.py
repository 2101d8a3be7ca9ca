"""The Python quick starts of the repository's README and of crates/python/README.md run as
written: ballplate.run, a law of one's own, BallPlate-v1 and its Rust-stepped vector env."""

import os
import re

import numpy as np
import pytest

from ballplate.vector import BallPlateVectorEnv
from conftest import ROOT


def quickstart(readme):
    text = readme.read_text()
    marker = text.index("<!-- quickstart:")
    block = re.search(r"```python\n(.*?)```", text[marker:], re.S)
    assert block, f"{readme}: the quick start is missing"
    return block.group(1)


@pytest.mark.parametrize("readme", [ROOT / "README.md", ROOT / "crates" / "python" / "README.md"])
def test_the_quick_start_runs_as_written(readme, tmp_path):
    (tmp_path / "scenes").symlink_to(ROOT / "scenes")
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        scope: dict = {}
        exec(compile(quickstart(readme), str(readme), "exec"), scope)
    finally:
        os.chdir(here)
    assert "BallPlate-v0" not in quickstart(readme)
    assert scope["mine"].metrics["controller"] == "pd" and scope["mine"].end == "completed"
    assert scope["env"].spec.id == "ballplate/BallPlate-v1"
    assert 0.0 <= scope["reward"] <= 1.0 and scope["obs"].shape[1:] == (10,)
    vec = next(v for k, v in scope.items() if k in ("vec", "envs"))
    assert isinstance(vec.unwrapped, BallPlateVectorEnv)
    assert scope["obs"].shape == (vec.num_envs, 10)
    assert np.all((scope["rewards"] >= 0.0) & (scope["rewards"] <= 1.0))
