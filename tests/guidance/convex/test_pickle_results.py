"""The convex solvers' results pickle (issue 22): they hold data only (no CVXPY problem), so
every field, the SOCP duals and the SCP history included, comes back exactly."""

from __future__ import annotations

import numpy as np

from guidance.convex import SCvxOptions, solve_lcvx, solve_scvx
from ocp.seed.mars import mars_min_fuel
from tests.pickling import assert_same, round_trip
from tests.problems import ScalarLQ


def test_an_lcvx_result_round_trips_exactly():
    result = solve_lcvx(mars_min_fuel(20))
    assert result.success, result.message
    back = round_trip(result)
    assert_same(result, back)
    assert set(back.duals) == set(result.duals)
    assert all(np.array_equal(back.duals[k], v) for k, v in result.duals.items())
    assert back.tf_search is not None and back.tf_search == result.tf_search


def test_an_scp_result_round_trips_exactly():
    result = solve_scvx(ScalarLQ().problem(), options=SCvxOptions(intervals=20))
    assert result.success, result.message
    back = round_trip(result)
    assert_same(result, back)
    assert back.history == result.history and back.options == result.options
    assert np.array_equal(back.trajectory.costate, result.trajectory.costate)
