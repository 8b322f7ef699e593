"""Integrals along a solution: fourth order on an extremal, exact for a held control."""

from __future__ import annotations

import casadi as ca
import numpy as np

from lander.studies._quadrature import extremal_integral, held_integral, quadratic_form
from ocp import FixedTime, OptimalControlProblem, Trajectory
from tests.problems import ScalarLQ


def running_cost(problem):
    args = [problem.time, problem.state, problem.control, problem.parameters]
    return ca.Function("L", args, [problem.running_cost])


def test_extremal_integral_is_fourth_order_and_beats_the_trapezoid():
    # Source: ScalarLQ closed form, J* = S(0) x0^2 = integral L dt + s_f x(T)^2.
    lq = ScalarLQ()
    prob = lq.problem()
    errors, trapezoid = [], []
    for n in (11, 21, 41):
        t = np.linspace(0.0, lq.T, n)
        x, p = lq.state(t), lq.costate(t)
        u = -lq.b * p / (2 * lq.r)
        tr = Trajectory(t=t, x=x, u=u, costate=p)
        running = lq.cost() - lq.s_f * x[-1] ** 2
        errors.append(abs(extremal_integral(prob, tr, running_cost(prob)) - running))
        trapezoid.append(abs(np.trapezoid(lq.q * x**2 + lq.r * u**2, t) - running))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 3.8), orders  # cubic Hermite + Gauss: O(h^4)
    assert errors[-1] < 1e-3 * trapezoid[-1]


def test_extremal_integral_across_a_switch_stored_twice():
    # d2y/dt2 = u, u = -1 on [0, 1), +1 on [1, 2] (min-time rest to rest from y = 1,
    # p = (1, 1 - t)): integral of u over [0, 2] is 0 and of (u + 1) is 2 exactly.
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
    prob = OptimalControlProblem(
        name="bang-bang",
        state=x,
        control=u,
        dynamics=ca.vertcat(x[1], u),
        running_cost=1.0,
        initial_state=[1.0, 0.0],
        final_time=FixedTime(2.0),
        control_lower=[-1.0],
        control_upper=[1.0],
    )
    a, b = np.linspace(0, 1, 7), np.linspace(1, 2, 7)
    t = np.concatenate([a, b])  # t = 1 twice: the values before and after the switch
    y = np.concatenate([1 - a**2 / 2, (2 - b) ** 2 / 2])
    v = np.concatenate([-a, b - 2])
    uu = np.concatenate([-np.ones(7), np.ones(7)])
    tr = Trajectory(t=t, x=np.vstack([y, v]), u=uu, costate=np.vstack([np.ones(14), 1 - t]))
    args = [prob.time, prob.state, prob.control, prob.parameters]
    shifted = ca.Function("shifted", args, [prob.control + 1.0])
    np.testing.assert_allclose(extremal_integral(prob, tr, shifted), 2.0, rtol=1e-13)
    # and the integral of y (degree 2 on each arc) is exact: (1 - 1/6) + 1/6
    pos = ca.Function("y", args, [prob.state[0]])
    np.testing.assert_allclose(extremal_integral(prob, tr, pos), 1.0, rtol=1e-13)


def test_held_integral_is_the_flown_control_and_state():
    # dx/dt = a x + u with u_k held on each step: over a step x(s) = x_k e^{a s} + (u_k/a)
    # (e^{a s} - 1), so integral u^2 = sum h u_k^2 exactly, and integral x^2 has the closed
    # form below (Source: integrating (c1 e^{a s} - c0)^2, c1 = x_k + u_k/a, c0 = u_k/a).
    a = -1.3
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    prob = OptimalControlProblem(
        name="held",
        state=x,
        control=u,
        dynamics=a * x + u,
        running_cost=x**2,
        initial_state=[1.0],
        final_time=FixedTime(2.0),
    )
    t = np.linspace(0.0, 2.0, 41)
    h = np.diff(t)
    uk = np.cos(3 * t)
    xs = np.zeros_like(t)
    xs[0] = 1.0
    exact_x2 = 0.0
    for k in range(t.size - 1):
        c0 = uk[k] / a
        c1 = xs[k] + c0
        e = np.exp(a * h[k])
        xs[k + 1] = c1 * e - c0
        exact_x2 += c1**2 * (e**2 - 1) / (2 * a) - 2 * c0 * c1 * (e - 1) / a + c0**2 * h[k]
    tr = Trajectory(t=t, x=xs, u=uk)
    energy = held_integral(prob, tr, quadratic_form(prob, [[1.0]]))
    np.testing.assert_allclose(energy, np.sum(h * uk[:-1] ** 2), rtol=1e-13)
    state = held_integral(prob, tr, quadratic_form(prob, [[1.0]], of="state"))
    # the Hermite of the exact flow is O(h^4): h = 0.05
    np.testing.assert_allclose(state, exact_x2, rtol=1e-6)
    assert abs(np.trapezoid(uk**2, t) - np.sum(h * uk[:-1] ** 2)) > 1e-3  # what it replaces
