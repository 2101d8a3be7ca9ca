"""ballplate.run: the numbers of `ballplate run`, the table of its CSV, its errors."""

import json
import math
import subprocess

import numpy as np
import pandas as pd
import pytest

import ballplate
from conftest import MPC3, PID, ROOT, SCENES, cli, interrupt_after


def strip_wall(m):
    return {k: v for k, v in m.items() if k != "wall_s"}


def test_same_scene_and_seed_give_identical_runs():
    a = ballplate.run(MPC3, seed=3, set={"duration_s": 10})
    b = ballplate.run(MPC3, seed=3, set={"duration_s": 10})
    assert strip_wall(a.metrics) == strip_wall(b.metrics)
    assert a.csv_text() == b.csv_text()
    c = ballplate.run(MPC3, seed=4, set={"duration_s": 10})
    assert c.csv_text() != a.csv_text()


def test_metrics_are_the_run_json_contract():
    r = ballplate.run(MPC3, set={"duration_s": 10})
    m = r.metrics
    for key in ["scene", "controller", "end", "duration_s", "ise", "settling_s", "overshoot_pct",
                "stalls", "panel_dropouts", "physics_steps", "wall_s"]:
        assert key in m
    assert m["scene"] == "fig05_mpc3" and m["controller"] == "mpc3"
    assert m["end"] == "completed" and r.end == "completed"
    assert m["physics_steps"] == 10_000
    assert set(m["ise"]) == {"x", "y"} and m["ise"]["x"] > 0


def test_table_has_the_csv_columns_and_numbers(tmp_path):
    r = ballplate.run(MPC3, set={"duration_s": 5})
    t = r.table()
    assert isinstance(t, pd.DataFrame)
    assert list(t.columns) == ballplate.CSV_HEADER.split(",")
    assert len(t) == 100
    csv = tmp_path / "run.csv"
    r.save(csv=csv)
    assert csv.read_text() == r.csv_text()
    assert not list(tmp_path.glob("*.partial"))
    back = pd.read_csv(csv, keep_default_na=False, na_values=[""])
    for col in t.columns:
        if col == "fault":
            assert ["" if pd.isna(v) else str(v) for v in back[col]] == list(t[col])
        else:
            np.testing.assert_array_equal(back[col].to_numpy(float), t[col].to_numpy(float), err_msg=col)


def test_save_writes_a_recording(tmp_path):
    r = ballplate.run(MPC3, set={"duration_s": 2})
    rrd = tmp_path / "run.rrd"
    r.save(rrd=rrd)
    assert rrd.stat().st_size > 1000
    assert rrd.read_bytes()[:4] == b"RRF2"


def test_scene_text_runs_like_its_file():
    text = MPC3.read_text()
    a = ballplate.run(text, set={"duration_s": 3})
    b = ballplate.run(MPC3, set={"duration_s": 3})
    assert a.csv_text() == b.csv_text()


def test_set_accepts_dicts_and_cli_strings():
    a = ballplate.run(MPC3, set={"duration_s": 3, "plant.ball.rolling_resistance": 0.004})
    b = ballplate.run(MPC3, set=["duration_s=3", "plant.ball.rolling_resistance=0.004"])
    c = ballplate.run(MPC3, set={"duration_s": 3})
    assert a.csv_text() == b.csv_text()
    assert a.csv_text() != c.csv_text()


def test_plant_file_applies_its_keys():
    a = ballplate.run(MPC3, set={"duration_s": 5}, plant=SCENES / "labs" / "ideal_lab.toml")
    b = ballplate.run(MPC3, set={"duration_s": 5})
    assert a.csv_text() != b.csv_text()


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(set={"plant.ball.mas_kg": 0.1}), ["mas_kg"]),
        (dict(set={"plant.ball.mass_kg": -1}), ["mass_kg"]),
        (dict(set=["plant.ball.mass_kg"]), ["KEY=VALUE"]),
        (dict(set={"controller.preset": "nope"}), ["controller.preset"]),
    ],
)
def test_bad_input_is_one_line_value_error(kwargs, words):
    with pytest.raises(ValueError) as e:
        ballplate.run(MPC3, **kwargs)
    msg = str(e.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg


def test_bad_scene_is_value_error():
    with pytest.raises(ValueError, match="cannot read the scene file"):
        ballplate.run(ROOT / "no_such_scene.toml")
    with pytest.raises(ValueError, match="<scene>"):
        ballplate.run("[controller]\npreset = 3\n")
    with pytest.raises(ValueError):
        ballplate.check(MPC3, set={"constraints.u_max_deg": 90})
    assert "preset = \"mpc3\"" in ballplate.check(MPC3)


def test_ctrl_c_raises_keyboard_interrupt():
    # SIGINT 0.2 s into a run of a simulated day: the run stops and raises.
    with interrupt_after(0.2), pytest.raises(KeyboardInterrupt):
        ballplate.run(MPC3, set={"duration_s": 86400})


@pytest.mark.parametrize("scene", [MPC3, PID])
def test_metrics_equal_the_command_line(scene, tmp_path):
    exe = cli()
    csv = tmp_path / "cli.csv"
    out = subprocess.run(
        [exe, "run", str(scene), "--json", "--seed", "2", "--set", "duration_s=10", "--csv", str(csv)],
        check=True, capture_output=True, text=True,
    ).stdout
    want = json.loads(out)
    r = ballplate.run(scene, seed=2, set={"duration_s": 10})
    assert strip_wall(r.metrics) == strip_wall(want)
    assert r.csv_text() == csv.read_text()
