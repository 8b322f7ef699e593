"""Result types of the convex landing guidance, and the node-wise constraint check."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from ocp.landing import PoweredDescentProblem
from ocp.result import SolveResult
from ocp.status import Status
from ocp.trajectory import Trajectory

__all__ = ["LcvxResult", "SocpSolve", "TfEvaluation", "TfSearch", "constraint_violation"]


@dataclass(frozen=True)
class SocpSolve:
    """One SOCP solved for a result (tf search, P3 or P4), in order of solution.

    Attributes
    ----------
    mode : {"fuel", "elastic", "error", "within"}
        Which SOCP of the family (`guidance.convex.lcvx._socp`).
    tf : float
        Its final time [s].
    status : Status
        Its status.
    iterations : int or None
        Clarabel's iterations.
    solver_time : float
        Clarabel's own solve time [s].
    wall_time : float
        Wall time of the re-solve call (parameters, CVXPY, Clarabel, duals) [s].
    """

    mode: str
    tf: float
    status: Status
    iterations: int | None
    solver_time: float
    wall_time: float


@dataclass(frozen=True)
class TfEvaluation:
    """One SOCP of the tf search.

    tf [s], the scaled objective (``stage`` "elastic": J~ = -z~_N + w miss~; "P3": the
    landing error / L), its envelope derivative dJ~/dtf [1/s] from the duals, the terminal
    miss [m], the status and Clarabel's solve time [s].

    Parameters
    ----------
    tf : float
        The final time tried [s].
    objective : float or None
        The scaled objective (None when the SOCP failed).
    derivative : float or None
        dJ~/dtf [1/s].
    miss : float or None
        The terminal miss [m].
    status : Status
        The SOCP's status.
    solver_time : float
        Clarabel's time [s].
    stage : {"elastic", "P3"}
        Which SOCP was solved.
    """

    tf: float
    objective: float | None
    derivative: float | None
    miss: float | None
    status: Status
    solver_time: float = 0.0
    stage: str = "elastic"


@dataclass(frozen=True)
class TfSearch:
    """Record of a search over tf: every SOCP solved, the chosen tf and its uncertainty [s].

    Parameters
    ----------
    bracket : tuple of float
        The searched ``(lo, hi)`` [s].
    evaluations : tuple of TfEvaluation
        Every SOCP, in the order solved.
    tf : float or None
        The chosen final time [s] (None when the search found none).
    step : float or None
        Its uncertainty [s].
    """

    bracket: tuple[float, float]
    evaluations: tuple[TfEvaluation, ...]
    tf: float | None
    step: float | None

    @property
    def solves(self) -> int:
        """Number of SOCPs the search solved."""
        return len(self.evaluations)

    @property
    def solver_time(self) -> float:
        """Sum of Clarabel's own solve times over the search [s]."""
        return float(sum(e.solver_time for e in self.evaluations))


@dataclass(frozen=True, kw_only=True, eq=False)
class LcvxResult(SolveResult):
    """Outcome of a lossless-convexification solve (SI units throughout).

    Attributes
    ----------
    trajectory : Trajectory or None
        ``t`` (N+1,) [s]; ``x = [r, v, m]`` (7, N+1) [m, m/s, kg]; ``u = T`` (3, N+1) [N], the
        commanded thrust ``m_k u_k`` at the nodes (ZOH repeats the last hold at t_N). ``None``
        unless the status is a success and every constraint holds to tolerance.
    final_time : float or None
        tf [s].
    fuel : float or None
        m_wet - m(tf) [kg].
    landing_error : float or None
        ``||r(tf) - q||`` [m]; for ``min-error`` problems on an infeasible P3 the field is None.
    lossless_gap : float or None
        ``max_k (sigma_k - ||u_k||) / sigma_k`` over the control nodes (the relaxation is tight
        when this is ~0).
    stage : str
        ``"P4"`` (min fuel, pinpoint), ``"P3"`` (min landing error), ``"P4-within"`` (min fuel
        within the P3 error).
    p3 : LcvxResult or None
        The landing-error step that preceded a ``"P4-within"`` solve.
    tf_search : TfSearch or None
        The tf search, when tf was searched.
    solves : int
        Every SOCP solved for this result (search, P3 and P4).
    dfuel_dtf : float or None
        d(fuel)/d(tf) [kg/s] at this tf from the duals (envelope theorem).
    duals : dict of str -> ndarray
        SOCP multipliers by constraint name (CVXPY convention: ``L = J~ + y . (lhs - rhs)``),
        in the *scaled* problem: ``dynamics`` (7, N) for ``x_{k+1} - Phi x_k - ... = 0``,
        ``initial`` (7,), ``thrust_lower``, ``thrust_upper``, ``mass_lower``, ``mass_upper``,
        ``terminal_*``. The scaled objective is ``-z~_N = -(ln m_N - ln m_wet)``. By the
        envelope theorem ``-duals["initial"] = dJ~*/dx~_0`` (tested against neighbouring
        solves) and, by the same argument, ``-duals["dynamics"][:, k] = dJ~*/dx~_{k+1}``: the
        scaled discrete costate at node k+1 of the log-mass problem.
    dual_scaling : dict
        ``L`` [m], ``V`` [m/s], ``T`` [s], ``A`` [m/s^2], ``ln_m_wet``: state ``x~ = x / D`` with
        ``D = [L, L, L, V, V, V, 1]``; a dual ``y~`` of a scaled state equation is ``y = y~ / D``
        per physical unit of that equation's state.
    acceleration, sigma : ndarray
        ``u = T/m`` (3, n_w) and ``sigma`` (n_w,) [m/s^2] at the control nodes.
    hold : str
        ``"zoh"`` or ``"foh"``.
    constraint_violation : dict of str -> float
        Largest relative violation of each constraint at the nodes (`constraint_violation`);
        above 1e-6 (or a lossless gap above 1e-5 outside P3) the status becomes
        ``CONSTRAINT_VIOLATED`` and the trajectory is withheld.
    socps : tuple of SocpSolve
        Every SOCP solved for this result (search, P3, P4), in order; ``stats.solver_time``
        and ``stats.iterations`` are their totals.
    """

    final_time: float | None = None
    fuel: float | None = None
    landing_error: float | None = None
    lossless_gap: float | None = None
    stage: str = "P4"
    p3: LcvxResult | None = None
    tf_search: TfSearch | None = None
    solves: int = 1
    dfuel_dtf: float | None = None
    duals: dict = field(default_factory=dict)
    dual_scaling: dict = field(default_factory=dict)
    acceleration: np.ndarray | None = None
    sigma: np.ndarray | None = None
    hold: str = "foh"
    constraint_violation: dict = field(default_factory=dict)
    socps: tuple[SocpSolve, ...] = ()


def constraint_violation(
    problem: PoweredDescentProblem,
    trajectory: Trajectory,
    *,
    x0: ArrayLike | None = None,
    target: ArrayLike | None = None,
    stage: str = "P4",
    hold: str = "foh",
) -> dict[str, float]:
    """Largest relative violation of each constraint at the nodes of a physical trajectory.

    Thrust bounds relative to rho2, glide slope and terminal position relative to the initial
    distance, velocities relative to the initial speed (each floored at 1 unit), mass relative
    to m_wet. Returns ``{name: violation >= 0}``.

    Parameters
    ----------
    problem : PoweredDescentProblem
        The vehicle, the glide slope and the default x0 and target.
    trajectory : Trajectory
        ``x = [r (m), v (m/s), m (kg)]`` (7, N+1) and thrust ``u`` (3, N+1) [N].
    x0 : array_like, shape (6,), optional
        ``[r0, v0]`` (default the problem's).
    target : array_like, shape (3,), optional
        The landing point [m] (default ``problem.target``).
    stage : str
        ``"P4"`` checks the whole terminal position against the target; any other stage (P3,
        the elastic solve) only the terminal altitude.
    hold : {"foh", "zoh"}
        The control parametrisation the trajectory was computed with (not read: every check
        is at the nodes).

    Returns
    -------
    dict of str to float
        ``thrust_min``, ``thrust_max``, ``dry_mass``, ``initial``, ``terminal_velocity``,
        ``terminal_position`` or ``terminal_altitude``, and ``glide_slope``, ``pointing``,
        ``speed`` where the problem has those constraints.
    """
    pr, veh = problem, problem.vehicle
    x0 = (
        np.concatenate([pr.initial_position, pr.initial_velocity])
        if x0 is None
        else np.asarray(x0, dtype=float)
    )
    q = pr.target if target is None else np.asarray(target, float)
    x, T = trajectory.x, trajectory.u
    r, v, m = x[0:3], x[3:6], x[6]
    tn = np.linalg.norm(T, axis=0)
    dist = max(float(np.linalg.norm(x0[:3] - q)), 1.0)
    speed = max(float(np.linalg.norm(x0[3:6])), 1.0)
    out = {
        "thrust_min": max(0.0, np.max(veh.thrust_min - tn)) / veh.thrust_max,
        "thrust_max": max(0.0, np.max(tn - veh.thrust_max)) / veh.thrust_max,
        "dry_mass": max(0.0, veh.dry_mass - float(np.min(m))) / veh.wet_mass,
        "initial": float(
            max(np.max(np.abs(r[:, 0] - x0[:3])) / dist, np.max(np.abs(v[:, 0] - x0[3:6])) / speed)
        ),
        "terminal_velocity": float(np.max(np.abs(v[:, -1]))) / speed,
    }
    if stage == "P4":
        out["terminal_position"] = float(np.max(np.abs(r[:, -1] - q))) / dist
    else:
        out["terminal_altitude"] = abs(float(r[0, -1] - q[0])) / dist
    if pr.glide_slope_deg is not None:
        cot = 1.0 / np.tan(np.deg2rad(pr.glide_slope_deg))
        rel = r - r[:, -1:]
        g = cot * np.linalg.norm(rel[1:3], axis=0) - rel[0]
        out["glide_slope"] = max(0.0, float(np.max(g))) / dist
    if pr.pointing_deg is not None:
        g = tn * np.cos(np.deg2rad(pr.pointing_deg)) - T[0]
        out["pointing"] = max(0.0, float(np.max(g))) / veh.thrust_max
    if pr.max_speed is not None:
        g = np.linalg.norm(v, axis=0) - pr.max_speed
        out["speed"] = max(0.0, float(np.max(g))) / pr.max_speed
    return {k: float(val) for k, val in out.items()}
