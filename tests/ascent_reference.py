"""Semi-analytic reference for the minimum-time ascent (seed Part III-A) from its PMP structure.

PMP on the ascent (H affine in u, seed report Sec. VI): the thrust is bang-bang with exactly
one switch, dT = dT_max on [0, t_s], dT_min on [t_s, t1], and tau = 0 (singular channel in
vertical flight), so theta = omega = v_x = p_x = 0 throughout. On each arc the plant
dx/dt = A x + B u is linear with constant u, so its flow is exact: exp([[A, B u], [0, 0]] t).
The two unknowns (t_s, t1) solve p_z(t1) = 8 m, v_z(t1) = v_z,sky. The mass is free.
Source: seed report Sec. VI (structure, one switch); the plant is the problem's own dynamics.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from scipy.linalg import expm
from scipy.optimize import fsolve

from ocp.models.planar import IU, IX


def _linear_plant(problem):
    t, x, u, p = problem.time, problem.state, problem.control, problem.parameters
    A = np.array(ca.Function("A", [t, x, u, p], [ca.jacobian(problem.dynamics, x)])(0, 0, 0, []))
    B = np.array(ca.Function("B", [t, x, u, p], [ca.jacobian(problem.dynamics, u)])(0, 0, 0, []))
    return A, B


def two_arc_reference(problem, first, second, target, guess) -> tuple[float, float]:
    """``(tf, t_s)`` of the vertical two-arc thrust program ``dT = first`` on [0, t_s],
    ``second`` on [t_s, tf], tau = 0, that reaches ``target = (p_z, v_z)`` at tf.

    The plant is the problem's own (linear in x and u, checked: its Jacobians at 0 are its
    dynamics), flown exactly on each arc by ``exp([[A, B u], [0, 0]] t)``.
    """
    A, B = _linear_plant(problem)
    n = problem.n_x

    def flow(x0, uval, dt):
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = A
        M[:n, n] = B @ uval
        return (expm(M * dt) @ np.append(x0, 1.0))[:n]

    u1, u2 = np.array([first, 0.0]), np.array([second, 0.0])

    def residual(z):
        ts, tf = z
        x1 = flow(flow(problem.initial_state, u1, ts), u2, tf - ts)
        return [x1[IX.pz] - target[0], x1[IX.vz] - target[1]]

    ts, tf = fsolve(residual, guess, xtol=1e-12)
    assert np.max(np.abs(residual([ts, tf]))) < 1e-9
    return float(tf), float(ts)


def ascent_reference(problem) -> tuple[float, float]:
    """``(t1, t_s)`` for the problem's target (its TargetState values): full thrust, then
    the least thrust."""
    target = dict(zip(problem.terminal.indices, problem.terminal.values))
    return two_arc_reference(
        problem, problem.control_upper[IU.dT], problem.control_lower[IU.dT],
        (target[IX.pz], target[IX.vz]), [1.4, 2.2],
    )  # fmt: skip


def landing_fuel_reference(problem, altitude: float) -> tuple[float, float, float]:
    """``(J, tf, t_s)`` of the minimum-fuel vertical landing to ``p_z = altitude``, ``v_z = 0``.

    PMP (H affine in dT with the fuel cost alpha (m0 g + dT), free tf, no ceiling on the fall):
    thrust off, then full thrust to touchdown, tau = 0 (singular: H is free of it in vertical
    flight); the fuel is ``alpha T_max (tf - t_s)``. Source: the minimum-fuel vertical landing
    of Meditch (IEEE TAC 9(4), 1964), whose optimal program is this one switch from zero to
    full thrust; the plant is the problem's own.
    """
    from ocp.seed import seed_lander

    prm = seed_lander().params
    tf, ts = two_arc_reference(
        problem, problem.control_lower[IU.dT], problem.control_upper[IU.dT], (altitude, 0.0),
        [0.8, 2.0],
    )  # fmt: skip
    return prm.alpha * prm.thrust_max * (tf - ts), tf, ts
