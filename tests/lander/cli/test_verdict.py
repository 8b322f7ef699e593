"""Three-valued verdicts, the exit codes of ``lander crosscheck``, and failures that must show."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from crosscheck import pipeline
from crosscheck.certificate import CEILING, Check, Verdict, verdict_of
from guidance.direct import DirectResult
from lander.cli.crosscheck_command import exit_code
from lander.runner import crosscheck_problem
from ocp import SolverStats, Status
from tests.problems import MinimumTimeDoubleIntegrator


def test_check_verdicts():
    assert Check("c", "m", 1e-5, 1e-4).verdict is Verdict.PASS
    assert Check("c", "m", 2e-4, 1e-4).verdict is Verdict.FAIL
    assert Check("c", "m", math.nan, 1e-4).verdict is Verdict.FAIL
    # a tolerance above the ceiling never passes: inconclusive, unless the value exceeds it
    assert Check("c", "m", 1e-5, 2 * CEILING).verdict is Verdict.INCONCLUSIVE
    assert Check("c", "m", 1e-5, math.inf).verdict is Verdict.INCONCLUSIVE
    assert Check("c", "m", 1.0, 2 * CEILING).verdict is Verdict.FAIL
    d = Check("c", "m", 1e-5, 1e-4, "measured").as_dict()
    assert d["verdict"] == "pass" and d["tolerance_source"] == "measured"


def test_certificate_verdict_and_exit_codes():
    ok, bad = Check("a", "m", 0.0, 1e-6), Check("b", "m", 1.0, 1e-6)
    unsure = Check("c", "m", 0.0, 1.0)
    assert verdict_of([ok]) is Verdict.PASS
    assert verdict_of([ok, unsure]) is Verdict.INCONCLUSIVE
    assert verdict_of([ok, unsure, bad]) is Verdict.FAIL
    assert verdict_of([]) is Verdict.FAIL  # nothing checked is not a pass
    rep = {v: SimpleNamespace(verdict=v) for v in Verdict}
    assert exit_code([rep[Verdict.PASS]] * 2) == 0
    assert exit_code([rep[Verdict.PASS], rep[Verdict.INCONCLUSIVE]]) == 3
    assert exit_code([rep[Verdict.INCONCLUSIVE], rep[Verdict.FAIL]]) == 1


def _failed(problem, method, **_):
    """A direct solve that failed without an iterate: cost and trajectory are None."""
    return DirectResult(problem_name=problem.name, method=method.name, status=Status.INFEASIBLE,
                        trajectory=None, cost=None, stats=SolverStats(backend="ipopt"))  # fmt: skip


def test_a_failed_solve_goes_through_the_runner_without_crashing(monkeypatch):
    """Progress lines used ``{res.cost:.8g}``, a TypeError when the failed solve's cost is None."""
    import crosscheck.methods

    monkeypatch.setattr(crosscheck.methods, "solve_direct", _failed)  # the transcriptions' seam
    lines = []
    problem = MinimumTimeDoubleIntegrator().problem()
    runs, checks, _, _ = pipeline._solve_single(problem, "bang-bang", ("hermite-simpson",), 20,
                                              lines.append)  # fmt: skip
    assert "J = -" in lines[0]
    assert not runs["hermite-simpson"].success
    assert verdict_of(checks) is Verdict.FAIL


@pytest.mark.slow
def test_a_failed_glide_slope_free_leg_adds_a_failing_check(monkeypatch):
    """The convex crosscheck plans an LCVX solve without the glide slope; if it fails the
    problem must fail, not pass with one leg quietly missing."""
    import crosscheck.landing as landing

    # the crosscheck's one seam to LCVX (patching `guidance.convex.solve_lcvx` reached no
    # caller: the crosscheck imports the function from its module)
    real = landing._solve_lcvx

    def lcvx(problem):
        res = real(problem)
        if problem.glide_slope_deg is None:
            from dataclasses import replace

            return replace(res, status=Status.INFEASIBLE, trajectory=None, cost=None, fuel=None)
        return res

    monkeypatch.setattr(landing, "_solve_lcvx", lcvx)
    rep = crosscheck_problem("mars-min-fuel")
    failing = [c for c in rep.checks if c.verdict is Verdict.FAIL]
    assert any(c.method == "lcvx (no glide slope)" and c.name == "solved" for c in failing)
    assert rep.verdict is Verdict.FAIL
    assert np.isfinite([c.value for c in rep.checks]).all()


def test_the_report_and_the_table_show_the_three_states_distinctly():
    from lander.cli.crosscheck_command import COLUMNS, _row
    from lander.report import html_page

    rep = pipeline.ProblemReport("p", "lq")
    rep.methods["m"] = pipeline.MethodRun("m", "SOLVED", True, None, 1.0, 0.1)  # cost None: "-"
    rep.checks = [
        Check("a", "m", 0.0, 1e-6, "measured at N/2"),
        Check("b", "m", 0.0, 1.0, "too wide"),
        Check("c", "m", 1.0, 1e-6, "x"),
    ]
    row = _row(rep)
    assert row[-1] == "FAIL" and "1/3" in row[-2] and "inconcl" in row[-2]
    page = html_page([rep], [row], COLUMNS)
    for cls, shown in (("pass", "pass"), ("inconclusive", "INCONCLUSIVE"), ("fail", "FAIL")):
        assert f"<tr class='{cls}'>" in page and f"<td>{shown}</td>" in page
    assert "measured at N/2" in page and "too wide" in page
    rep.checks = rep.checks[:2]
    assert _row(rep)[-1] == "INCONCLUSIVE" and exit_code([rep]) == 3
