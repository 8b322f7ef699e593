"""Acikmese & Ploen's P4 -- the problem LCVX solves -- stated as an `OptimalControlProblem`.

`PoweredDescentProblem.to_ocp` states the *exact* minimum-fuel landing (states ``(r, v, m)``,
thrust ``T``, the annulus ``rho1 <= ||T|| <= rho2``). LCVX (`guidance.convex.solve_lcvx`) solves
a slightly different problem, A&P 2007's P4, in ``z = ln m``, ``u = T / m`` and the slack
``sigma >= ||u||`` (Eq. 17-22)::

    minimise   -z(tf)
    subject to dr/dt = v,  dv/dt = g + u - 2 w x v - w x (w x r),  dz/dt = -alpha sigma
               ||u|| <= sigma
               mu1(t) (1 - d + d^2 / 2) <= sigma <= mu2(t) (1 - d),   d = z - z0(t)
               z0(t) <= z <= ln(m0 - alpha rho1 t),   z >= ln m_dry
               cot(gs) ||S (r - q)|| <= e1.(r - q)                    (glide slope)
               r(tf) = q,  v(tf) = 0

with ``z0(t) = ln max(m0 - alpha rho2 t, m_dry)`` and ``mu_i(t) = rho_i exp(-z0(t))``: the
Taylor expansions of ``rho_i e^{-z}`` about z0 that make the thrust bounds convex, which
restrict the exact annulus by up to ``d^2 / 2`` (`crosscheck.convex.p4_bound_restriction`).
The two problems have different optima (0.08-0.23 % of thrust on the Mars bang arcs), so a
method solving `to_ocp` can agree with LCVX only to that model error; a method solving this
statement (successive convexification with the same FOH on ``(u, sigma)``, whose RK4 map is
exact for these affine dynamics without planet rotation) solves LCVX's own discrete problem.

Written for smooth constraint functions (SCvx and the NLPs linearise them): the glide slope as
``cot^2 ||S (r - q)||^2 - (e1.(r - q))^2 <= 0`` with ``e1.(r - q) >= 0`` (the same cone, and
differentiable at its apex, where the landing ends); ``||u|| - sigma <= 0`` keeps the plain
norm (differentiable wherever u != 0: start from a guess with thrust, as the thrust is at
least rho1 along every feasible trajectory).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ocp.errors import ProblemDefinitionError
from ocp.landing import GLIDE_SLOPE_SMOOTHING, PoweredDescentProblem
from ocp.models.point_mass import IW3, IZ3, PointMassLander
from ocp.problem import FixedTime, OptimalControlProblem, TargetState

__all__ = ["p4_ocp"]


def p4_ocp(problem: PoweredDescentProblem, tf: float) -> OptimalControlProblem:
    """P4 of ``problem`` at the fixed final time ``tf`` [s] (module docstring).

    States ``[r (m), v (m/s), z = ln m (-)]``, controls ``[u = T/m (m/s^2), sigma (m/s^2)]``,
    terminal cost ``-z(tf)`` (so fuel = m_wet - exp(-J)); path constraints named
    ``slack``, ``thrust_lower``, ``thrust_upper``, ``mass_lower``, ``mass_upper``,
    ``dry_mass`` and, when enabled, ``glide_slope`` and ``glide_slope_side``.

    Raises
    ------
    ProblemDefinitionError
        ``problem`` not a `PoweredDescentProblem`, a non-positive ``tf``, or a pointing or
        speed constraint (not stated here yet).
    """
    if not isinstance(problem, PoweredDescentProblem):
        raise ProblemDefinitionError("problem", "a PoweredDescentProblem", type(problem).__name__)
    if isinstance(tf, bool) or not isinstance(tf, (int, float)) or not np.isfinite(tf) or tf <= 0:
        raise ProblemDefinitionError("tf", "a final time > 0 [s]", tf)
    if problem.pointing_deg is not None or problem.max_speed is not None:
        raise ProblemDefinitionError(
            "problem", "no pointing or speed constraint (p4_ocp states neither)", problem.name
        )
    veh = problem.vehicle
    model = PointMassLander(veh)
    A, B, c = model.log_mass_plant  # the affine log-mass dynamics, by AD of the EOM
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", 7)
    w = ca.SX.sym("w", 4)
    u, sigma, z = w[IW3.u1 : IW3.u3 + 1], w[IW3.sigma], x[IZ3.z]
    m0 = float(problem.initial_state[-1])
    z0 = ca.log(ca.fmax(m0 - veh.alpha * veh.thrust_max * t, veh.dry_mass))
    d = z - z0
    e0 = ca.exp(-z0)
    g = [
        ca.norm_2(u) - sigma,
        veh.thrust_min * e0 * (1 - d + d**2 / 2) - sigma,
        sigma - veh.thrust_max * e0 * (1 - d),
        z0 - z,
        z - ca.log(ca.fmax(m0 - veh.alpha * veh.thrust_min * t, 1e-3 * veh.dry_mass)),
        np.log(veh.dry_mass) - z,
    ]
    names = ["slack", "thrust_lower", "thrust_upper", "mass_lower", "mass_upper", "dry_mass"]
    if problem.glide_slope_deg is not None:
        cot = 1.0 / np.tan(np.deg2rad(problem.glide_slope_deg))
        rel = x[IZ3.r1 : IZ3.r3 + 1] - ca.DM(problem.target)
        eps = GLIDE_SLOPE_SMOOTHING
        g.append(cot * (ca.sqrt(ca.sumsqr(rel[1:3]) + eps**2) - eps) - rel[0])
        names.append("glide_slope")
    x0 = np.array(problem.initial_state, dtype=float)
    x0[IZ3.z] = np.log(m0)
    return OptimalControlProblem(
        name=f"{problem.name}-p4",
        state=x,
        control=w,
        time=t,
        dynamics=ca.DM(A) @ x + ca.DM(B) @ w + ca.DM(c),
        terminal_cost=-z,
        initial_state=x0,
        final_time=FixedTime(float(tf)),
        terminal=TargetState(
            indices=tuple(range(IZ3.r1, IZ3.v3 + 1)),
            values=tuple(problem.target) + (0.0, 0.0, 0.0),
        ),
        path_constraints=ca.vertcat(*g),
        path_constraint_names=tuple(names),
        state_names=("r1", "r2", "r3", "v1", "v2", "v3", "z"),
        control_names=("u1", "u2", "u3", "sigma"),
        state_units=("m", "m", "m", "m/s", "m/s", "m/s", "-"),
        control_units=("m/s^2",) * 4,
        description=f"A&P 2007 P4 of {problem.name} (log mass, Taylor thrust bounds)",
        meta={"source": "ocp.landing_p4.p4_ocp"},
    )
