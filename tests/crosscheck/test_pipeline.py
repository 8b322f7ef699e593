"""`crosscheck.crosscheck_ocp`: a user's own problem solved both ways, certified and compared.

The problem is not in the catalogue (tests/problems.py's scalar LQ with its closed form), so
this is the library entry point a user calls, with no application code involved.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from crosscheck import Verdict, crosscheck_ocp
from crosscheck.pipeline import MethodRun
from ocp.errors import ProblemDefinitionError
from tests.problems import ScalarLQ


@pytest.fixture(scope="module")
def lq():
    return ScalarLQ()


@pytest.fixture(scope="module")
def report(lq):
    return crosscheck_ocp(lq.problem(), "lq", methods=("hermite-simpson",), intervals=40)


def test_a_user_problem_is_solved_both_ways_and_passes(lq, report):
    assert set(report.methods) == {"riccati", "hermite-simpson"}
    assert report.verdict is Verdict.PASS, [c.as_dict() for c in report.checks if not c.passed]
    names = {c.name for c in report.checks}
    # the direct run is certified and compared with the indirect one
    assert {"costate_equation", "transversality", "cost_gap", "costate_error"} <= names
    # Source: closed form J* = S(0) x0^2 (tests/problems.py, Anderson & Moore Sec. 2.3)
    for run in report.methods.values():
        np.testing.assert_allclose(run.cost, lq.cost(), rtol=1e-4, atol=0.0)


def test_a_failed_direct_run_fails_the_report(report):
    broken = MethodRun("hermite-simpson", "MAX_ITERATIONS", False, None, None, 0.0)
    methods = dict(report.methods, **{"hermite-simpson": broken})
    assert replace(report, methods=methods).verdict is Verdict.FAIL


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [({"kind": "quadratic"}, "kind"), ({"kind": "lq", "methods": ("simpson",)}, "methods")],
)
def test_bad_arguments_are_refused_before_any_solve(lq, kwargs, argument):
    with pytest.raises(ProblemDefinitionError, match=argument):
        crosscheck_ocp(lq.problem(), **kwargs)
