"""Re-simulation of a convex plan through the nonlinear 3-DoF dynamics.

The SOCP's trajectory is exact for its own model: the log-mass dynamics with the *acceleration*
``u = T/m`` (and ``sigma``) held between nodes (ZOH: constant on [t_k, t_{k+1}); FOH: linear).
A plant that holds the *thrust* ``T_k = m_k u_k`` instead sees the commanded acceleration drift
as the mass falls (``T_k / m(t)`` rather than ``u_k``), which at N = 50 on the Mars example is a
27-55 m terminal miss that is not the plan's fault. `resimulate` therefore holds by default the
same quantity as the SOCP, the acceleration: the engine is commanded ``T(t) = m(t) u(t)`` with
``u(t)`` the plan's hold of ``u_k = T_k / m_k``, and the true mass flow ``dm/dt = -alpha ||T||``
(`PointMassLander.equations_of_motion`). For ZOH this is the SOCP's own dynamics (``sigma_k =
||u_k||`` on a lossless solution), so the miss is the integration error only; for FOH the only
model difference is ``||u(t)||`` against the linear ``sigma(t)`` between nodes. ``holds="thrust"``
keeps the thrust-hold model for comparison. The integration runs interval by interval so that the
hold's corners are break points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ocp.errors import ProblemDefinitionError
from ocp.landing import PoweredDescentProblem
from ocp.models.point_mass import IX3, PointMassLander
from ocp.trajectory import Trajectory

__all__ = ["HELD_QUANTITIES", "Resimulation", "resimulate"]

#: What the plant holds between the plan's nodes: the SOCP's acceleration ``T/m``, or thrust.
HELD_QUANTITIES = ("acceleration", "thrust")


@dataclass(frozen=True)
class Resimulation:
    """Result of `resimulate` (SI units).

    Attributes
    ----------
    trajectory : Trajectory
        Simulated states at the plan's nodes, x (7, N+1), with the applied thrust at the nodes
        as u (3, N+1) [N].
    position_miss : float
        ``||r_sim(tf) - r_plan(tf)||`` [m].
    velocity_miss : float
        ``||v_sim(tf) - v_plan(tf)||`` [m/s].
    mass_error : float
        ``m_sim(tf) - m_plan(tf)`` [kg].
    holds : str
        The quantity held between nodes (``"acceleration"`` or ``"thrust"``).
    """

    trajectory: Trajectory
    position_miss: float
    velocity_miss: float
    mass_error: float
    holds: str = "acceleration"


def resimulate(
    problem: PoweredDescentProblem,
    plan: Trajectory,
    *,
    hold: str = "foh",
    holds: str = "acceleration",
    rtol: float = 1e-10,
    atol: float = 1e-9,
) -> Resimulation:
    """Integrate the plan's command from ``plan.x[:, 0]`` through the nonlinear EOM.

    Parameters
    ----------
    problem : PoweredDescentProblem
        Supplies the vehicle (gravity, alpha, planet rate).
    plan : Trajectory
        ``t`` (N+1,) [s], ``x = [r, v, m]`` (7, N+1), ``u = T`` (3, N+1) [N], e.g.
        ``LcvxResult.trajectory`` (whose ``T_k = m_k u_k`` at the nodes).
    hold : {"foh", "zoh"}
        How the command is held between nodes (use the hold the plan was computed with).
    holds : {"acceleration", "thrust"}
        The held quantity: ``"acceleration"`` (``u_k = T_k / m_k``, the SOCP's; the engine
        tracks ``T = m(t) u(t)``) or ``"thrust"`` (``T_k`` itself).
    rtol, atol : float
        `solve_ivp` (DOP853) tolerances.

    Returns
    -------
    Resimulation
        The simulated states (7, N+1) at the plan's nodes with the applied thrust (3, N+1)
        [N], and the terminal position, velocity and mass misses against the plan.

    Raises
    ------
    ProblemDefinitionError
        A plan that is not a point-mass trajectory, or an unknown ``hold`` or ``holds``.
    """
    if not isinstance(plan, Trajectory) or plan.n_x != 7 or plan.n_u != 3:
        raise ProblemDefinitionError("plan", "a point-mass Trajectory (7 states, 3 controls)", plan)
    if hold not in ("zoh", "foh"):
        raise ProblemDefinitionError("hold", "'zoh' or 'foh'", hold)
    if holds not in HELD_QUANTITIES:
        raise ProblemDefinitionError("holds", f"one of {HELD_QUANTITIES}", holds)
    f = PointMassLander(problem.vehicle).f
    t = plan.t
    per_mass = holds == "acceleration"
    # u_k = T_k / m_k: exact at the control nodes of an LcvxResult (ZOH's repeated last column
    # is never used as a hold start).
    U = plan.u / plan.x[IX3.m] if per_mass else plan.u
    x = plan.x[:, 0].copy()
    xs, applied = [x.copy()], []
    for k in range(t.size - 1):
        t0, t1 = t[k], t[k + 1]
        Uk, Uk1 = U[:, k], (U[:, k] if hold == "zoh" else U[:, k + 1])

        def rhs(s, y, t0=t0, t1=t1, Uk=Uk, Uk1=Uk1):
            lam = (s - t0) / (t1 - t0)
            cmd = (1 - lam) * Uk + lam * Uk1
            return np.array(f(s, y, y[IX3.m] * cmd if per_mass else cmd, [])).ravel()

        applied.append(x[IX3.m] * Uk if per_mass else Uk)
        sol = solve_ivp(rhs, (t0, t1), x, method="DOP853", rtol=rtol, atol=atol)
        x = sol.y[:, -1]
        xs.append(x.copy())
    last = U[:, -1] if hold == "foh" else U[:, -2]
    applied.append(x[IX3.m] * last if per_mass else last)
    X = np.array(xs).T
    meta = {"resimulated": True, "hold": hold, "holds": holds}
    traj = Trajectory.labelled(plan, t=t, x=X, u=np.array(applied).T, meta=meta)
    return Resimulation(
        trajectory=traj,
        position_miss=float(np.linalg.norm(X[0:3, -1] - plan.x[0:3, -1])),
        velocity_miss=float(np.linalg.norm(X[3:6, -1] - plan.x[3:6, -1])),
        mass_error=float(X[IX3.m, -1] - plan.x[IX3.m, -1]),
        holds=holds,
    )
