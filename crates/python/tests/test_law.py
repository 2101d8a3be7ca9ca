"""ballplate.run(scene, law=f): a Python function as the control law inside the Rust loop."""

import math
import pathlib

import numpy as np
import pytest

import ballplate
from conftest import MPC3, interrupt_after, readme_block, run_as_written

README = pathlib.Path(__file__).resolve().parents[1] / "README.md"
SHORT = {"duration_s": 5}


def readme_example() -> str:
    return readme_block(README, "<!-- law-example:")


def test_the_readme_example_runs_exactly_as_written(tmp_path, capsys):
    scope = run_as_written(readme_example(), "README.md", tmp_path)
    run = scope["run"]
    assert run.end == "completed"
    assert run.metrics["controller"] == "pd"
    assert (tmp_path / "pd.rrd").stat().st_size > 0
    csv = (tmp_path / "pd.csv").read_text()
    assert csv == run.csv_text()
    assert "completed" in capsys.readouterr().out


def test_the_law_sees_the_estimate_setpoint_and_u_prev():
    seen = []

    def law(x, setpoint, u_prev):
        seen.append((x.copy(), setpoint.copy(), u_prev.copy()))
        return [0.01, -0.01]

    run = ballplate.run(MPC3, law=law, set=SHORT)
    assert seen, "the law was never called"
    x, sp, u = seen[-1]
    assert x.shape == (4,) and sp.shape == (2,) and u.shape == (2,)
    assert x.dtype == np.float64
    # u(k−1) is the law's own last answer, as the projection passed it (f32).
    assert u == pytest.approx([0.01, -0.01], abs=1e-7)
    table = run.table()
    # The table's set-point is in mm, the law's in m.
    assert sp[0] * 1e3 == pytest.approx(table["x_sp_mm"].iloc[-1], abs=1e-3)


def test_an_exception_in_the_law_is_raised_and_nothing_is_written(tmp_path):
    calls = []

    def law(x, setpoint, u_prev):
        calls.append(1)
        if len(calls) == 10:
            raise ZeroDivisionError("the law broke at its tenth call")
        return [0.0, 0.0]

    with pytest.raises(ZeroDivisionError, match="tenth call"):
        ballplate.run(MPC3, law=law, set=SHORT)
    # The run ended at the exception: the law was not called again.
    assert len(calls) == 10
    assert list(tmp_path.iterdir()) == []


def test_an_answer_that_is_not_two_angles_is_a_type_error():
    with pytest.raises(TypeError, match="two servo-arm angles"):
        ballplate.run(MPC3, law=lambda x, sp, u: "tilt", set=SHORT)
    with pytest.raises(TypeError, match="two servo-arm angles"):
        ballplate.run(MPC3, law=lambda x, sp, u: [0.0, 0.0, 0.0], set=SHORT)


def test_a_nan_from_the_law_holds_the_servos_and_never_reaches_the_timer():
    def law(x, setpoint, u_prev):
        return [math.nan, math.inf]

    run = ballplate.run(MPC3, law=law, set=SHORT)
    assert run.end == "completed"
    t = run.table()
    for axis in (1, 2):
        assert np.isfinite(t[f"u{axis}_cmd_deg"]).all()
        assert (t[f"u{axis}_cmd_deg"] == 0.0).all()


def test_none_levels_the_plate():
    run = ballplate.run(MPC3, law=lambda x, sp, u: None, set=SHORT)
    assert run.end == "completed"
    assert (run.table()["u1_cmd_deg"] == 0.0).all()


def test_ctrl_c_reaches_the_law_and_ends_the_run():
    # The law runs on the calling thread, so the signal's KeyboardInterrupt is raised in it
    # and ends the run like any exception.
    with interrupt_after(0.5), pytest.raises(KeyboardInterrupt):
        ballplate.run(MPC3, law=lambda x, sp, u: [0.0, 0.0], set={"duration_s": 86400})
