"""The terminal descent to contact (`guidance.convex.closed_loop.touchdown`): closed forms and
failures."""

from __future__ import annotations

import numpy as np
import pytest

from guidance.convex.closed_loop.landing import (
    ClosedLoopLanding,
    ClosedLoopOptions,
    ClosedLoopStatus,
)
from guidance.convex.closed_loop.touchdown import descent_acceleration
from ocp.errors import ProblemDefinitionError
from ocp.models.point_mass import IX3
from ocp.seed.mars import mars_min_fuel

# Source: convex-landing-data.md (A&P 2007): Isp 225 s, g_e = 9.80665 m/s^2, engines canted
# 27 deg, so alpha = 1 / (Isp g_e cos 27 deg); Mars gravity 3.7114 m/s^2; m_dry 1505 kg.
ALPHA = 1.0 / (225.0 * 9.80665 * np.cos(np.deg2rad(27.0)))
G = 3.7114
M_DRY = 1505.0
RHO1 = 6 * 0.3 * 3100 * np.cos(np.deg2rad(27.0))
RHO2 = 6 * 0.8 * 3100 * np.cos(np.deg2rad(27.0))


@pytest.fixture(scope="module")
def loops():
    p = mars_min_fuel(20)
    return (
        ClosedLoopLanding(p, ClosedLoopOptions(period=4.0)),
        ClosedLoopLanding(p, ClosedLoopOptions(period=4.0, descent="engine-cut")),
    )


def _state(h, v, m):
    return np.array([h, 0.0, 0.0, *v, m])


@pytest.mark.parametrize("h, rate", [(20.0, 1.0), (5.0, 0.5)])
def test_a_descent_on_the_reference_rate_is_the_constant_velocity_closed_form(loops, h, rate):
    # On v = -v_d e1 the law commands a = -g: thrust m g, constant velocity. Closed form
    # (module docstring of guidance.convex.closed_loop.touchdown): t = h / v_d and, with dm/dt =
    # -alpha m g, Delta m = m0 (1 - exp(-alpha g h / v_d)).
    loop = ClosedLoopLanding(loops[0].problem, ClosedLoopOptions(descent_rate=rate))
    m0 = 1600.0
    res = loop.descend(_state(h, [-rate, 0.0, 0.0], m0))
    assert res.status is ClosedLoopStatus.LANDED and res.success, res.message
    np.testing.assert_allclose(res.final_time, h / rate, rtol=1e-7)
    np.testing.assert_allclose(res.fuel, m0 * (1 - np.exp(-ALPHA * G * h / rate)), rtol=1e-7)
    np.testing.assert_allclose(res.touchdown_speed, rate, rtol=1e-7)
    assert res.landing_error < 1e-6 and res.abort_state is None
    # The hover-like thrust is m g, inside the annulus (4972 N <= m g <= 13258 N).
    np.testing.assert_allclose(np.linalg.norm(res.trajectory.u, axis=0), res.trajectory.x[6] * G)


def test_off_the_reference_the_held_law_contracts_the_velocity_error_exactly(loops):
    # Unsaturated, each held period moves the velocity error by -k dt of itself exactly:
    # e_{n+1} = (1 - k dt) e_n, and the height is the constant-acceleration arc of each
    # period. The recurrence below is that arithmetic, written from the law's equation.
    loop = loops[0]
    opt = loop.options
    k_v, k_h, dt, v_d = opt.descent_gain, opt.descent_horizontal_gain, opt.terminal_period, 1.0
    h, v1, v2, t = 20.0, -3.0, 0.5, 0.0
    while True:
        a = k_v * (-v_d - v1)
        if h + v1 * dt + 0.5 * a * dt**2 <= 0.0:
            s = 2.0 * h / (-v1 + np.sqrt(v1**2 - 2.0 * a * h))  # the root in (0, dt]
            v1, v2, t = v1 + a * s, v2 * (1 - k_h * s), t + s
            break
        h, v1, v2, t = h + v1 * dt + 0.5 * a * dt**2, v1 + a * dt, v2 * (1 - k_h * dt), t + dt
    res = loop.descend(_state(20.0, [-3.0, 0.5, 0.0], 1600.0))
    assert res.status is ClosedLoopStatus.LANDED, res.message
    np.testing.assert_allclose(res.final_time, t, rtol=1e-7)
    np.testing.assert_allclose(res.trajectory.x[3:5, -1], [v1, v2], rtol=1e-6, atol=1e-9)
    assert abs(v1 + v_d) < 0.01  # converged to the rate before contact


def test_the_law_is_thrust_limited_and_lands_the_campaigns_hard_case_softly(loops):
    # The campaigns' typical end: guidance done 1.2 m up, climbing at 0.5 m/s, 15 kg left.
    # The law asks for m (g - 3 m/s^2) < rho1: the engine is cut and the vehicle falls until
    # the law wants rho1, then it holds the rate to contact. With the engine held at rho1
    # instead (descent_coast False) the same descent burns about three times as much. The
    # engine cut falls from there at sqrt(v^2 + 2 g h) (vacuum closed form): 3.02 m/s, hard.
    y = _state(1.2, [0.5, 0.0, 0.0], M_DRY + 15.0)
    soft, hard = (loop.descend(y) for loop in loops)
    slow = ClosedLoopLanding(loops[0].problem, ClosedLoopOptions(descent_coast=False))
    burning = slow.descend(y)
    for res in (soft, burning):
        assert res.status is ClosedLoopStatus.LANDED, res.message
        assert 0.7 < res.touchdown_speed <= 1.0 + 1e-6
        tn = np.linalg.norm(res.trajectory.u, axis=0)
        on = tn[tn > 0]
        assert on.min() >= RHO1 * (1 - 1e-9) and on.max() <= RHO2 * (1 + 1e-9)
        assert res.max_violation < 1e-9, res.violations
    assert np.linalg.norm(soft.trajectory.u[:, 0]) == 0.0  # coasting first
    np.testing.assert_allclose(np.linalg.norm(burning.trajectory.u[:, 0]), RHO1, rtol=1e-9)
    assert soft.fuel < 0.5 * burning.fuel, (soft.fuel, burning.fuel)
    assert hard.status is ClosedLoopStatus.HARD_LANDING and not hard.success
    np.testing.assert_allclose(hard.touchdown_speed, np.sqrt(0.25 + 2 * G * 1.2), rtol=1e-6)
    assert hard.fuel == 0.0  # the engine is off


def test_a_gate_reached_without_propellant_is_out_of_propellant_with_the_last_state(loops):
    # 0.5 kg left at 20 m on the rate: the hover-like burn empties the tank after
    # t = ln(m0 / m_dry) / (alpha g) (the closed form above, solved for m(t) = m_dry); then
    # the engine stops and the vehicle falls the rest, reaching sqrt(v^2 + 2 g h) (vacuum).
    m0 = M_DRY + 0.5
    res = loops[0].descend(_state(20.0, [-1.0, 0.0, 0.0], m0))
    assert res.status is ClosedLoopStatus.OUT_OF_PROPELLANT and not res.success
    t_out = np.log(m0 / M_DRY) / (ALPHA * G)
    h_out = 20.0 - t_out
    last = np.array([h_out, 0, 0, -1.0, 0, 0, M_DRY])
    np.testing.assert_allclose(res.abort_state, last, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(res.touchdown_speed, np.sqrt(1.0 + 2 * G * h_out), rtol=1e-6)
    np.testing.assert_allclose(res.fuel, 0.5, rtol=1e-6)
    t_fall = (-1.0 + np.sqrt(1.0 + 2 * G * h_out)) / G
    np.testing.assert_allclose(res.final_time, t_out + t_fall, rtol=1e-6)
    assert "terminal descent" in res.message and "propellant ran out" in res.message


def test_a_burn_out_a_few_decimetres_up_falls_to_a_soft_landing(loops):
    # 0.05 kg left at 0.3 m descending at 1 m/s: the tank empties after ~0.02 s and the fall
    # from ~0.28 m reaches ~1.7 m/s, under the 2 m/s limit: a landing, said to be a burn-out.
    res = loops[0].descend(_state(0.3, [-1.0, 0.0, 0.0], M_DRY + 0.05))
    assert res.status is ClosedLoopStatus.LANDED, res.message
    h_out = res.abort_state[0]
    assert 0.25 < h_out < 0.3 and res.abort_state[6] == pytest.approx(M_DRY, abs=1e-6)
    np.testing.assert_allclose(res.touchdown_speed, np.sqrt(1.0 + 2 * G * h_out), rtol=1e-6)
    assert "propellant ran out" in res.detail


def test_the_command_is_gravity_plus_the_velocity_error_feedback():
    a = descent_acceleration([-3.0, 0.4, -0.2], [-G, 0, 0], rate=1.0, gain=2.0, horizontal_gain=0.5)
    np.testing.assert_allclose(a, [G + 2.0 * 2.0, -0.2, 0.1])


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"descent": "parachute"}, "descent"),
        ({"descent_rate": 0.0}, "descent_rate"),
        ({"descent_gain": -1.0}, "descent_gain"),
        ({"descent_gain": 25.0}, "descent_gain"),  # k dt = 2.5: the held law diverges
        ({"descent_horizontal_gain": 20.0, "terminal_period": 0.1}, "descent_horizontal_gain"),
        ({"descent_gate_altitude": -5.0}, "descent_gate_altitude"),
        ({"descent_gate_altitude": True}, "descent_gate_altitude"),
        ({"descent_coast": "yes"}, "descent_coast"),
        ({"replan_scan": (1.0, -1.0)}, "replan_scan"),
        ({"replan_scan": [1.0]}, "replan_scan"),
    ],
)
def test_bad_descent_options_are_refused_by_name(kw, name):
    with pytest.raises(ProblemDefinitionError, match=name):
        ClosedLoopOptions(**kw)


def test_a_bad_gate_state_is_refused_before_flying(loops):
    with pytest.raises(ProblemDefinitionError, match="state"):
        loops[0].descend(_state(10.0, [-1.0, 0, 0], M_DRY - 1.0))
    with pytest.raises(ProblemDefinitionError, match="state"):
        loops[0].descend(np.zeros(6))


def test_on_the_ground_already_there_is_nothing_to_fly(loops):
    res = loops[0].descend(_state(0.0, [0.0, 0.0, 0.0], 1600.0))
    assert res.status is ClosedLoopStatus.LANDED and res.fuel == 0.0 and res.final_time == 0.0
    assert res.trajectory.x[IX3.m, -1] == 1600.0
