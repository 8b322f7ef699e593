"""``lander solve`` end to end: exit codes, the JSON summary, files written to --out."""

from __future__ import annotations

import json

import numpy as np
import pytest

from crosscheck.registry import METHODS
from lander.cli import main
from lander.cli.solve import JSON_KEYS

# Source: issue 4, item 5: the --json keys.
ISSUE_KEYS = {
    "problem",
    "method",
    "status",
    "success",
    "cost",
    "final_time",
    "iterations",
    "solve_time",
    "build_time",
}


def _json(capsys):
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


@pytest.mark.parametrize("method", ["trapezoidal", "hermite-simpson", "radau", "multiple-shooting"])
def test_solve_json_with_every_direct_method(method, capsys):
    rc = main(["solve", "nonlinear-hover", "--method", method, "--intervals", "30", "--json"])
    info = _json(capsys)
    assert rc == 0
    assert set(info) == ISSUE_KEYS == set(JSON_KEYS)
    assert info["problem"] == "nonlinear-hover" and info["method"] == method
    assert info["status"] == "SOLVED" and info["success"] is True
    assert info["final_time"] == 4.0  # Source: seed report Sec. VII, t_f = 4 s
    # the cost is the transcription's, near the converged 54.372 (30 intervals: within 1 %)
    assert 53.5 < info["cost"] < 55.0
    assert info["iterations"] >= 1 and info["solve_time"] > 0 and info["build_time"] >= 0


def test_solve_writes_trajectory_files(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["solve", "ascent", "--method", "radau", "--intervals", "40", "--out", str(out)])
    assert rc == 0
    captured = capsys.readouterr()
    assert "SOLVED" in captured.out and "wrote" in captured.out
    assert "lander solve: ascent by radau ..." in captured.err  # progress on stderr
    names = {p.name for p in out.iterdir()}
    wanted = {"trajectory.csv", "trajectory.npz", "states.png", "controls.png", "summary.json"}
    assert wanted <= names
    data = np.load(out / "trajectory.npz")
    assert data["x"].shape[0] == 7 and data["u"].shape[0] == 2
    assert data["t"].shape == (data["x"].shape[1],)
    csv = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert csv.shape == (data["t"].size, 1 + 7 + 2)
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["t", "p_x", "p_z"]
    # the ascent reaches 8 m (target state of the problem)
    np.testing.assert_allclose(data["x"][1, -1], 8.0, atol=1e-6)


def test_solve_never_overwrites_a_foreign_file(tmp_path, capsys):
    (tmp_path / "trajectory.csv").write_text("mine")
    assert main(["solve", "nonlinear-hover", "--intervals", "20", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "trajectory.csv").read_text() == "mine"
    assert (tmp_path / "trajectory-2.csv").exists()


def test_failed_solve_exits_1(capsys):
    rc = main(["solve", "ascent", "--method", "hermite-simpson", "--max-iter", "2", "--json"])
    info = _json(capsys)
    assert rc == 1
    assert info["success"] is False and info["status"] == "MAX_ITERATIONS"


def test_bad_arguments_exit_2(capsys):
    assert main(["solve", "no-such-problem"]) == 2
    assert "no-such-problem" in capsys.readouterr().err
    assert main(["solve", "ascent", "--intervals", "0"]) == 2
    assert "--intervals" in capsys.readouterr().err
    # argparse's own errors come back as exit code 2 too (one line, no usage block)
    assert main(["solve", "ascent", "--method", "no-such-method"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--method" in err


def test_riccati_reports_the_exact_lq_optimum(capsys):
    assert main(["solve", "regulate-hover", "--method", "riccati", "--json"]) == 0
    info = _json(capsys)
    # the value function V(0, x0) of the continuous loop, which the direct methods approach
    # (cross-method: Radau at 100 intervals in test_seed_problems agrees to 2e-7)
    direct = main(["solve", "regulate-hover", "--method", "radau", "--json"])
    assert direct == 0
    np.testing.assert_allclose(info["cost"], _json(capsys)["cost"], rtol=1e-6)


@pytest.mark.parametrize("problem", ["ascent", "mission-flat"])
def test_shooting_starts_from_the_duals(problem, capsys):
    """`--method shooting` needs no costate from the user: it starts from the NLP duals."""
    assert main(["solve", problem, "--method", "shooting", "--json"]) == 0
    info = _json(capsys)
    # Source: seed report, Section VI: t1 = 2.16 s, mission time 8.097 s on M1.
    expected = {"ascent": 2.16, "mission-flat": 8.097}[problem]
    np.testing.assert_allclose(info["final_time"], expected, rtol=2e-3)


def test_lcvx_solves_the_convex_problems_and_refuses_others(capsys):
    assert main(["solve", "mars-min-fuel", "--method", "lcvx", "--json"]) == 0
    info = _json(capsys)
    assert info["success"] and 390.0 < info["cost"] < 400.0  # fuel [kg], 400 kg on board
    assert main(["solve", "regulate-hover", "--method", "lcvx"]) == 2
    err = capsys.readouterr().err  # one line naming the argument and what lcvx accepts
    assert "--method" in err and "lcvx accepts PoweredDescentProblem only" in err


def test_method_table_names():
    # Source: issue 4, item 5: the method names; issue 15, Build 3: scvx (and its PTR variant);
    # issue 22: every method of the crosscheck is a registered method (multi-arc too).
    assert set(METHODS.names()) == {
        "multi-arc",
        "riccati",
        "shooting",
        "collocation",
        "trapezoidal",
        "hermite-simpson",
        "radau",
        "multiple-shooting",
        "lcvx",
        "scvx",
        "ptr",
    }


@pytest.mark.parametrize(
    ("problem", "method", "intervals"),
    [("mars-min-fuel", "lcvx", 20), ("regulate-hover", "riccati", 40)],
)
def test_intervals_is_honoured_by_methods_without_a_transcription(
    problem, method, intervals, tmp_path, capsys
):
    # issue 12: `--method lcvx --intervals N` used to ignore N silently; the SOCP mesh (N
    # intervals, N + 1 nodes) and the Riccati output grid now follow it
    out = tmp_path / method
    assert main(["solve", problem, "--method", method, "--intervals", str(intervals),
                 "--out", str(out), "--json"]) == 0  # fmt: skip
    t = np.load(out / "trajectory.npz")["t"]
    assert t.size == intervals + 1
    np.testing.assert_allclose(np.diff(t), t[-1] / intervals, rtol=1e-9)


def test_lcvx_default_mesh_is_the_problems_own(tmp_path, capsys):
    from ocp.seed.mars import mars_min_fuel

    assert main(["solve", "mars-min-fuel", "--method", "lcvx", "--out", str(tmp_path)]) == 0
    t = np.load(tmp_path / "trajectory.npz")["t"]
    assert t.size == mars_min_fuel().intervals + 1


@pytest.mark.parametrize(
    ("problem", "expected", "rtol"),
    [
        # Source: COPS 3.0 (Dolan, More & Munson 2004), Goddard rocket: h(tf) = 1.01283
        ("goddard", -1.01283, 1e-5),
        # Source: Bryson & Ho 1975, sec. 3.11: J = 4 / (9 l) for l <= 1/6; l = 1/9 gives 4
        ("bryson-denham", 4.0, 1e-9),
    ],
)
def test_multi_arc_is_a_method_of_lander_solve(problem, expected, rtol, capsys):
    """The arc-by-arc indirect solve is a registered method like any other: started from a
    Hermite-Simpson solution's duals, it reaches the published optimum."""
    assert main(["solve", problem, "--method", "multi-arc", "--json"]) == 0
    info = _json(capsys)
    assert info["method"] == "multi-arc" and info["status"] == "SOLVED"
    np.testing.assert_allclose(info["cost"], expected, rtol=rtol)


def test_the_minimum_mesh_is_the_one_whose_half_exists(capsys):
    """`MIN_INTERVALS` is where the N/2 reference starts to exist: below it `coarse_direct`
    has nothing to measure against, and `lander solve` refuses such a mesh (exit 2) for every
    method with a mesh; the Riccati sweep, whose --intervals only samples it, takes N = 1."""
    from crosscheck.measure import MIN_INTERVALS, coarse_direct
    from guidance.direct import HermiteSimpson, solve_direct
    from ocp.seed import regulation_problem

    problem = regulation_problem()
    below = solve_direct(problem, HermiteSimpson(MIN_INTERVALS - 1))
    assert coarse_direct(problem, below) is None
    assert coarse_direct(problem, solve_direct(problem, HermiteSimpson(MIN_INTERVALS))) is not None
    assert MIN_INTERVALS // 2 >= 2
    n = str(MIN_INTERVALS - 1)
    assert main(["solve", "regulate-hover", "--method", "trapezoidal", "--intervals", n]) == 2
    assert "--intervals" in capsys.readouterr().err
    assert main(["solve", "regulate-hover", "--method", "riccati", "--intervals", "1"]) == 0
    assert "SOLVED" in capsys.readouterr().out
