"""ballplate.ray.sweep: a sweep's points as Ray tasks on a local ray.init(num_cpus=2) give the
table `ballplate sweep` writes."""

import os
import subprocess

import pytest

import ballplate
import ballplate.ray
from conftest import DATA, cli

ray = pytest.importorskip("ray", reason="ray is not installed (crates/python/ci.sh installs it)")

SWEEP = DATA / "sweep_small.toml"


@pytest.fixture(scope="module")
def local_ray():
    # A local instance that sends nothing anywhere: no usage report, no dashboard.
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_ray_sweep_equals_the_command_line(local_ray, tmp_path):
    out = tmp_path / "cli"
    subprocess.run([cli(), "sweep", str(SWEEP), "--out", str(out)], check=True,
                   capture_output=True, text=True)
    s = ballplate.ray.sweep(SWEEP, out=tmp_path / "ray")
    want = (out / "sweep.csv").read_text()
    assert s.csv_text == want
    assert (tmp_path / "ray" / "sweep.csv").read_text() == want
    assert (tmp_path / "ray" / "sweep.manifest.json").read_text() == (out / "sweep.manifest.json").read_text()
    assert [r["index"] for r in s.runs] == list(range(8))
    assert s.table().shape == (8, 16)


def test_ray_shards_merge_into_the_whole_table(local_ray, tmp_path):
    # Two shards as two Ray sweeps, merged by the command line: the unsharded table.
    for i in range(2):
        ballplate.ray.sweep(SWEEP, out=tmp_path / f"s{i}", shard=(i, 2))
    subprocess.run([cli(), "sweep-merge", str(tmp_path / "s0"), str(tmp_path / "s1"),
                    "--out", str(tmp_path / "m")], check=True, capture_output=True, text=True)
    whole = ballplate.sweep(SWEEP, out=tmp_path / "whole")
    assert (tmp_path / "m" / "sweep.csv").read_text() == whole.csv_text


def test_ray_sweep_refuses_bad_input_before_any_task(local_ray, tmp_path):
    with pytest.raises(ValueError, match="shard"):
        ballplate.ray.sweep(SWEEP, shard="2/2")
    with pytest.raises(ValueError, match="mas_kg"):
        ballplate.ray.sweep(SWEEP, set={"plant.ball.mas_kg": 1.0})
