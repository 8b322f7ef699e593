"""Throttle margin and propellant reserve of the closed-loop guidance (`planning_problem`)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from guidance.convex import ConvexLandingGuidance
from guidance.convex.closed_loop.landing import (
    ClosedLoopLanding,
    ClosedLoopOptions,
    ClosedLoopStatus,
    planning_problem,
)
from ocp.errors import ProblemDefinitionError
from ocp.seed.mars import mars_min_fuel

MARGIN, RESERVE = 0.05, 10.0


def roomy(intervals: int = 20):
    """A&P's Mars example with 450 kg of propellant in the same 1905 kg (dry 1455 kg): the
    published 400 kg leave no room for a margin (its min-fuel plan burns 399.7 kg)."""
    p = mars_min_fuel(intervals)
    return replace(p, vehicle=replace(p.vehicle, dry_mass=1455.0))


@pytest.fixture(scope="module")
def with_margins():
    opts = ClosedLoopOptions(period=4.0, thrust_margin=MARGIN, propellant_reserve=RESERVE)
    loop = ClosedLoopLanding(roomy(), opts)
    return loop, loop.fly()


def test_zero_margins_plan_the_problem_itself():
    p = roomy()
    assert planning_problem(p) is p
    loop = ClosedLoopLanding(p, ClosedLoopOptions(period=4.0))
    assert loop.planning is p and len(loop._families) == 1
    # The open-loop plan is the plan of the problem's own guidance (the loop's search bracket
    # starts at max(0.5, min_horizon / 2) = 2 s). Not bit for bit: the two tf searches end
    # 4e-10 s apart (the search's own tolerance is far coarser); 1e-8 is the SOCP's accuracy.
    g = ConvexLandingGuidance(replace(p, tf_bracket=(2.0, p.bracket[1])), hold="zoh")
    ref = g.solve()
    np.testing.assert_allclose(loop.open_loop.final_time, ref.final_time, rtol=1e-9)
    rho2 = p.vehicle.thrust_max
    np.testing.assert_allclose(loop.open_loop.trajectory.u, ref.trajectory.u, atol=1e-8 * rho2)
    np.testing.assert_allclose(loop.open_loop.fuel, ref.fuel, rtol=1e-9)


def test_margins_change_only_the_planned_bounds():
    p = roomy()
    q = planning_problem(p, thrust_margin=MARGIN, propellant_reserve=RESERVE)
    np.testing.assert_allclose(q.vehicle.thrust_max, 0.95 * p.vehicle.thrust_max, rtol=1e-15)
    assert q.vehicle.dry_mass == p.vehicle.dry_mass + RESERVE
    assert q.vehicle.thrust_min == p.vehicle.thrust_min and q.vehicle.wet_mass == 1905.0
    assert q.vehicle.alpha == p.vehicle.alpha and q.glide_slope_deg == p.glide_slope_deg


def test_a_margin_lowers_the_planned_peak_thrust_to_the_margin(with_margins):
    loop, _ = with_margins
    rho2 = loop.problem.vehicle.thrust_max
    thrust = np.linalg.norm(loop.open_loop.trajectory.u, axis=0)
    # Source: A&P 2007 Sec. III, the optimal thrust is max-min-max, so the planned peak sits
    # on the (reduced) upper bound; 1e-6 is the SOCP's tolerance on a scaled bound.
    np.testing.assert_allclose(thrust.max(), (1 - MARGIN) * rho2, rtol=1e-6)
    # and the plan keeps the reserve: it lands with at least m_dry + 10 kg.
    m_end = loop.open_loop.trajectory.x[6, -1]
    assert m_end >= loop.problem.vehicle.dry_mass + RESERVE - 1e-6
    # The margin costs propellant: a slower, less efficient burn than at full thrust.
    full = ConvexLandingGuidance(roomy(), hold="zoh").solve()
    assert loop.open_loop.fuel > full.fuel + 5.0


def test_with_margins_the_undispersed_loop_lands_on_the_target(with_margins):
    loop, res = with_margins
    assert res.status is ClosedLoopStatus.LANDED, res.message
    # Source: issue 11 brief (with a margin the zero-dispersion loop still lands to ~1e-8 m).
    assert res.landing_error < 1e-6 and res.touchdown_speed < 1e-6
    assert res.margin_releases == 0 and all(p.authority == "margin" for p in res.plans)
    # Re-plans on the shrinking horizon keep N = 20 intervals, a finer mesh each time, so
    # (Bellman) they can only save fuel against the first plan: -0.21 % here, more than the
    # 0.1 % at N = 50 of test_closed_loop because this mesh is coarser.
    rel = (res.fuel - loop.open_loop.fuel) / loop.open_loop.fuel
    assert -5e-3 < rel <= 1e-6, rel
    # The truth thrust never exceeds the planned bound: the 5 % stays unused.
    peak = np.linalg.norm(res.trajectory.u, axis=0).max()
    assert peak <= (1 - MARGIN) * loop.problem.vehicle.thrust_max * (1 + 1e-6)


def test_margins_that_cannot_be_kept_are_released():
    # The published vehicle: 400 kg, of which the min-fuel plan needs 399.7 kg at N = 30, so
    # a 5 kg reserve has no plan; the loop flies the vehicle's full authority and still lands.
    p = mars_min_fuel(30)
    opts = ClosedLoopOptions(period=8.0, propellant_reserve=5.0)
    loop = ClosedLoopLanding(p, opts)
    assert not loop.open_loop.success
    res = loop.fly()
    assert res.status is ClosedLoopStatus.LANDED, res.message
    assert res.margin_releases == len(res.plans) > 0
    assert res.landing_error < 1e-6
    # Released, the plans are the margin-free loop's own, up to the tf search: its first
    # guess differs (the failed margin plan's tf) and it stops within its tolerance of the
    # optimum, so the fuel agrees to 7e-7 (measured), not to the SOCP's 1e-9.
    plain = ClosedLoopLanding(p, ClosedLoopOptions(period=8.0)).fly()
    assert plain.status is ClosedLoopStatus.LANDED and plain.margin_releases == 0
    np.testing.assert_allclose(res.fuel, plain.fuel, rtol=1e-5)


@pytest.mark.parametrize(
    "kw",
    [
        {"thrust_margin": -0.1},
        {"thrust_margin": 1.0},
        {"thrust_margin": True},
        {"propellant_reserve": -1.0},
        {"propellant_reserve": float("nan")},
        {"propellant_reserve": "5"},
    ],
)
def test_bad_margins_are_rejected(kw):
    with pytest.raises(ProblemDefinitionError, match=next(iter(kw))):
        ClosedLoopOptions(**kw)


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"thrust_margin": 0.7}, r"thrust_margin.*1 - rho1 / rho2 = 0\.625"),
        ({"propellant_reserve": 400.0}, r"propellant_reserve.*400 kg"),
    ],
)
def test_margins_the_vehicle_cannot_give_are_rejected_before_a_solve(kw, match):
    with pytest.raises(ProblemDefinitionError, match=match):
        planning_problem(mars_min_fuel(10), **kw)
