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


def ascent_reference(problem) -> tuple[float, float]:
    """``(t1, t_s)`` for the problem's target (its TargetState values)."""
    t, x, u, p = problem.time, problem.state, problem.control, problem.parameters
    A = np.array(ca.Function("A", [t, x, u, p], [ca.jacobian(problem.dynamics, x)])(0, 0, 0, []))
    B = np.array(ca.Function("B", [t, x, u, p], [ca.jacobian(problem.dynamics, u)])(0, 0, 0, []))
    target = dict(zip(problem.terminal.indices, problem.terminal.values))
    n = problem.n_x

    def flow(x0, uval, dt):
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = A
        M[:n, n] = B @ uval
        return (expm(M * dt) @ np.append(x0, 1.0))[:n]

    u_max = np.array([problem.control_upper[IU.dT], 0.0])
    u_min = np.array([problem.control_lower[IU.dT], 0.0])

    def residual(z):
        ts, t1 = z
        x1 = flow(flow(problem.initial_state, u_max, ts), u_min, t1 - ts)
        return [x1[IX.pz] - target[IX.pz], x1[IX.vz] - target[IX.vz]]

    ts, t1 = fsolve(residual, [1.4, 2.2], xtol=1e-12)
    assert np.max(np.abs(residual([ts, t1]))) < 1e-9
    return float(t1), float(ts)
