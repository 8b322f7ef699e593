"""Too little propellant is an INFEASIBLE result (not an exception); Clarabel's time limit."""

from __future__ import annotations

from dataclasses import replace

import pytest

from guidance.convex import ClarabelOptions, solve_lcvx
from ocp import ProblemDefinitionError, Status
from ocp.seed.mars import mars_min_fuel


def test_too_little_propellant_is_infeasible_with_the_reason():
    base = mars_min_fuel()
    # 5 kg of propellant: A&P's bracket t_min = m_dry |v0| / rho2 > t_max = m_fuel/(alpha rho1).
    pr = replace(base, vehicle=replace(base.vehicle, dry_mass=1900.0))
    t_min, t_max = pr.paper_bracket
    assert t_min > t_max
    res = solve_lcvx(pr)
    assert res.status is Status.INFEASIBLE and res.trajectory is None and res.solves == 0
    assert "not enough propellant" in res.detail and "tf:" not in res.detail


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), True, "1"])
def test_clarabel_time_limit_is_validated(bad):
    with pytest.raises(ProblemDefinitionError) as err:
        ClarabelOptions(time_limit=bad)
    assert err.value.field == "options.time_limit"


def test_clarabel_time_limit_reached_is_time_limit():
    # 1e-9 s: Clarabel's MaxTime fires at its first check (status user_limit, few iterations).
    res = solve_lcvx(mars_min_fuel(), tf=60.0, options=ClarabelOptions(time_limit=1e-9))
    assert res.status is Status.TIME_LIMIT
