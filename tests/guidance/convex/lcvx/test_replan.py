"""Re-planning from the current mass with the built-once SOCP (``solve(initial_mass=...)``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from guidance.convex import ConvexLandingGuidance
from ocp.errors import ProblemDefinitionError
from ocp.seed.mars import mars_min_fuel

TF = 79.5  # s, inside the ZOH landing window at N = 50


@pytest.fixture(scope="module")
def guidance():
    return ConvexLandingGuidance(mars_min_fuel(50), hold="zoh")


def test_replan_from_a_lighter_mass_equals_a_fresh_build(guidance):
    plan = guidance.solve(TF)
    k = 10
    x, t = plan.trajectory.x[:, k], plan.trajectory.t[k]
    again = guidance.solve(
        TF - t, initial_position=x[:3], initial_velocity=x[3:6], initial_mass=x[6]
    )
    # The same landing stated from scratch: a vehicle whose wet mass is the current mass.
    p = guidance.problem
    fresh_problem = replace(
        p,
        vehicle=replace(p.vehicle, wet_mass=x[6]),
        initial_position=x[:3],
        initial_velocity=x[3:6],
    )
    fresh = ConvexLandingGuidance(fresh_problem, hold="zoh").solve(TF - t)
    assert again.success and fresh.success
    np.testing.assert_allclose(again.fuel, fresh.fuel, rtol=1e-8)
    np.testing.assert_allclose(again.trajectory.x, fresh.trajectory.x, rtol=1e-6, atol=1e-4)
    # fuel is counted from the re-plan's own initial mass.
    np.testing.assert_allclose(again.trajectory.x[6, 0], x[6], rtol=1e-12)
    # Bellman: the remaining burn on the finer mesh is no worse than the old plan's remainder
    # (by more than the plan's discretization: 0.1 kg).
    remainder = x[6] - plan.trajectory.x[6, -1]
    assert again.fuel <= remainder + 0.1


def test_a_wet_mass_replan_is_the_default(guidance):
    a = guidance.solve(TF)
    b = guidance.solve(TF, initial_mass=guidance.problem.vehicle.wet_mass)
    np.testing.assert_allclose(a.fuel, b.fuel, rtol=1e-10)


@pytest.mark.parametrize("m0", [1400.0, 2000.0, float("nan")])
def test_initial_mass_outside_dry_to_wet_is_rejected(guidance, m0):
    with pytest.raises(ProblemDefinitionError, match="initial"):
        guidance.solve(TF, initial_mass=m0)
