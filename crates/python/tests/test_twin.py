"""ballplate.Twin and ballplate.PresetController: a Python loop equals `ballplate run`."""

import numpy as np
import pandas as pd
import pytest

import ballplate
from conftest import MPC3, SCENES


def preset_loop(scene, seed=None, **kw):
    """The runner's loop (`ballplate_lab::drive`), written in Python."""
    twin = ballplate.Twin(scene, seed=seed, **kw)
    ctl = ballplate.PresetController(scene, **kw)
    while not twin.is_done():
        p = twin.period()
        if p["reset_controller"]:
            ctl.reset()
        compare, record = ctl.tick(p["raw"], p["setpoint"])
        twin.step(compare=compare, record=record)
    return twin.result()


def test_python_loop_equals_run_bit_for_bit():
    loop = preset_loop(MPC3)
    ref = ballplate.run(MPC3)
    pd.testing.assert_frame_equal(loop.table(), ref.table(), check_exact=True)
    a = {k: v for k, v in loop.metrics.items() if k != "wall_s"}
    b = {k: v for k, v in ref.metrics.items() if k != "wall_s"}
    assert a == b
    assert loop.csv_text() == ref.csv_text()


def test_python_loop_equals_run_with_a_controller_reset_fault():
    scene = SCENES / "faults" / "mpc3_controller_reset.toml"
    loop = preset_loop(scene, seed=5, set={"duration_s": 20})
    ref = ballplate.run(scene, seed=5, set={"duration_s": 20})
    assert loop.csv_text() == ref.csv_text()


def test_period_and_step_shapes_and_truth_apart():
    twin = ballplate.Twin(MPC3, set={"duration_s": 1})
    p = twin.period()
    assert p["k"] == 0 and p["raw"].shape == (0, 2) and p["raw"].dtype == np.float32
    assert np.isnan(p["filtered"]).all()
    measured, truth = twin.step(angles=[0.0, 0.0])
    assert measured["raw"].shape == (50, 2)
    assert "ball_plate_pos" not in measured and "ball_plate_pos" in truth
    assert measured["end"] is None and measured["events"]["steps"] == 50
    assert twin.period()["k"] == 1
    assert np.allclose(measured["filtered"], truth["ball_plate_pos"], atol=5e-3)


def test_own_controller_tilts_the_ball_away():
    # A constant tilt rolls the ball off the plate: the run ends there.
    twin = ballplate.Twin(MPC3, set={"duration_s": 30})
    n = 0
    while not twin.is_done():
        measured, _ = twin.step(angles=[np.radians(15), 0.0])
        n += 1
    assert twin.end == "ball_left_plate" and measured["end"] == "ball_left_plate"
    assert n < 600
    r = twin.result()
    assert r.metrics["end"] == "ball_left_plate"


def test_reset_reproduces_and_reseeds():
    twin = ballplate.Twin(MPC3, set={"duration_s": 1})
    first = [twin.step(angles=[0.01, -0.01])[0]["raw"].copy() for _ in range(5)]
    twin.reset()
    again = [twin.step(angles=[0.01, -0.01])[0]["raw"].copy() for _ in range(5)]
    assert all(np.array_equal(a, b, equal_nan=True) for a, b in zip(first, again))
    twin.reset(seed=99)
    other = [twin.step(angles=[0.01, -0.01])[0]["raw"].copy() for _ in range(5)]
    assert not all(np.array_equal(a, b, equal_nan=True) for a, b in zip(first, other))


def test_step_needs_one_command():
    twin = ballplate.Twin(MPC3, set={"duration_s": 1})
    with pytest.raises(ValueError):
        twin.step()
    with pytest.raises(ValueError):
        twin.step(angles=[0, 0], compare=[1500, 1500])
    with pytest.raises(ValueError):
        ballplate.Twin(MPC3, set={"plant.servo.nope": 1})


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [0.0, np.inf], [-np.inf, np.nan]])
def test_step_refuses_non_finite_angles_as_the_env_does(bad):
    twin = ballplate.Twin(MPC3, set={"duration_s": 1})
    k = twin.period()["k"]
    with pytest.raises(ValueError, match="finite"):
        twin.step(angles=bad)
    # Refused before the twin moved: the same period is still the next one.
    assert twin.period()["k"] == k
    twin.step(angles=[0.0, 0.0])
    assert twin.period()["k"] == k + 1
