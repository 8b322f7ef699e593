"""IPOPT return codes map to `Status` in one place: one test per code."""

from __future__ import annotations

import pytest

from guidance.direct import IpoptOptions, status_from_ipopt
from guidance.direct.options import _IPOPT_STATUS
from ocp import SolverError, Status

# Source: IPOPT's ApplicationReturnStatus / SolverReturn as reported by CasADi's
# stats()["return_status"] (IPOPT documentation, "Output"); the meaning of each code decides
# the Status: written out here independently of the implementation's table.
EXPECTED = {
    "Solve_Succeeded": Status.SOLVED,
    "Solved_To_Acceptable_Level": Status.SOLVED_INACCURATE,
    "Infeasible_Problem_Detected": Status.INFEASIBLE,
    "Search_Direction_Becomes_Too_Small": Status.NOT_CONVERGED,
    "Diverging_Iterates": Status.UNBOUNDED,
    "User_Requested_Stop": Status.USER_LIMIT,
    "Feasible_Point_Found": Status.NOT_CONVERGED,
    "Maximum_Iterations_Exceeded": Status.MAX_ITERATIONS,
    "Restoration_Failed": Status.NUMERICAL_ERROR,
    "Error_In_Step_Computation": Status.NUMERICAL_ERROR,
    "Maximum_CpuTime_Exceeded": Status.TIME_LIMIT,
    "Maximum_WallTime_Exceeded": Status.TIME_LIMIT,
    "Not_Enough_Degrees_Of_Freedom": Status.NUMERICAL_ERROR,
    "Invalid_Problem_Definition": Status.NUMERICAL_ERROR,
    "Invalid_Number_Detected": Status.NUMERICAL_ERROR,
    "Unrecoverable_Exception": Status.NUMERICAL_ERROR,
    "NonIpopt_Exception_Thrown": Status.NUMERICAL_ERROR,
    "Insufficient_Memory": Status.NUMERICAL_ERROR,
    "Internal_Error": Status.NUMERICAL_ERROR,
}


@pytest.mark.parametrize("code", sorted(EXPECTED))
def test_each_ipopt_code_maps_to_its_status(code):
    assert status_from_ipopt(code) is EXPECTED[code]


def test_the_table_covers_exactly_the_tested_codes():
    assert set(_IPOPT_STATUS) == set(EXPECTED)


@pytest.mark.parametrize("code", ["Invalid_Option", "Something_New", ""])
def test_unknown_codes_raise_solver_error(code):
    with pytest.raises(SolverError) as err:
        status_from_ipopt(code)
    assert err.value.raw_status == code


def test_only_successes_are_successful():
    assert {c for c, s in EXPECTED.items() if s.success} == {
        "Solve_Succeeded",
        "Solved_To_Acceptable_Level",
    }


def test_casadi_options_carry_the_settings():
    opts = IpoptOptions(
        tol=1e-9, max_iter=7, mu_strategy="adaptive", extra={"linear_solver": "mumps"}
    )
    d = opts.casadi()
    assert d["ipopt"]["tol"] == 1e-9 and d["ipopt"]["max_iter"] == 7
    assert d["ipopt"]["mu_strategy"] == "adaptive" and d["ipopt"]["linear_solver"] == "mumps"
    assert d["ipopt"]["hessian_approximation"] == "exact"
    assert "warm_start_init_point" not in d["ipopt"]
    assert opts.casadi(warm=True)["ipopt"]["warm_start_init_point"] == "yes"


def test_ipopt_wall_time_limit_comes_back_as_time_limit():
    from guidance.direct import solve_direct
    from tests.problems import ScalarLQ

    # 1e-9 s: IPOPT's max_wall_time fires at its first iteration check.
    opts = IpoptOptions(time_limit=1e-9)
    assert opts.casadi()["ipopt"]["max_wall_time"] == 1e-9
    res = solve_direct(ScalarLQ().problem(), options=opts)
    assert res.status is Status.TIME_LIMIT and res.stats.raw_status == "Maximum_WallTime_Exceeded"
    assert len(res.attempts) <= 1  # no fallback after the deadline
