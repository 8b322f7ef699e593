"""One test per CVXPY/Clarabel status code mapped to `Status`."""

from __future__ import annotations

import pytest

from guidance.convex._clarabel import SOLVER_ERROR, status_from_cvxpy
from ocp.errors import SolverError
from ocp.status import Status


@pytest.mark.parametrize(
    ("raw", "expected"),
    [
        ("optimal", Status.SOLVED),  # Clarabel Solved
        ("optimal_inaccurate", Status.SOLVED_INACCURATE),  # AlmostSolved
        ("infeasible", Status.INFEASIBLE),  # PrimalInfeasible
        ("infeasible_inaccurate", Status.INFEASIBLE),  # AlmostPrimalInfeasible
        ("unbounded", Status.UNBOUNDED),  # DualInfeasible
        ("unbounded_inaccurate", Status.UNBOUNDED),  # AlmostDualInfeasible
        (SOLVER_ERROR, Status.NUMERICAL_ERROR),  # NumericalError, InsufficientProgress
    ],
)
def test_each_code(raw, expected):
    assert status_from_cvxpy(raw) is expected


def test_user_limit_is_iterations_or_time():
    assert status_from_cvxpy("user_limit", 200, 200) is Status.MAX_ITERATIONS  # MaxIterations
    assert status_from_cvxpy("user_limit", 12, 200) is Status.TIME_LIMIT  # MaxTime


def test_unknown_code_is_a_solver_error():
    with pytest.raises(SolverError) as err:
        status_from_cvxpy("mystery")
    assert err.value.raw_status == "mystery"


def test_a_real_iteration_limit_comes_back_as_data():
    from guidance.convex import ClarabelOptions, ConvexLandingGuidance
    from ocp.seed.mars import mars_min_fuel

    g = ConvexLandingGuidance(mars_min_fuel(10), options=ClarabelOptions(max_iter=2))
    res = g.solve(78.0)
    assert res.status is Status.MAX_ITERATIONS
    assert res.trajectory is None and not res.success
