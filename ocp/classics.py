"""Two published problems with singular and state-constrained arcs, stated as a user would.

Pure data: each builder returns an `OptimalControlProblem` written through the public
vocabulary only (CasADi expressions, a control box, path constraints ``g <= 0``), with the
published reference values next to it.

* `goddard_problem`: the COPS Goddard rocket (maximise the final altitude h(tf) with drag,
  free final time). Its thrust is bang (full) - singular - bang (off).
* `bryson_denham_problem`: the state-constrained double integrator ``x <= l``. For
  ``l <= 1/6`` the constraint is active on a boundary arc ``[3 l, 1 - 3 l]``, for
  ``1/6 <= l <= 1/4`` it is touched at ``t = 1/2``, for ``l >= 1/4`` it is inactive.

References
----------
E. D. Dolan, J. J. More, T. S. Munson, "Benchmarking optimization software with COPS 3.0",
Argonne National Laboratory, ANL/MCS-TM-273, 2004, Sec. "Goddard rocket".
A. E. Bryson, Y.-C. Ho, *Applied Optimal Control*, Hemisphere 1975, Sec. 3.11 (example 3).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ocp.errors import ProblemDefinitionError
from ocp.problem import FixedTime, FreeTime, OptimalControlProblem, TargetState

__all__ = [
    "GODDARD_FINAL_ALTITUDE",
    "bryson_denham_cost",
    "bryson_denham_jump",
    "bryson_denham_problem",
    "goddard_problem",
]

# Source: Dolan, More, Munson, ANL/MCS-TM-273 (COPS 3.0), 2004, Goddard rocket results table:
# final altitude h(tf) = 1.01283 (normalised units; 6 significant digits published).
GODDARD_FINAL_ALTITUDE = 1.01283


def goddard_problem(
    *, tf_guess: float = 0.2, tf_bounds: tuple[float, float] = (0.05, 0.5)
) -> OptimalControlProblem:
    """The COPS Goddard rocket: maximise h(tf) (minimise -h(tf)), free final time.

    States ``(h, v, m)`` (altitude, velocity, mass; normalised by h0, sqrt(g0 h0), m0), thrust
    ``0 <= T <= T_max``::

        dh/dt = v,   dv/dt = (T - D(h, v)) / m - g0 (h0 / h)^2,   dm/dt = -T / c
        D = D_c v^2 exp(-h_c (h - h0) / h0),  D_c = v_c m0 / (2 g0),  c = sqrt(g0 h0) / 2
        h(0) = 1, v(0) = 0, m(0) = 1, m(tf) = m_c m0,  T_max = T_c g0 m0

    with ``h_c = 500, v_c = 620, m_c = 0.6, T_c = 3.5`` (COPS data). H is affine in the
    thrust: its optimum is bang - singular - bang.

    Source: Dolan, More, Munson, ANL/MCS-TM-273, 2004 (COPS 3.0), problem "Goddard rocket".

    Parameters
    ----------
    tf_guess : float
        Guess of the free final time (normalised time units).
    tf_bounds : tuple of float
        ``(lo, hi)`` bounds of the final time, ``0 < lo <= tf_guess <= hi``.

    Returns
    -------
    OptimalControlProblem
        Cost ``-h(tf)``, the target ``m(tf) = m_c m0``, the thrust box ``[0, T_max]`` and a
        `FreeTime` final time; every quantity normalised as above.
    """
    h0, v0, m0, g0 = 1.0, 0.0, 1.0, 1.0
    h_c, v_c, m_c, T_c = 500.0, 620.0, 0.6, 3.5
    D_c = 0.5 * v_c * m0 / g0
    c = 0.5 * np.sqrt(g0 * h0)
    T_max = T_c * g0 * m0
    x = ca.SX.sym("x", 3)
    u = ca.SX.sym("T")
    h, v, m = x[0], x[1], x[2]
    drag = D_c * v**2 * ca.exp(-h_c * (h - h0) / h0)
    f = ca.vertcat(v, (u - drag) / m - g0 * (h0 / h) ** 2, -u / c)
    return OptimalControlProblem(
        name="goddard",
        state=x,
        control=u,
        dynamics=f,
        terminal_cost=-h,
        initial_state=np.array([h0, v0, m0]),
        final_time=FreeTime(guess=tf_guess, bounds=(tf_bounds[0], tf_bounds[1])),
        terminal=TargetState(indices=(2,), values=(m_c * m0,)),
        control_lower=np.array([0.0]),
        control_upper=np.array([T_max]),
        state_names=("h", "v", "m"),
        state_units=("h0", "sqrt(g0 h0)", "m0"),
        control_names=("T",),
        control_units=("g0 m0",),
        description="COPS Goddard rocket: maximise h(tf) with drag, free tf (singular arc)",
    )


def bryson_denham_problem(limit: float = 1.0 / 9.0) -> OptimalControlProblem:
    """Bryson-Denham: ``min 1/2 int_0^1 u^2 dt``, ``x'' = u``, ``x <= l``.

    ``x(0) = x(1) = 0``, ``v(0) = 1``, ``v(1) = -1``, path constraint ``g = x - l <= 0``
    (a second-order state constraint: ``g'' = u``). Closed forms in `bryson_denham_cost`.

    Parameters
    ----------
    limit : float
        The bound ``l > 0``: a boundary arc for ``l <= 1/6``, a touch point for
        ``1/6 < l < 1/4``, inactive for ``l >= 1/4`` (default 1/9, Bryson & Ho's case).

    Returns
    -------
    OptimalControlProblem
        States ``(x, v)``, control ``u``, fixed ``tf = 1``, the target ``x(1) = 0``,
        ``v(1) = -1`` and the path constraint ``x - l <= 0`` (nondimensional).

    Raises
    ------
    ProblemDefinitionError
        A limit that is not finite and positive.
    """
    limit = float(limit)
    if not (np.isfinite(limit) and limit > 0):
        raise ProblemDefinitionError("limit", "a finite l > 0", limit)
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    return OptimalControlProblem(
        name="bryson-denham",
        state=x,
        control=u,
        dynamics=ca.vertcat(x[1], u),
        running_cost=0.5 * u**2,
        initial_state=np.array([0.0, 1.0]),
        final_time=FixedTime(1.0),
        terminal=TargetState(indices=(0, 1), values=(0.0, -1.0)),
        path_constraints=x[0] - limit,
        path_constraint_names=("x <= l",),
        state_names=("x", "v"),
        control_names=("u",),
        description=f"Bryson-Denham state-constrained double integrator, l = {limit:g}",
    )


def bryson_denham_cost(limit: float) -> float:
    """Optimal cost of `bryson_denham_problem`.

    ``J = 4 / (9 l)`` for ``l <= 1/6`` (boundary arc on ``[3 l, 1 - 3 l]``); for
    ``1/6 <= l <= 1/4`` (touch point at 1/2) ``x = t + a t^2 + b t^3`` on ``[0, 1/2]`` with
    ``a = 12 l - 4``, ``b = 4 - 16 l`` (from ``x(1/2) = l``, ``v(1/2) = 0``) and
    ``J = int_0^{1/2} (2 a + 6 b t)^2 dt``; ``J = 2`` for ``l >= 1/4`` (unconstrained).

    Source: Bryson & Ho, *Applied Optimal Control*, 1975, Sec. 3.11, eqs. for the three cases
    (the touch-point case re-derived above; l = 0.2 gives J = 2.24).

    Parameters
    ----------
    limit : float
        The bound ``l > 0`` of the path constraint ``x <= l``.

    Returns
    -------
    float
        The optimal cost ``J = 1/2 int_0^1 u^2 dt``.
    """
    if limit <= 1.0 / 6.0:
        return 4.0 / (9.0 * limit)
    if limit < 0.25:
        a, b = 12.0 * limit - 4.0, 4.0 - 16.0 * limit
        u0, u1 = 2.0 * a, 2.0 * a + 3.0 * b  # u at t = 0 and t = 1/2, u linear
        return (u1**3 - u0**3) / (3.0 * 6.0 * b)
    return 2.0


def bryson_denham_jump(limit: float) -> float:
    """Jump of the costate p_x at each junction (direct adjoining, ``p+ = p- - eta dg/dx``).

    On the unconstrained arcs ``u = -p_v`` and ``p_v' = -p_x``, so ``p_x = u'``. Boundary arc
    (``l <= 1/6``): ``u' = 2 / (9 l^2)`` before it and ``0`` on it, so ``eta = 2 / (9 l^2)`` at
    the entry and again at the exit. Touch point: ``u' = 6 b`` before, ``-6 b`` after,
    ``eta = 12 b = 48 - 192 l``. Source: derived from the closed forms of `bryson_denham_cost`.

    Parameters
    ----------
    limit : float
        The bound ``l > 0`` of the path constraint ``x <= l``.

    Returns
    -------
    float
        ``eta >= 0``, the same at the entry and the exit of a boundary arc (``l <= 1/6``), at
        the touch point for ``1/6 < l < 1/4``, and 0 for ``l >= 1/4`` (the constraint is
        inactive).
    """
    if limit <= 1.0 / 6.0:
        return 2.0 / (9.0 * limit**2)
    if limit < 0.25:
        return 48.0 - 192.0 * limit
    return 0.0
