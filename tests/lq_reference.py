"""An independent LQ reference: the Riccati sweep by scipy's solve_ivp, for any LQ problem.

For ``J = x(T)^T Qf x(T) + int (x^T Q x + 2 q(t)^T x + l0(t) + u^T R u) dt`` on
``dx/dt = A(t) x + B(t) u + c(t)`` (the data are read off the problem's own CasADi expressions
by AD: Hessians and gradients at x = 0, u = 0), the value function is
``V(t, x) = x^T S x + 2 v^T x + w`` with (K = R^-1 B^T)

    -dS/dt = Q + A^T S + S A - S B K S,             S(T) = Qf
    -dv/dt = (A - B K S)^T v + S c + q,             v(T) = dphi/dx(0) / 2 (= 0 here)
    -dw/dt = l0 + 2 v^T c - v^T B K v,              w(T) = phi(0)

so ``J* = x0^T S(0) x0 + 2 v(0)^T x0 + w(0)``; the optimal control is
``u = -K (S x + v)`` and the costate ``p = 2 (S x + v)``.
Source: B. D. O. Anderson, J. B. Moore, *Optimal Control: Linear Quadratic Methods*, 1990,
Ch. 2 and Sec. 4.2 (tracking); the affine terms follow from the HJB equation.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp


def lq_data(problem):
    t, x, u, p = problem.time, problem.state, problem.control, problem.parameters
    pv = problem.parameter_values
    f, L, phi = problem.dynamics, problem.running_cost, problem.terminal_cost
    z = [ca.DM.zeros(x.shape), ca.DM.zeros(u.shape)]

    xu, zero = ca.vertcat(x, u), ca.vertcat(*z)
    data = ca.Function(
        "lq_data",
        [t, x, u, p],
        [
            ca.jacobian(f, x),
            ca.jacobian(f, u),
            ca.substitute(f, xu, zero),
            ca.hessian(L, x)[0] / 2,
            ca.hessian(L, u)[0] / 2,
            ca.substitute(ca.gradient(L, x), xu, zero) / 2,
            ca.substitute(L, xu, zero),
        ],
    )
    Qf = ca.Function("Qf", [t, x, p], [ca.hessian(phi, x)[0] / 2])
    tf = problem.final_time.tf

    def at(s):
        A, B, c, Q, R, q, l0 = (np.array(v) for v in data(s, *z, pv))
        return A, B, c.ravel(), Q, R, q.ravel(), l0.item()

    return at, np.array(Qf(tf, z[0], pv)), tf


def riccati_reference(problem, rtol=1e-11, atol=1e-12):
    """``(cost, sol)`` with ``sol`` the dense solve_ivp solution of (S, v, w) backward in time."""
    at, Qf, tf = lq_data(problem)
    n = problem.n_x

    def rhs(s, y):
        S = y[: n * n].reshape(n, n)
        v = y[n * n : n * n + n]
        A, B, c, Q, R, q, l0 = at(s)
        K = np.linalg.solve(R, B.T)
        dS = -(Q + A.T @ S + S @ A - S @ B @ K @ S)
        dv = -((A - B @ K @ S).T @ v + S @ c + q)
        dw = -(l0 + 2 * v @ c - v @ B @ K @ v)
        return np.concatenate([dS.ravel(), dv, [dw]])

    yT = np.concatenate([Qf.ravel(), np.zeros(n), [0.0]])
    sol = solve_ivp(rhs, (tf, 0.0), yT, method="DOP853", rtol=rtol, atol=atol, dense_output=True)
    y0 = sol.y[:, -1]
    x0 = problem.initial_state
    S0, v0, w0 = y0[: n * n].reshape(n, n), y0[n * n : n * n + n], y0[-1]
    return float(x0 @ S0 @ x0 + 2 * v0 @ x0 + w0), sol


def riccati_rollout(problem, t_eval):
    """The optimal closed-loop trajectory ``(x, u)`` on ``t_eval`` (forward solve_ivp)."""
    at, _, tf = lq_data(problem)
    _, sol = riccati_reference(problem)
    n = problem.n_x

    def control(s, x):
        y = sol.sol(s)
        S, v = y[: n * n].reshape(n, n), y[n * n : n * n + n]
        _, B, _, _, R, _, _ = at(s)
        return -np.linalg.solve(R, B.T @ (S @ x + v))

    def rhs(s, x):
        A, B, c, *_ = at(s)
        return A @ x + B @ control(s, x) + c

    fw = solve_ivp(rhs, (0.0, tf), problem.initial_state, t_eval=t_eval, rtol=1e-10, atol=1e-12)
    u = np.column_stack([control(s, fw.y[:, k]) for k, s in enumerate(t_eval)])
    return fw.y, u
