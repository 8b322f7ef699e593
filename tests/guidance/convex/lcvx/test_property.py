"""Property: for random initial states, every returned trajectory satisfies every constraint."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from guidance.convex import ConvexLandingGuidance
from ocp.seed.mars import mars_min_fuel
from ocp.status import Status

from ..conftest import assert_feasible  # noqa: TID252

# Built once: each example is a DPP re-solve with a new initial state.
PROBLEM = replace(mars_min_fuel(20), pointing_deg=120.0, max_speed=200.0)
GUIDANCE = ConvexLandingGuidance(PROBLEM)
OUTCOMES: list[Status] = []


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    altitude=st.floats(1000.0, 2500.0),
    cross=st.floats(-400.0, 400.0),
    down=st.floats(1000.0, 2500.0),
    v=st.tuples(st.floats(-90.0, -40.0), st.floats(-20.0, 20.0), st.floats(40.0, 110.0)),
)
def test_every_returned_trajectory_is_feasible(altitude, cross, down, v):
    r0 = np.array([altitude, cross, down])
    res = GUIDANCE.solve(initial_position=r0, initial_velocity=v)
    OUTCOMES.append(res.status)
    if res.trajectory is None:
        assert not res.success  # a failure is a status, never a hidden bad trajectory
        return
    assert res.success
    problem = replace(PROBLEM, initial_position=r0, initial_velocity=v)
    assert_feasible(problem, res.trajectory)
    np.testing.assert_allclose(res.trajectory.x[0:3, 0], r0, atol=1e-6)
    np.testing.assert_allclose(res.trajectory.x[3:6, 0], v, atol=1e-6)
    assert res.lossless_gap <= 1e-6


def test_the_property_saw_feasible_states():
    # Guards against a vacuous property (every example infeasible): the nominal state lands.
    assert GUIDANCE.solve().status is Status.SOLVED


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    altitude=st.floats(1200.0, 2200.0),
    down=st.floats(1200.0, 2400.0),
    vdown=st.floats(60.0, 110.0),
)
# tf* - tf = +0.005 s here: tf + 0.01 is nearer the minimiser than tf and burns 2e-5 kg less,
# which a "no neighbour burns less" assertion wrongly failed (on 38ac2f4 as after it)
@example(altitude=1694.875, down=2155.0, vdown=86.0)
def test_the_tf_search_locates_the_optimum_to_a_hundredth(altitude, down, vdown):
    r0, v0 = [altitude, 0.0, down], [-75.0, 0.0, vdown]
    res = GUIDANCE.solve(initial_position=r0, initial_velocity=v0)
    if not res.success:
        return
    assert res.tf_search.step <= 0.01
    # The minimiser lies within 0.01 s: the fuel's envelope derivative changes sign across
    # tf -+ 0.01 (a neighbour outside the landing window is infeasible, which bounds it too).
    left, right = (GUIDANCE.solve(t, initial_position=r0, initial_velocity=v0)
                   for t in (res.final_time - 0.01, res.final_time + 0.01))  # fmt: skip
    assert not left.success or left.dfuel_dtf < 0
    assert not right.success or right.dfuel_dtf > 0
