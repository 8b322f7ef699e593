"""Integrals along a solution, as accurate as the solution itself (not the plotted samples').

A study reports integrals such as a control energy ``int u^T R u dt``. The trapezoid rule on a
solution's samples is second order in their spacing whatever the solution's own accuracy (on
the seed report's M1 Phase B extremal it printed 215.692 for 215.66895). Here the integrand is
evaluated between the samples on the solution's own interpolant and integrated by 5-point
Gauss-Legendre on every interval (exact for polynomials of degree 9):

* an **extremal** (shooting, collocation): ``z = [x; lam]`` is interpolated by the cubic Hermite
  polynomial through the node values and the canonical derivatives
  ``dz/dt = (f, -dH/dx)`` at the nodes, with the node's own control (for collocation this *is*
  solve_bvp's C1 cubic, and for the samples of an adaptive integration it is accurate to
  O(h^4)); the control between nodes is the minimiser ``u*(t, x, lam)`` on the interpolated
  ``(x, lam)``;
* a **held-control** flight (the seed report's RK4 with the control computed at the start of
  each step and held): ``u = u_k`` over step k exactly, and x is the cubic Hermite through
  ``x_k, x_{k+1}`` with the slopes ``f(t, x, u_k)`` at both ends (the flow under the held
  control, O(h^4) like the RK4 that produced the nodes).

A repeated instant (a switch or a phase boundary stored twice) is an interval of zero length:
it contributes nothing and the pieces on each side are integrated separately.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from indirect.pmp import PMPSystem, pmp_system
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import evaluate_on_grid
from ocp.problem import OptimalControlProblem
from ocp.trajectory import Trajectory

__all__ = ["quadratic_form", "extremal_integral", "held_integral", "held_cost"]

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(5)


def quadratic_form(problem: OptimalControlProblem, W, of: str = "control") -> ca.Function:
    """``(t, x, u, p) -> v^T W v`` with ``v`` the control (``of="control"``) or the state."""
    v = problem.control if of == "control" else problem.state
    expr = ca.mtimes([ca.transpose(v), ca.DM(np.asarray(W, float)), v])
    args = [problem.time, problem.state, problem.control, problem.parameters]
    return ca.Function(f"{of}_quadratic_form", args, [expr])


def _intervals(t: np.ndarray):
    """(k, left, half-width, Gauss times (K, 5)) of the intervals of positive length."""
    k = np.nonzero(np.diff(t) > 0)[0]
    half = 0.5 * (t[k + 1] - t[k])
    tq = (t[k] + half)[:, None] + half[:, None] * _NODES[None, :]
    return k, half, tq


def _hermite(s, h, y0, y1, d0, d1):
    """Cubic Hermite at fractions s (K, 5) of intervals of width h (K,): shape (n, K * 5)."""
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    out = (
        y0[:, :, None] * h00[None]
        + (d0 * h)[:, :, None] * h10[None]
        + y1[:, :, None] * h01[None]
        + (d1 * h)[:, :, None] * h11[None]
    )
    return out.reshape(y0.shape[0], -1)


def _gauss_sum(half: np.ndarray, values: np.ndarray) -> float:
    return float(np.sum(half[:, None] * _WEIGHTS[None, :] * values.reshape(half.size, -1)))


def extremal_integral(
    problem: OptimalControlProblem,
    trajectory: Trajectory,
    integrand: ca.Function,
    *,
    pmp: PMPSystem | None = None,
) -> float:
    """``int_t0^tf integrand(t, x, u*(t, x, lam), p) dt`` along an extremal.

    Parameters
    ----------
    problem : OptimalControlProblem
    trajectory : Trajectory
        Samples of the extremal with its costate (n_x, N).
    integrand : casadi.Function
        ``(t, x, u, p) -> scalar``.
    pmp : PMPSystem, optional
        The system the extremal was solved with (singular channels, a supplied minimiser);
        default `indirect.pmp_system`.
    """
    pmp = pmp or pmp_system(problem)
    pv = problem.parameter_values
    t, n_x = trajectory.t, problem.n_x
    x, u, lam = trajectory.x, trajectory.u, trajectory.costate
    if lam is None:
        raise ProblemDefinitionError("trajectory.costate", "an extremal's costate (n_x, N)", None)
    z = np.vstack([x, lam])
    # slopes from the stored controls: at a switch stored twice they are the values before
    # and after it, where u*(x, lam) itself sits on S = 0 and could take either side
    dz = np.vstack(
        [
            evaluate_on_grid(problem.functions.f, t, x, u, pv)[0],
            -evaluate_on_grid(pmp.Hx, t, x, u, lam, pv)[0],
        ]
    )
    k, half, tq = _intervals(t)
    s = (tq - t[k][:, None]) / (2 * half[:, None])
    zq = _hermite(s, 2 * half[None, :], z[:, k], z[:, k + 1], dz[:, k], dz[:, k + 1])
    tq = tq.ravel()
    uq = evaluate_on_grid(pmp.control, tq, zq[:n_x], zq[n_x:], pv)[0]
    values = evaluate_on_grid(integrand, tq, zq[:n_x], uq, pv)[0].ravel()
    return _gauss_sum(half, values)


def held_integral(
    problem: OptimalControlProblem, trajectory: Trajectory, integrand: ca.Function
) -> float:
    """``int integrand(t, x, u, p) dt`` along a flight whose control ``u[:, k]`` is held on
    ``[t_k, t_{k+1})`` (`indirect.simulate_closed_loop` with ``hold=True``)."""
    pv = problem.parameter_values
    t, x, u = trajectory.t, trajectory.x, trajectory.u
    k, half, tq = _intervals(t)
    f = problem.functions.f
    d0 = evaluate_on_grid(f, t[k], x[:, k], u[:, k], pv)[0]
    d1 = evaluate_on_grid(f, t[k + 1], x[:, k + 1], u[:, k], pv)[0]
    s = (tq - t[k][:, None]) / (2 * half[:, None])
    xq = _hermite(s, 2 * half[None, :], x[:, k], x[:, k + 1], d0, d1)
    uq = np.repeat(u[:, k], _NODES.size, axis=1)
    values = evaluate_on_grid(integrand, tq.ravel(), xq, uq, pv)[0].ravel()
    return _gauss_sum(half, values)


def held_cost(problem: OptimalControlProblem, trajectory: Trajectory) -> float:
    """``J = phi(tf, x(tf)) + integral L dt`` of a held-control flight (`held_integral`)."""
    args = [problem.time, problem.state, problem.control, problem.parameters]
    L = ca.Function("running_cost", args, [problem.running_cost])
    x_f = trajectory.x[:, -1]
    phi = float(problem.functions.phi(trajectory.tf, x_f, problem.parameter_values))
    return held_integral(problem, trajectory, L) + phi
