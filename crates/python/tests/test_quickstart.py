"""The Python quick starts of the repository's README and of crates/python/README.md run as
written: ballplate.run, a law of one's own, BallPlate-v1 and its Rust-stepped vector env."""

import numpy as np
import pytest

from ballplate.vector import BallPlateVectorEnv
from conftest import ROOT, readme_block, run_as_written


def quickstart(readme):
    return readme_block(readme, "<!-- quickstart:")


@pytest.mark.parametrize("readme", [ROOT / "README.md", ROOT / "crates" / "python" / "README.md"])
def test_the_quick_start_runs_as_written(readme, tmp_path):
    scope = run_as_written(quickstart(readme), str(readme), tmp_path)
    assert "BallPlate-v0" not in quickstart(readme)
    assert scope["mine"].metrics["controller"] == "pd" and scope["mine"].end == "completed"
    assert scope["env"].spec.id == "ballplate/BallPlate-v1"
    assert 0.0 <= scope["reward"] <= 1.0 and scope["obs"].shape[1:] == (10,)
    vec = next(v for k, v in scope.items() if k in ("vec", "envs"))
    assert isinstance(vec.unwrapped, BallPlateVectorEnv)
    assert scope["obs"].shape == (vec.num_envs, 10)
    assert np.all((scope["rewards"] >= 0.0) & (scope["rewards"] <= 1.0))
