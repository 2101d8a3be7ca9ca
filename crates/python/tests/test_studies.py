"""ballplate.replay, ballplate.sweep and ballplate.calibrate against `ballplate replay`,
`sweep` and `calibrate`: the same numbers, tables and files; the journal's resume; Ctrl-C."""

import json
import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest

import ballplate
from conftest import DATA, cli, interrupt_after

SWEEP = DATA / "sweep_small.toml"
CAL = DATA / "calibrate_small.toml"


def strip(obj, keys=("wall_s", "out")):
    """`obj` without the keys that differ between two runs of the same work (time, folder)."""
    if isinstance(obj, dict):
        return {k: strip(v, keys) for k, v in obj.items() if k not in keys}
    if isinstance(obj, list):
        return [strip(v, keys) for v in obj]
    return obj


# --- replay ---------------------------------------------------------------------------------

def test_replay_equals_the_command_line(tmp_path):
    exe = cli()
    want = json.loads(subprocess.run(
        [exe, "replay", "--json", "--out", str(tmp_path / "cli")],
        check=True, capture_output=True, text=True,
    ).stdout)
    r = ballplate.replay(out=tmp_path / "py")
    got = r.json
    assert strip(got) == strip(want)
    assert got["scores"] == want["scores"] == r.scores
    # The paper's ledger passes through whole: every claim with its section and threshold.
    assert r.ledger == want["ledger"] and len(r.ledger) >= 18
    assert {"section", "claim", "metric", "threshold", "measured", "holds", "signal"} <= set(r.ledger[0])
    # The same files, byte for byte.
    for f in sorted((tmp_path / "cli").glob("*.csv")):
        assert (tmp_path / "py" / f.name).read_bytes() == f.read_bytes(), f.name
    assert len(list((tmp_path / "py").glob("*.rrd"))) == 9
    assert not list((tmp_path / "py").glob("*.partial"))
    # Objects and frames.
    assert r.stems[2] == "fig05_mpc3" and r.runs[2].metrics["controller"] == "mpc3"
    t3 = r.table3()
    assert list(t3["controller"]) == [m["controller"] for m in want["runs"]]
    np.testing.assert_allclose(t3["twin_sum"], [m["ise"]["x"] + m["ise"]["y"] for m in want["runs"]])
    assert {"twin_x_avg", "paper_y_max"} <= set(r.table4().columns)
    assert r.metrics()["ise.x"].tolist() == [m["ise"]["x"] for m in want["runs"]]


def test_replay_with_set_changes_every_scene():
    a = ballplate.replay(set={"duration_s": 5, "plant.ball.rolling_resistance": 0.004})
    b = ballplate.replay(set={"duration_s": 5})
    assert a.json["overrides"] == ["duration_s=5", "plant.ball.rolling_resistance=0.004"]
    assert all(abs(x.metrics["duration_s"] - 5) < 1e-6 for x in a.runs)
    assert [x.csv_text() for x in a.runs] != [x.csv_text() for x in b.runs]


def test_replay_refuses_controller_keys_before_writing(tmp_path):
    with pytest.raises(ValueError, match="own controller"):
        ballplate.replay(out=tmp_path / "o", set={"controller.preset": "lqr2"})
    assert not (tmp_path / "o").exists()


def test_ctrl_c_stops_a_replay_and_writes_nothing_cut_short(tmp_path):
    out = tmp_path / "o"
    with interrupt_after(0.5), pytest.raises(KeyboardInterrupt):
        ballplate.replay(out=out, jobs=2, set={"duration_s": 86400})
    assert list(out.iterdir()) == []


# --- sweep ----------------------------------------------------------------------------------


def cli_sweep(tmp_path, *extra):
    out = tmp_path / "cli"
    subprocess.run([cli(), "sweep", str(SWEEP), "--out", str(out), *extra], check=True,
                   capture_output=True, text=True)
    return out


def test_sweep_table_equals_the_command_lines_csv(tmp_path):
    out = cli_sweep(tmp_path)
    want = (out / "sweep.csv").read_text()
    s = ballplate.sweep(SWEEP, out=tmp_path / "py", jobs=2)
    assert s.csv_text == want
    assert (tmp_path / "py" / "sweep.csv").read_text() == want
    assert (tmp_path / "py" / "sweep.manifest.json").is_file()
    assert not list((tmp_path / "py").glob("*.journal.jsonl"))
    t = s.table()
    pd.testing.assert_frame_equal(t, pd.read_csv(out / "sweep.csv"))
    assert list(t.columns[:5]) == ["index", "plant.ball.rolling_resistance", "controller.preset",
                                   "seed", "end"]
    assert len(t) == 8 and s.early == 0
    assert [r["index"] for r in s.runs] == list(range(8))


def test_sweep_shard_equals_the_command_lines_shard(tmp_path):
    out = cli_sweep(tmp_path, "--shard", "1/3")
    s = ballplate.sweep(SWEEP, out=tmp_path / "py", shard=(1, 3))
    assert s.csv_text == (out / "sweep_1_of_3.csv").read_text()
    assert s.file.endswith("sweep_1_of_3.csv")
    with pytest.raises(ValueError, match="shard"):
        ballplate.sweep(SWEEP, out=tmp_path / "bad", shard="3/3")


def test_sweep_resumes_from_a_partial_journal(tmp_path):
    out = tmp_path / "py"
    # A folder where the table should go keeps the sweep from finishing: every run is then in
    # the journal and no table is written.
    (out / "sweep.csv").mkdir(parents=True)
    (out / "sweep.csv" / "keep").write_text("")
    with pytest.raises(ValueError, match="cannot write"):
        ballplate.sweep(SWEEP, out=out)
    journal = out / "sweep.journal.jsonl"
    lines = journal.read_text().splitlines(keepends=True)
    assert len(lines) == 8
    # Keep three finished runs and half of a fourth line, as a kill mid-write leaves it.
    journal.write_text("".join(lines[:3]) + lines[3][: len(lines[3]) // 2])
    shutil.rmtree(out / "sweep.csv")
    s = ballplate.sweep(SWEEP, out=out)
    assert any("dropped" in n for n in s.notices), s.notices
    assert any("resuming: 3 of 8" in n for n in s.notices), s.notices
    assert s.csv_text == (cli_sweep(tmp_path) / "sweep.csv").read_text()
    assert not journal.exists()


def test_sweep_refuses_a_bad_key_before_running(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(SWEEP.read_text().replace("rolling_resistance", "rolling_resistanc")
                   .replace('"steps_2s.toml"', f'"{DATA / "steps_2s.toml"}"'))
    with pytest.raises(ValueError, match="rolling_resistanc"):
        ballplate.sweep(bad, out=tmp_path / "o")


def test_ctrl_c_stops_a_sweep_and_writes_no_table(tmp_path):
    out = tmp_path / "o"
    with interrupt_after(0.5), pytest.raises(KeyboardInterrupt):
        ballplate.sweep(SWEEP, out=out, jobs=1, set={"duration_s": 86400})
    assert not (out / "sweep.csv").exists()
    assert not list(out.glob("*.partial"))


# --- calibrate ------------------------------------------------------------------------------


def test_calibrate_equals_the_command_line(tmp_path):
    exe = cli()
    want = json.loads(subprocess.run(
        [exe, "calibrate", str(CAL), "--json", "--seed", "3", "--out", str(tmp_path / "cli")],
        check=True, capture_output=True, text=True,
    ).stdout)
    c = ballplate.calibrate(CAL, seed=3, out=tmp_path / "py")
    assert strip(c.json) == strip(want)
    for key in ["fitted", "objective", "evaluations", "targets", "sensitivity"]:
        assert key in c.json
    assert c.fitted == want["fitted"] and c.objective == want["objective"]
    assert c.sensitivity == want["sensitivity"]
    assert c.predictions == want["predictions"]
    assert [p["metric"] for p in c.predictions] == ["ise"]
    for name in ["plant.toml", "report.md", "report.json"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    assert c.report_md == (tmp_path / "cli" / "report.md").read_text()
    assert list(c.parameters()["key"]) == ["plant.ball.viscous_rolling_s"]
    assert len(c.targets_table()) == 1
    # The fitted plant file runs.
    assert ballplate.run(DATA / "steps_2s.toml", plant=tmp_path / "py" / "plant.toml").end == "completed"


def test_calibrate_bad_file_is_value_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(CAL.read_text().replace("viscous_rolling_s", "viscous_rolling")
                   .replace('"steps_2s.toml"', f'"{DATA / "steps_2s.toml"}"'))
    with pytest.raises(ValueError, match="viscous_rolling"):
        ballplate.calibrate(bad, out=None)


def larger_calibration(tmp_path, particles, iterations, duration_s):
    """The small calibration with more candidates and generations, on a longer scene."""
    path = tmp_path / f"cal_{particles}_{iterations}.toml"
    scene = f"scene_{duration_s:g}s.toml"
    path.write_text(CAL.read_text().replace('"steps_2s.toml"', f'"{scene}"')
                    .replace("particles = 2", f"particles = {particles}")
                    .replace("iterations = 1", f"iterations = {iterations}"))
    (tmp_path / scene).write_text(
        (DATA / "steps_2s.toml").read_text().replace("duration_s = 2.0", f"duration_s = {duration_s}"))
    return path


def test_ctrl_c_stops_a_calibration_and_writes_no_report(tmp_path):
    long = larger_calibration(tmp_path, 8, 20, 20.0)
    with interrupt_after(0.5), pytest.raises(KeyboardInterrupt):
        ballplate.calibrate(long, out=tmp_path / "o", jobs=1)
    # No report, only the journal a second call would go on from.
    assert [p.name for p in (tmp_path / "o").iterdir()] == ["calibration.journal.jsonl"]


def test_a_stopped_calibration_goes_on_from_its_journal(tmp_path):
    # A fit of some seconds: stopped part way, the same call goes on to the report an
    # uninterrupted one writes, byte for byte; fresh=True starts over and gets it too.
    medium = larger_calibration(tmp_path, 4, 3, 6.0)
    ballplate.calibrate(medium, out=tmp_path / "whole", jobs=1)
    with interrupt_after(0.4), pytest.raises(KeyboardInterrupt):
        ballplate.calibrate(medium, out=tmp_path / "o", jobs=1)
    journal = tmp_path / "o" / "calibration.journal.jsonl"
    assert len(journal.read_text().splitlines()) > 1, "nothing kept before the stop"
    ballplate.calibrate(medium, out=tmp_path / "o", jobs=1)
    assert not journal.exists()
    for name in ("plant.toml", "report.md", "report.json"):
        assert (tmp_path / "o" / name).read_bytes() == (tmp_path / "whole" / name).read_bytes(), name
    # A journal of another seed is refused, naming the way out.
    with interrupt_after(0.4), pytest.raises(KeyboardInterrupt):
        ballplate.calibrate(medium, out=tmp_path / "o", jobs=1, seed=1)
    with pytest.raises(ValueError, match="--fresh"):
        ballplate.calibrate(medium, out=tmp_path / "o", jobs=1, seed=2)
    ballplate.calibrate(medium, out=tmp_path / "o", jobs=1, seed=2, fresh=True)
