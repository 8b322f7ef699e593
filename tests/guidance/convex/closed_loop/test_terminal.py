"""The E-guidance terminal law: its closed form, its projection and what it does in the loop."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from guidance.convex import solve_lcvx
from guidance.convex.closed_loop.landing import (
    ClosedLoopLanding,
    ClosedLoopOptions,
    ClosedLoopStatus,
)
from guidance.convex.closed_loop.plant import Dispersion
from guidance.convex.closed_loop.terminal import e_guidance, project_thrust, velocity_nulling
from ocp.errors import ProblemDefinitionError
from ocp.seed.mars import mars_min_fuel

G = np.array([-3.7114, 0.0, 0.0])  # Mars, e1 up (A&P 2007)
Q = np.array([0.0, 5.0, -3.0])
R0, V0, TF = np.array([400.0, -150.0, 220.0]), np.array([-30.0, 12.0, -8.0]), 25.0


def _min_energy_arc(r0, v0, q, g, tf):
    """Closed form, solved here as a linear system (not by the law's formula): the cubic
    r(t) with r(0) = r0, r'(0) = v0, r(tf) = q, r'(tf) = 0 is the minimum of
    int |r'' - g|^2 (Euler-Lagrange: r'''' = 0). Returns the thrust acceleration a(t)."""
    A = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [1, tf, tf**2, tf**3], [0, 1, 2 * tf, 3 * tf**2]])
    coef = np.linalg.solve(A, np.vstack([r0, v0, q, np.zeros(3)]))  # (4, 3): r = sum c_k t^k
    return lambda t: 2 * coef[2] + 6 * coef[3] * t - g


def _fly(law, end):
    """Integrate ``r'' = law(r, v, t_go) + g`` from (R0, V0) to ``end`` with the energy
    ``int |a|^2 dt`` as a last state."""

    def f(t, z):
        a = law(z[:3], z[3:6], TF - t)
        return np.concatenate([z[3:6], a + G, [a @ a]])

    return solve_ivp(f, (0.0, end), np.concatenate([R0, V0, [0.0]]), rtol=1e-10, atol=1e-10,
                     dense_output=True)  # fmt: skip


def test_the_law_is_the_minimum_energy_arc_and_lands_a_double_integrator_exactly():
    # Source: D'Souza 1997 / the module docstring's derivation; checked against the
    # Euler-Lagrange cubic solved independently.
    arc = _min_energy_arc(R0, V0, Q, G, TF)
    np.testing.assert_allclose(e_guidance(R0, V0, Q, G, TF), arc(0.0), rtol=1e-12)
    end = TF - 1e-4  # the gains are 1/t_go^2; the closed-loop error decays like t_go^2
    sol = _fly(lambda r, v, T: e_guidance(r, v, Q, G, T), end)
    assert np.linalg.norm(sol.y[:3, -1] - Q) < 1e-6 and np.linalg.norm(sol.y[3:6, -1]) < 1e-3
    # time-consistency: the feedback flies the open-loop arc all the way
    for t in np.linspace(0.0, 0.9 * TF, 7):
        z = sol.sol(t)
        np.testing.assert_allclose(e_guidance(z[:3], z[3:6], Q, G, TF - t), arc(t), atol=1e-6)


def test_a_corrupted_gain_is_not_the_minimum_energy_law():
    # Velocity gain 4 -> 3: still a converging feedback (it lands), but it is not the optimal
    # arc, so it spends more energy than the closed-form minimum that the law meets.
    arc, end = _min_energy_arc(R0, V0, Q, G, TF), TF - 1e-4
    t = np.linspace(0.0, end, 20001)
    a = np.array([arc(s) for s in t])
    minimum = np.trapezoid(np.sum(a * a, axis=1), t)
    good = _fly(lambda r, v, T: e_guidance(r, v, Q, G, T), end).y[6, -1]
    bad = _fly(lambda r, v, T: -6 * (r - Q) / T**2 - 3 * v / T - G, end).y[6, -1]
    assert good == pytest.approx(minimum, rel=1e-6)
    assert bad > 1.01 * minimum


def test_the_sampled_law_converges_to_the_exact_landing():
    # Held for a period h and ended by one velocity-nulling command: the landing error falls
    # at least linearly in h (measured order >= 1), and the velocity is nulled exactly.
    errors = []
    for h in (0.4, 0.2, 0.1):
        r, v, t = R0.copy(), V0.copy(), 0.0
        while TF - t > h * (1 + 1e-9):
            a = e_guidance(r, v, Q, G, TF - t)
            r, v, t = r + v * h + 0.5 * (a + G) * h**2, v + (a + G) * h, t + h
        T = TF - t
        a = velocity_nulling(v, G, T)
        r, v = r + v * T + 0.5 * (a + G) * T**2, v + (a + G) * T
        assert np.linalg.norm(v) < 1e-9
        errors.append(np.linalg.norm(r - Q))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 0.5 and np.all(orders > 0.9), (errors, orders)


RHO1, RHO2, M = 4971.8, 13258.2, 1600.0


@pytest.mark.parametrize(
    "u", [[5.0, 1.0, -2.0], [20.0, 3.0, 4.0], [1.0, 12.0, 0.0], [0.5, 0.1, 0.0], [-3.0, 2.0, 1.0]]
)
def test_projection_lands_in_the_annulus_and_the_cone(u):
    out = project_thrust(u, M, RHO1, RHO2, pointing_deg=45.0)
    n = np.linalg.norm(out)
    assert RHO1 / M * (1 - 1e-12) <= n <= RHO2 / M * (1 + 1e-12)
    assert out[0] >= n * np.cos(np.deg2rad(45.0)) - 1e-12


def test_projection_keeps_a_flyable_command_and_the_vertical_first():
    ok = np.array([5.0, 1.0, -2.0])  # |u| M = 8.8 kN, inside the annulus, 22 deg off vertical
    np.testing.assert_array_equal(project_thrust(ok, M, RHO1, RHO2, 45.0), ok)
    big = np.array([7.0, 0.0, 9.0])  # 18 kN: the vertical 7 m/s^2 (11.2 kN) is kept
    out = project_thrust(big, M, RHO1, RHO2)
    assert out[0] == 7.0 and out[2] > 0 and out[1] == 0
    assert np.linalg.norm(out) == pytest.approx(RHO2 / M)


# -- in the closed loop ----------------------------------------------------------------------
def test_zero_dispersion_reproduces_the_plan_with_the_terminal_law():
    # Source: issue 11 acceptance (fuel within 0.1 %, landing within 1 m).
    problem = mars_min_fuel(50)
    res = ClosedLoopLanding(problem, ClosedLoopOptions(period=4.0, terminal="e-guidance")).fly()
    plan = solve_lcvx(problem, hold="zoh")
    assert res.status is ClosedLoopStatus.LANDED, res.message
    assert abs(res.fuel - plan.fuel) / plan.fuel < 1e-3
    assert res.landing_error < 1.0 and res.touchdown_speed < 0.1


def test_the_terminal_law_corrects_what_the_open_loop_end_leaves():
    # A 3 mrad thrust misalignment: the open-loop last seconds drift off; the law, correcting
    # the deviation from the plan, lands ten times closer and slower.
    problem, d = mars_min_fuel(30), Dispersion(pointing_error=[0.0, 0.003, 0.0])
    flights = {
        law: ClosedLoopLanding(problem, ClosedLoopOptions(period=4.0, terminal=law)).fly(d)
        for law in ("open-loop", "e-guidance")
    }
    ol, eg = flights["open-loop"], flights["e-guidance"]
    assert ol.success and eg.success, (ol.message, eg.message)
    assert ol.landing_error > 0.2 and eg.landing_error < 0.1 * ol.landing_error
    assert ol.touchdown_speed > 0.05 and eg.touchdown_speed < 0.1 * ol.touchdown_speed
    assert abs(eg.fuel - ol.fuel) < 0.01 * ol.fuel


@pytest.mark.parametrize(
    "kw", [{"terminal": "apollo"}, {"terminal_period": 0.0}, {"terminal_period": -1.0}]
)
def test_bad_terminal_options_are_rejected_by_name(kw):
    with pytest.raises(ProblemDefinitionError, match=next(iter(kw))):
        ClosedLoopOptions(**kw)
