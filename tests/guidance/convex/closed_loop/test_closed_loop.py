"""Closed-loop convex guidance against the open-loop plan, the P3 fallback and the abort."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from guidance.convex import solve_lcvx
from guidance.convex.closed_loop.landing import (
    ClosedLoopLanding,
    ClosedLoopOptions,
    ClosedLoopStatus,
    simulate_closed_loop,
)
from guidance.convex.closed_loop.plant import Dispersion, TruthPlant, rotation
from ocp.errors import ProblemDefinitionError
from ocp.models.point_mass import PointMassLander
from ocp.seed.mars import mars_min_fuel


@pytest.fixture(scope="module")
def zero_dispersion():
    loop = ClosedLoopLanding(mars_min_fuel(50), ClosedLoopOptions(period=4.0))
    return loop, loop.fly()


def test_zero_dispersion_reproduces_the_open_loop_plan(zero_dispersion):
    loop, res = zero_dispersion
    open_loop = solve_lcvx(mars_min_fuel(50), hold="zoh")
    assert res.status is ClosedLoopStatus.LANDED and res.success, res.message
    # Source: issue 11 acceptance (fuel within 0.1 %, landing within 1 m). Re-plans on the
    # shrinking horizon keep N intervals, i.e. a finer mesh, so they can only save fuel
    # (Bellman): the difference is one-sided.
    rel = (res.fuel - open_loop.fuel) / open_loop.fuel
    assert -1e-3 < rel <= 1e-6, rel
    assert res.landing_error < 1.0 and res.touchdown_speed < 0.1
    np.testing.assert_allclose(res.final_time, open_loop.final_time, atol=0.02)
    assert all(p.stage == "P4" for p in res.plans) and res.fallbacks == 0
    # Every re-plan after the first keeps the previous horizon (no tf search).
    assert all(p.solves == 1 for p in res.plans[1:])
    assert res.max_violation < 1e-6, res.violations


def test_a_touchdown_faster_than_the_limit_is_a_hard_landing_not_a_success(zero_dispersion):
    # The same flight judged against a limit below its own touchdown speed: the status is
    # decided by the speed as well as by reaching the ground (a campaign counted 25 m/s
    # arrivals as LANDED before the limit existed).
    loop, res = zero_dispersion
    limit = 0.5 * res.touchdown_speed
    strict = ClosedLoopLanding(
        loop.problem, ClosedLoopOptions(period=4.0, max_touchdown_speed=limit)
    )
    hard = strict.fly()
    assert hard.status is ClosedLoopStatus.HARD_LANDING and not hard.success
    assert "max_touchdown_speed" in hard.detail
    np.testing.assert_allclose(hard.touchdown_speed, res.touchdown_speed, rtol=1e-6)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), True])
def test_max_touchdown_speed_is_validated(bad):
    with pytest.raises(ProblemDefinitionError, match="max_touchdown_speed"):
        ClosedLoopOptions(max_touchdown_speed=bad)


def test_flight_follows_the_first_plan_without_dispersion(zero_dispersion):
    # The plant holds the SOCP's acceleration, so before the first re-plan the truth state is
    # the plan's own (to the integration tolerance).
    loop, res = zero_dispersion
    plan = res.first_plan.trajectory
    k = np.searchsorted(res.trajectory.t, plan.t[1])
    np.testing.assert_allclose(res.trajectory.x[:, k], plan.x[:, 1], rtol=0, atol=1e-5)


def test_unreachable_target_falls_back_to_p3():
    # 3 km further downrange: out of reach for the propellant (the same case as
    # lcvx/test_lcvx.test_unreachable_target_gives_min_error_then_lands_that_far).
    far = Dispersion(position_offset=[0.0, 0.0, 3000.0])
    p = mars_min_fuel(30)
    res = simulate_closed_loop(p, far, options=ClosedLoopOptions(period=8.0))
    assert res.status is ClosedLoopStatus.LANDED_FALLBACK, res.message
    assert res.plans[0].stage == "P4-within" and res.fallbacks == len(res.plans)
    # It lands where the open-loop P3 says it can: the minimum landing error from there.
    start = replace(p, initial_position=p.initial_position + far.position_offset)
    p3 = solve_lcvx(replace(start, objective="min-error"), hold="zoh")
    assert p3.landing_error > 100.0
    np.testing.assert_allclose(res.landing_error, p3.landing_error, rtol=0.02)
    assert res.touchdown_speed < 0.1


def test_no_solution_aborts_with_the_last_state():
    # 225 m/s down at 1500 m: stopping needs ~17 m/s^2 of braking, the engine gives < 7.
    dive = Dispersion(velocity_offset=[-150.0, 0.0, 0.0])
    p = mars_min_fuel(20)
    res = simulate_closed_loop(p, dive)
    assert res.status is ClosedLoopStatus.ABORTED and not res.success
    assert res.plans[-1].stage == "failed"
    expected = np.concatenate([p.initial_position, p.initial_velocity + [-150.0, 0, 0], [1905.0]])
    np.testing.assert_allclose(res.abort_state, expected)
    np.testing.assert_allclose(res.trajectory.x[:, -1], expected)
    assert res.fuel == 0.0 and res.final_time == 0.0
    assert "P3" in res.message or "infeasible" in res.message


def test_plant_is_the_point_mass_eom_with_the_errors():
    p = mars_min_fuel(10)
    d = Dispersion(
        thrust_scale=0.1,
        isp_scale=0.25,
        pointing_error=[0.0, 0.02, 0.0],
        disturbance_bias=[0.01, -0.02, 0.03],
    )
    plant = TruthPlant(p.vehicle, d)
    y = np.array([1000.0, 5.0, 300.0, -50.0, 1.0, 20.0, 1800.0, 1790.0])
    u = np.array([5.0, 0.5, -1.0])  # commanded acceleration: |m^ u| inside the throttle range
    cmd = y[7] * u
    T = 1.1 * rotation(d.pointing_error) @ cmd
    np.testing.assert_allclose(plant.thrust(0.0, y, u), T, rtol=1e-12)
    true_vehicle = replace(p.vehicle, alpha=p.vehicle.alpha / 1.25)
    f = np.array(PointMassLander(true_vehicle).equations_of_motion(y[:7], T)).ravel()
    f[3:6] += d.disturbance_bias
    dy = plant.derivative(0.0, y, u)
    np.testing.assert_allclose(dy[:7], f, rtol=1e-12)
    np.testing.assert_allclose(dy[7], -p.vehicle.alpha * np.linalg.norm(cmd), rtol=1e-12)
    # Saturation: a command above rho2 is clipped to rho2 (before the engine's errors).
    big = 100.0 * u
    np.testing.assert_allclose(
        np.linalg.norm(plant.thrust(0.0, y, big)), 1.1 * p.vehicle.thrust_max, rtol=1e-12
    )
    R = rotation([0.1, -0.2, 0.3])
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)


@pytest.mark.parametrize(
    "kw",
    [
        {"thrust_scale": -1.5},
        {"nav_position_sigma": -1.0},
        {"position_offset": [1.0, 2.0]},
        {"isp_scale": float("nan")},
    ],
)
def test_bad_dispersion_is_rejected(kw):
    with pytest.raises(ProblemDefinitionError, match=next(iter(kw))):
        Dispersion(**kw)


@pytest.mark.parametrize(
    "kw", [{"period": 0.0}, {"tf_policy": "guess"}, {"hold": "cubic"}, {"min_horizon": -1}]
)
def test_bad_options_are_rejected(kw):
    with pytest.raises(ProblemDefinitionError, match=next(iter(kw))):
        ClosedLoopOptions(**kw)


@pytest.mark.parametrize("height", [0.2, 2.0])
def test_a_plan_ending_above_the_ground_falls_and_is_judged_at_contact(zero_dispersion, height):
    """With ``descent = "engine-cut"`` guidance that ends above the ground is not a landing:
    the engine is cut and the vehicle falls. From rest at h the contact speed is sqrt(2 g h):
    1.22 m/s from 0.2 m (a soft landing), 3.85 m/s from 2 m (hard). The campaigns used to
    count flights ending 1.2 m up (the median) as landed."""
    loop, _ = zero_dispersion
    pr = loop.problem
    cut = ClosedLoopLanding(pr, ClosedLoopOptions(period=4.0, descent="engine-cut"))
    m = pr.vehicle.dry_mass + 50.0
    res = cut.descend(np.array([pr.target[0] + height, 0, 0, 0, 0, 0, m]))
    g = float(np.linalg.norm(pr.vehicle.gravity))
    # Source: closed form of a vacuum fall (the planet's rotation moves it by ~1e-4)
    assert f"{height:.3g} m above the ground" in res.detail
    np.testing.assert_allclose(res.touchdown_speed, np.sqrt(2 * g * height), rtol=1e-3)
    np.testing.assert_allclose(res.final_time, np.sqrt(2 * height / g), rtol=1e-3)
    assert res.fuel == 0.0  # the engine is off: no propellant burnt
    expected = ClosedLoopStatus.LANDED if height < 0.5 else ClosedLoopStatus.HARD_LANDING
    assert res.status is expected
