"""The plant holds the quantity the SOCP holds (the acceleration T/m), so a ZOH plan is
re-simulated to integration accuracy; a thrust-hold plant misses by tens of metres."""

from __future__ import annotations

import numpy as np
import pytest

from guidance.convex import ConvexLandingGuidance, resimulate
from ocp.errors import ProblemDefinitionError
from ocp.seed.mars import mars_min_fuel

TF = 79.5  # s: inside the landing window of ZOH and FOH at N = 50 (~75-81 s)


@pytest.fixture(scope="module", params=["zoh", "foh"])
def plan(request):
    p = mars_min_fuel(50)
    res = ConvexLandingGuidance(p, hold=request.param).solve(TF)
    assert res.success
    return p, res, request.param


def test_acceleration_hold_removes_the_zoh_mismatch(plan):
    p, res, hold = plan
    acc = resimulate(p, res.trajectory, hold=hold)
    thr = resimulate(p, res.trajectory, hold=hold, holds="thrust")
    assert acc.holds == "acceleration" and thr.holds == "thrust"
    # Position and velocity obey dv/dt = g + u with u the SOCP's held acceleration: exact up to
    # the DOP853 tolerance (rtol 1e-10 on ~2 km) and Clarabel's 1e-9 on the scaled state.
    assert acc.position_miss < 1e-4 and acc.velocity_miss < 1e-5, acc
    if hold == "zoh":
        # Source: issue 11 (thrust-hold mismatch of 27-55 m at N = 50); ZOH's sigma_k = ||u_k||
        # makes the mass flow the SOCP's own, so the mass agrees too.
        assert thr.position_miss > 10.0, thr
        assert abs(acc.mass_error) < 1e-4
    else:
        # FOH: mass flow ||u(t)|| <= linear sigma(t) between nodes; it only saves propellant.
        assert thr.position_miss > 1e3 * acc.position_miss
        assert 0 <= acc.mass_error < 0.1
    # The applied thrust at the nodes is m_k u_k of the plan: the same up to the mass error
    # (ZOH: none; FOH: < 0.1 kg of > 1500 kg).
    rtol = 1e-7 if hold == "zoh" else 1e-4
    np.testing.assert_allclose(
        acc.trajectory.u[:, :-1], res.trajectory.u[:, :-1], rtol=rtol, atol=1e-6
    )


def test_foh_mass_mismatch_shrinks_with_the_mesh():
    # ||u(t)|| against the linear sigma(t) is a second-order difference: ~1/4 per doubling.
    errs = []
    for N in (25, 50, 100):
        p = mars_min_fuel(N)
        res = ConvexLandingGuidance(p, hold="foh").solve(TF)
        errs.append(resimulate(p, res.trajectory, hold="foh").mass_error)
    assert errs[1] < 0.4 * errs[0] and errs[2] < 0.4 * errs[1], errs


def test_bad_held_quantity_is_rejected(plan):
    p, res, hold = plan
    with pytest.raises(ProblemDefinitionError, match="holds"):
        resimulate(p, res.trajectory, holds="jerk")
