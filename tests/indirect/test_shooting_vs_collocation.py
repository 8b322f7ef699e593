"""Issue 3, "Must show": user-defined problems (their own CasADi dynamics and costs, not the
lander) solved by both indirect shooting and indirect collocation, against closed forms.

Shooting lives on another branch of issue 3; until both are merged this module skips.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from indirect import Collocation, shooting, solve_collocation
from ocp import FixedTime, FreeTime, OptimalControlProblem, Status, TargetState, Trajectory

# Both methods solve to ~1e-6 relative (solve_bvp tol; shooting's Newton on the residual);
# a decade above that, and far below the O(1) error of any wrong condition.
TOL = 1e-5


def test_scalar_lq_closed_form_by_both_methods():
    """dx/dt = u, J = 2 x(T)^2 + integral x^2 + u^2 dt, T = 2, x0 = 1.5.

    Closed form: S(t) = coth(T - t + c), coth(c) = 2; J* = S(0) x0^2 and lam(0) = 2 S(0) x0
    (derivation in tests/indirect/test_collocation.py::scalar_lq_closed_form).
    Source: A. E. Bryson, Y.-C. Ho, Applied Optimal Control, 1975, sec. 5.2.
    """
    T, x0, sf = 2.0, 1.5, 2.0
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    prob = OptimalControlProblem(
        name="scalar-lq", state=x, control=u, dynamics=u, running_cost=x**2 + u**2,
        terminal_cost=sf * x**2, initial_state=[x0], final_time=FixedTime(T),
    )  # fmt: skip
    S0 = 1.0 / np.tanh(T + np.arctanh(1.0 / sf))
    col = solve_collocation(prob, Collocation(nodes=21))
    sho = shooting.solve_shooting(prob, initial_costate=[1.0])
    for res in (col, sho):
        assert res.success, res.message
        np.testing.assert_allclose(res.cost, S0 * x0**2, rtol=TOL)
        np.testing.assert_allclose(res.trajectory.costate[0, 0], 2 * S0 * x0, rtol=TOL)


def test_free_final_time_closed_form_by_both_methods():
    """x'' = u, rest to rest over D = 6, J = integral (1 + u^2) dt, free tf.

    Closed form: T = sqrt(6 D) = 6, J = 4T/3 = 8, nu = (-24 D/T^3, 12 D/T^2) = (-2/3, 2)
    (derivation in tests/indirect/test_collocation.py::test_free_final_time_matches_closed_form).
    Source: A. E. Bryson, Y.-C. Ho, Applied Optimal Control, 1975, ch. 2-3.
    """
    D = 6.0
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
    prob = OptimalControlProblem(
        name="double-integrator-free-time", state=x, control=u,
        dynamics=ca.vertcat(x[1], u), running_cost=1 + u**2, initial_state=[0.0, 0.0],
        final_time=FreeTime(guess=4.0, bounds=(1.0, 20.0)),
        terminal=TargetState(indices=(0, 1), values=(D, 0.0)),
    )  # fmt: skip
    T, J = np.sqrt(6 * D), 4 * np.sqrt(6 * D) / 3
    nu = [-24 * D / T**3, 12 * D / T**2]
    t = np.linspace(0.0, 4.0, 21)
    guess = Trajectory(
        t=t, x=np.vstack([D * t / 4, np.full(t.size, D / 4)]), u=np.zeros((1, t.size)),
        costate=-np.ones((2, t.size)),
    )  # fmt: skip
    col = solve_collocation(prob, guess=guess)
    sho = shooting.solve_shooting(prob, initial_costate=[-1.0, -1.0], nu=[-1.0, 1.0], tf=4.0)
    assert col.status is Status.SOLVED, col.message
    assert sho.success, sho.message
    for res in (col, sho):
        np.testing.assert_allclose(res.final_time, T, rtol=TOL)
        np.testing.assert_allclose(res.cost, J, rtol=TOL)
        np.testing.assert_allclose(res.nu, nu, rtol=TOL)
