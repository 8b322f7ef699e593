"""Re-simulation of a commanded thrust history through the nonlinear 3-DoF dynamics.

The SOCP's trajectory is exact for its own (log-mass, hold-on-acceleration) model; the engines
receive a *thrust* command. Here the thrust ``T_k = m_k u_k`` at the control nodes is held
(ZOH: constant on [t_k, t_{k+1}); FOH: linear between nodes) and integrated with `solve_ivp`
through `PointMassLander.equations_of_motion` (``dm/dt = -alpha ||T||``, true mass), interval by
interval so that the hold's corners are integration break points. The terminal miss measures
the discretization error of the plan; it shrinks as the mesh is refined.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ocp.errors import ProblemDefinitionError
from ocp.landing import PoweredDescentProblem
from ocp.models.point_mass import PointMassLander
from ocp.trajectory import Trajectory

__all__ = ["Resimulation", "resimulate"]


@dataclass(frozen=True)
class Resimulation:
    """Result of `resimulate` (SI units).

    Attributes
    ----------
    trajectory : Trajectory
        Simulated states at the plan's nodes, x (7, N+1), with the commanded thrust as u.
    position_miss : float
        ``||r_sim(tf) - r_plan(tf)||`` [m].
    velocity_miss : float
        ``||v_sim(tf) - v_plan(tf)||`` [m/s].
    mass_error : float
        ``m_sim(tf) - m_plan(tf)`` [kg].
    """

    trajectory: Trajectory
    position_miss: float
    velocity_miss: float
    mass_error: float


def resimulate(
    problem: PoweredDescentProblem,
    plan: Trajectory,
    *,
    hold: str = "foh",
    rtol: float = 1e-10,
    atol: float = 1e-9,
) -> Resimulation:
    """Integrate the plan's thrust command from ``plan.x[:, 0]`` through the nonlinear EOM.

    Parameters
    ----------
    problem : PoweredDescentProblem
        Supplies the vehicle (gravity, alpha, planet rate).
    plan : Trajectory
        ``t`` (N+1,) [s], ``x = [r, v, m]`` (7, N+1), ``u = T`` (3, N+1) [N], e.g.
        ``LcvxResult.trajectory``.
    hold : {"foh", "zoh"}
        How the thrust is held between nodes (use the hold the plan was computed with).
    rtol, atol : float
        `solve_ivp` (DOP853) tolerances.
    """
    if not isinstance(plan, Trajectory) or plan.n_x != 7 or plan.n_u != 3:
        raise ProblemDefinitionError("plan", "a point-mass Trajectory (7 states, 3 controls)", plan)
    if hold not in ("zoh", "foh"):
        raise ProblemDefinitionError("hold", "'zoh' or 'foh'", hold)
    f = PointMassLander(problem.vehicle).f
    t, U = plan.t, plan.u
    x = plan.x[:, 0].copy()
    xs = [x.copy()]
    for k in range(t.size - 1):
        t0, t1 = t[k], t[k + 1]
        Tk, Tk1 = U[:, k], (U[:, k] if hold == "zoh" else U[:, k + 1])

        def rhs(s, y, t0=t0, t1=t1, Tk=Tk, Tk1=Tk1):
            lam = (s - t0) / (t1 - t0)
            return np.array(f(s, y, (1 - lam) * Tk + lam * Tk1, [])).ravel()

        sol = solve_ivp(rhs, (t0, t1), x, method="DOP853", rtol=rtol, atol=atol)
        x = sol.y[:, -1]
        xs.append(x.copy())
    X = np.array(xs).T
    traj = Trajectory.labelled(plan, t=t, x=X, u=U, meta={"resimulated": True, "hold": hold})
    return Resimulation(
        trajectory=traj,
        position_miss=float(np.linalg.norm(X[0:3, -1] - plan.x[0:3, -1])),
        velocity_miss=float(np.linalg.norm(X[3:6, -1] - plan.x[3:6, -1])),
        mass_error=float(X[6, -1] - plan.x[6, -1]),
    )
