"""Successive convexification in the crosscheck: accuracy record, dual costate and nu,
certificate (passes on a correct SCvx solution, FAILS on corrupted costates) and comparison
with Hermite-Simpson, each with its measured tolerances."""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from crosscheck.certificate import Verdict, certify
from crosscheck.comparison import compare
from crosscheck.methods import method_of
from crosscheck.registry import METHODS
from crosscheck.scp import coarse_scp, scp_costate
from guidance.convex import SCvxOptions, solve_scvx
from guidance.direct import HermiteSimpson, IpoptOptions, solve_direct
from ocp import FixedTime, OptimalControlProblem, TargetState, seed


@pytest.fixture(scope="module")
def hover():
    problem = seed.nonlinear_hover_problem()
    return problem, solve_scvx(problem, options=SCvxOptions(intervals=50))


def test_scp_result_carries_its_accuracy(hover):
    _, res = hover
    acc = res.accuracy
    assert acc.method == "scvx" and acc.state_order == acc.costate_order == 2.0
    np.testing.assert_allclose(acc.step, res.final_time / 50, rtol=1e-12)
    assert 0 < acc.solver_tolerance <= 1e-7
    zoh = solve_scvx(seed.nonlinear_hover_problem(), options=SCvxOptions(intervals=10, hold="zoh"))
    assert zoh.accuracy.state_order == zoh.accuracy.control_order == 1.0


def test_nu_from_the_terminal_dual_has_the_library_sign():
    """min int_0^1 u^2, dx = u, x(0) = 0, x(1) = 1: u = 1, and H = u^2 + p u minimised by
    u = -p/2 gives p = -2 constant; p(tf) = (dh/dx)^T nu with h = x - 1, so nu = -2.
    Source: closed form (PMP by hand)."""
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    problem = OptimalControlProblem(
        name="min-energy-transfer", state=x, control=u, dynamics=u, running_cost=u**2,
        initial_state=[0.0], final_time=FixedTime(1.0),
        terminal=TargetState(indices=(0,), values=(1.0,)),
    )  # fmt: skip
    res = solve_scvx(problem, options=SCvxOptions(intervals=10))
    assert res.success, res.message
    np.testing.assert_allclose(res.nu, [-2.0], rtol=1e-6)
    np.testing.assert_allclose(res.trajectory.costate[0], -2.0, rtol=1e-6)
    cert = certify(problem, res)
    assert cert.verdict is Verdict.PASS, [c.as_dict() for c in cert.checks if not c.passed]


def test_certify_passes_on_a_correct_scvx_hover_solution(hover):
    problem, res = hover
    assert res.success, res.message
    cert = certify(problem, res)
    assert cert.verdict is Verdict.PASS, [c.as_dict() for c in cert.checks if not c.passed]
    # every tolerance is measured against the same algorithm on N/2 = 25 intervals
    src = cert.check("costate_equation").tolerance_source
    assert "N/2 = 25 intervals (scvx)" in src
    assert coarse_scp(problem, res).options.intervals == 25
    # the result's owner is the SCvx method of the registry, by type and algorithm
    assert method_of(res) is METHODS["scvx"] and method_of(res.trajectory) is None


@pytest.mark.parametrize("factor", [1.05, 2.0])
def test_certify_fails_on_a_corrupted_costate(hover, factor):
    """The costate scaled by 1.05 or 2 violates the adjoint equation, the stationarity of H
    and transversality by far more than their measured tolerances (the same reference)."""
    problem, res = hover
    rec = scp_costate(problem, res)
    tr = replace(rec.trajectory, costate=factor * rec.trajectory.costate)
    cert = certify(problem, replace(rec, trajectory=tr))
    assert cert.verdict is Verdict.FAIL
    failed = {c.name for c in cert.checks if c.verdict is Verdict.FAIL}
    assert {"costate_equation", "stationarity", "transversality"} <= failed


def test_compare_with_hermite_simpson_on_the_same_mesh(hover):
    """SCvx against HS at N = 50: both fourth order in the cost, so they agree to ~1e-8
    (issue 15 asks 1e-6), and within the measured errors of both."""
    problem, res = hover
    hs = solve_direct(problem, HermiteSimpson(50), guess=res.trajectory,
                      options=IpoptOptions(tol=1e-10))  # fmt: skip
    checks = {c.name: c for c in compare(problem, hs, res)}
    assert all(c.verdict is Verdict.PASS for c in checks.values()), checks
    assert checks["cost_gap"].value < 1e-6
    assert "scvx: Richardson against N/2 = 25" in checks["cost_gap"].tolerance_source


# -- the commands --------------------------------------------------------------------------
def _json(capsys):
    import json

    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_lander_solve_method_scvx(capsys):
    from lander.cli import main

    rc = main(["solve", "nonlinear-hover", "--method", "scvx", "--intervals", "20", "--json"])
    info = _json(capsys)
    assert rc == 0 and info["method"] == "scvx" and info["status"] == "SOLVED"
    # Source: seed report Sec. VII (t_f = 4 s); the converged cost 54.372 (HS at 100
    # intervals, 54.372154 in the crosscheck table), FOH at 20 intervals within 1e-4
    assert info["final_time"] == 4.0
    np.testing.assert_allclose(info["cost"], 54.372154, rtol=1e-4)
    assert info["iterations"] >= 2  # the straight line is not the solution


def test_lander_solve_scvx_refuses_a_mission_before_solving(capsys):
    from lander.cli import main

    assert main(["solve", "mission-flat", "--method", "scvx"]) == 2
    err = capsys.readouterr().err  # what scvx accepts, named before any solve
    assert "MultiPhaseProblem" in err and "scvx accepts OptimalControlProblem" in err


def test_crosscheck_method_scvx_certifies_and_reports_convergence(tmp_path, capsys):
    """``lander crosscheck nonlinear-hover --method scvx``: collocation started from the
    SCvx duals, SCvx certified and compared with it (PASS), the report has its convergence
    figure; the JSON keeps the method's name."""
    from lander.cli import main

    rc = main(["crosscheck", "nonlinear-hover", "--method", "scvx", "--intervals", "30",
               "--json", "--report", str(tmp_path)])  # fmt: skip
    out = capsys.readouterr().out
    import json

    (rep,) = json.loads(out)
    assert rc == 0 and rep["verdict"] == "pass", [c for c in rep["checks"] if not c["verdict"]]
    assert set(rep["methods"]) == {"collocation", "scvx"}
    names = {c["name"] for c in rep["checks"] if c["method"] == "scvx"}
    assert {"costate_equation", "transversality", "cost_gap", "costate_error"} <= names
    page = (tmp_path / "report.html").read_text()
    assert "nonlinear-hover: SCP convergence" in page


def test_convergence_figure_marks_every_iteration(hover):
    from lander.scp_plots import scp_convergence_figure

    _, res = hover
    fig = scp_convergence_figure({"scvx": res}, "hover")
    cost_axes = fig.axes[0]
    xs = np.concatenate([ln.get_xdata() for ln in cost_axes.lines[1:3]])
    assert sorted(xs) == list(range(res.iterations))  # accepted + rejected = all


@pytest.mark.slow
def test_lander_solve_ascent_method_scvx_by_time_dilation(capsys):
    """The minimum-time ascent through the CLI: the tf scan and search cannot end converged
    (fixed-tf problems infeasible below the optimum), so tf is released (time dilation)."""
    from lander.cli import main
    from tests.ascent_reference import ascent_reference

    rc = main(["solve", "ascent", "--method", "scvx", "--intervals", "50", "--json"])
    info = _json(capsys)
    assert rc == 0 and info["status"] == "SOLVED"
    # Source: the one-switch closed form (tests/ascent_reference.py); FOH across the switch
    # interval: within (h / t1)^2 relative (measured 2.8e-4 at N = 50)
    t1, _ = ascent_reference(seed.ascent_problem())
    assert abs(info["final_time"] - t1) < (1 / 50) ** 2 * t1
    np.testing.assert_allclose(info["cost"], info["final_time"], rtol=1e-12)
