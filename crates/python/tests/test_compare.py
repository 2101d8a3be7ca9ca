"""ballplate.compare from Python, a Python callable among the laws: a law against itself under
another name has no winner, a callable's rows are the runs ballplate.run makes of it on the
rig's plant (the worst rig's plant file reruns its row), a law against a softer copy wins
exactly where its runs are better (each pair drawn), bad laws are refused before anything
runs, and crates/python/README.md's comparison runs as written."""

import pytest

import ballplate
from conftest import DATA, MPC3, ROOT, readme_block, run_as_written

RIGS = DATA / "rigs_small.toml"  # 2 draws of each of the two plausible models, seed 0
SHORT = {"duration_s": 4.0}


def pd_law(x, setpoint, u_prev):
    return [-3.6 * (x[0] - setpoint[0]) - 2.7 * x[1], -3.6 * (x[2] - setpoint[1]) - 2.7 * x[3]]


def soft_pd(x, setpoint, u_prev):
    return [0.5 * u for u in pd_law(x, setpoint, u_prev)]


def ise(run):
    return run.metrics["ise"]["x"] + run.metrics["ise"]["y"]


def test_a_python_law_against_itself_has_no_winner_and_reruns_alone(tmp_path):
    c = ballplate.compare(MPC3, [pd_law, ("pd_again", pd_law)], rigs=RIGS, out=tmp_path, set=SHORT)
    v = c.verdicts[0]
    assert (v["a"], v["b"]) == (0, 1)
    assert v["a_beats"] == 0 and v["b_beats"] == 0
    runs = c.runs
    assert len(runs) == 2 * 4 and set(runs["spec"]) == {"pd_law", "pd_again"}
    assert (runs["end"] == "completed").all()
    # The worst rig's plant file, run alone with the callable, gives its row's ISE.
    worst = v["worst"]
    plant = tmp_path / "worst_law0_vs_law1.toml"
    assert str(plant) in c.files
    alone = ballplate.run(MPC3, seed=worst["seed"], plant=str(plant), set=SHORT, law=pd_law)
    assert ise(alone) == sum(worst["a"]["ise"]), (ise(alone), worst["a"]["ise"])  # [x, y]


def test_a_law_beats_its_softer_copy_exactly_where_its_runs_are_better(tmp_path):
    c = ballplate.compare(MPC3, [pd_law, soft_pd, "mpc3"], rigs=RIGS, out=tmp_path, set=SHORT)
    runs = c.runs
    ours = runs[runs["spec"] == "pd_law"].set_index(["rig", "seed"])["ise"]
    soft = runs[runs["spec"] == "soft_pd"].set_index(["rig", "seed"])["ise"]
    v = next(v for v in c.verdicts if (v["a"], v["b"]) == (0, 1))
    wins = [case for case in v["cases"] if case["a_beats"]]
    assert len(wins) == sum(ours < soft)
    for case in v["cases"]:
        key = (case["rig"], case["seed"])
        assert case["a_beats"] == bool(ours[key] < soft[key]), case
    assert "mpc3" in c.table
    # One picture per pair, as the command line draws them, each a whole PNG.
    names = sorted(p.rsplit("/", 1)[-1] for p in c.plots)
    assert names == ["compare_law0_vs_law1.png", "compare_law0_vs_law2.png",
                     "compare_law1_vs_law2.png"], names
    for p in c.plots:
        data = open(p, "rb").read()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[-8:-4] == b"IEND", p


@pytest.mark.parametrize("laws, error", [
    ([pd_law], ValueError),                      # one law
    ([pd_law, "mpc9"], ValueError),              # no such preset
    ([pd_law, ("pd_law", soft_pd)], ValueError),  # one name twice
    ([pd_law, 42], TypeError),
])
def test_bad_laws_are_refused_before_anything_runs(tmp_path, laws, error):
    with pytest.raises(error) as e:
        ballplate.compare(MPC3, laws, rigs=RIGS, out=tmp_path / "out", set=SHORT)
    assert "\n" not in str(e.value)
    assert not (tmp_path / "out" / "compare.json").exists()


def test_an_exception_in_a_law_is_raised(tmp_path):
    def broken(x, setpoint, u_prev):
        raise ZeroDivisionError("the law's own bug")

    with pytest.raises(ZeroDivisionError, match="own bug"):
        ballplate.compare(MPC3, [broken, "mpc3"], rigs=RIGS, out=tmp_path, set=SHORT)


def test_the_readmes_comparison_runs_as_written(tmp_path):
    readme = ROOT / "crates" / "python" / "README.md"
    scope = run_as_written(readme_block(readme, "<!-- compare:"), str(readme), tmp_path)
    c = scope["c"]
    assert [law["spec"] for law in c.json["laws"]] == ["mpc3", "mpc3:solver=qp", "pd"]
    cases = len(c.json["rigs"]) * len(c.json["seeds"])
    assert len(c.runs) == 3 * cases and (c.runs["end"] == "completed").all()
    v = c.verdicts[0]
    assert (v["a"], v["b"]) == (0, 1) and 0.0 <= v["a_beats"] <= 1.0
    assert len(c.plots) == 3 and all(p.startswith(str(tmp_path)) for p in c.plots)
