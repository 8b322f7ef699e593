"""An `LcvxResult` from the SOCPs of one `ConvexLandingGuidance.solve`, in SI units.

The SOCP's scaled solution (`_Outcome`) becomes the physical trajectory (``r = L r~``,
``v = V v~``, ``m = exp(z~ + ln m_wet)``, ``T = m A u~``), is checked node by node against
every constraint (`constraint_violation`) and the lossless gap, and carries the record of every
SOCP of the solve (`SocpSolve`).
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from guidance.convex.lcvx._socp import _Outcome
from guidance.convex.lcvx.result import LcvxResult, SocpSolve, TfSearch, constraint_violation
from ocp.accuracy import Accuracy
from ocp.models.point_mass import IZ3, PointMassLander
from ocp.result import SolverStats
from ocp.status import Status
from ocp.trajectory import Trajectory

if TYPE_CHECKING:
    from guidance.convex.lcvx.solver import ConvexLandingGuidance

__all__: list[str] = []

#: Relative violation above which a trajectory is withheld (Clarabel solves the scaled problem
#: to ~1e-9; the conservative thrust bounds add no violation).
_VIOLATION_TOL = 1e-6
#: Lossless gap above which the relaxation is not tight and the trajectory is withheld.
_GAP_TOL = 1e-5


def empty_bracket(guidance: ConvexLandingGuidance, t_start: float) -> LcvxResult | None:
    """INFEASIBLE without a solve when A&P's tf bracket is empty (too little propellant).

    ``t_min = m_dry ||v0|| / rho2`` is the shortest burn that can cancel v0 and
    ``t_max = m_fuel / (alpha rho1)`` the longest the propellant allows at minimum thrust;
    ``t_min > t_max`` means no landing exists (A&P 2007, Sec. IV).
    """
    pr = guidance.problem
    if pr.tf_bracket is not None:
        return None
    t_min, t_max = pr.paper_bracket
    if t_min < t_max:
        return None
    veh = pr.vehicle
    detail = (
        f"not enough propellant to land: stopping from |v0| = "
        f"{np.linalg.norm(pr.initial_velocity):.4g} m/s needs a burn of at least "
        f"t_min = m_dry |v0| / rho2 = {t_min:.4g} s, but the propellant "
        f"(wet_mass - dry_mass = {veh.fuel_mass:.4g} kg) lasts at most "
        f"t_max = m_fuel / (alpha rho1) = {t_max:.4g} s"
    )
    return LcvxResult(
        problem_name=pr.name,
        method="lcvx",
        status=Status.INFEASIBLE,
        trajectory=None,
        cost=None,
        stats=SolverStats(
            backend="clarabel", raw_status=None, wall_time=time.perf_counter() - t_start
        ),
        detail=detail,
        tf_search=None,
        solves=0,
        hold=guidance.hold,
    )


def failed_search(
    guidance: ConvexLandingGuidance, search: TfSearch, trace: list[SocpSolve], t_start: float
) -> LcvxResult:
    """The result of a tf search that found no feasible tf."""
    last = search.evaluations[-1].status if search.evaluations else Status.INFEASIBLE
    return LcvxResult(
        problem_name=guidance.problem.name,
        method="lcvx",
        status=last if not last.success else Status.INFEASIBLE,
        trajectory=None,
        cost=None,
        stats=SolverStats(
            backend="clarabel",
            raw_status=None,
            wall_time=time.perf_counter() - t_start,
            solver_time=sum(s.solver_time for s in trace),
            extra={"socp_solves": len(trace)},
        ),
        detail=f"no feasible tf found in the bracket {search.bracket} s",
        tf_search=search,
        solves=search.solves,
        hold=guidance.hold,
        socps=tuple(trace),
    )


def _stats(
    guidance: ConvexLandingGuidance, o: _Outcome, trace: list[SocpSolve], solves: int,
    t_start: float,
) -> SolverStats:  # fmt: skip
    """Totals over every SOCP of this solve (tf search, P3 and P4), not only the last one."""
    sc = guidance.scaling
    total = sum(s.solver_time for s in trace) if trace else o.solver_time
    return SolverStats(
        backend="clarabel",
        raw_status=o.raw,
        iterations=sum(s.iterations or 0 for s in trace) if trace else o.iterations,
        wall_time=time.perf_counter() - t_start,
        solver_time=total,
        build_time=guidance.build_time + sum(s.build_time for s in guidance._socps.values()),
        extra={
            "socp_solves": solves,
            "last_solver_time": o.solver_time,
            "last_wall_time": o.wall_time,
            "solver_time_total": total,
            "total_time": time.perf_counter() - t_start,
            "scaling": {"L": sc.L, "V": sc.V, "T": sc.T, "A": sc.A},
        },
    )


def _trajectory(guidance: ConvexLandingGuidance, o: _Outcome, X: np.ndarray, W: np.ndarray,
                stage: str) -> Trajectory:  # fmt: skip
    """The SOCP solution in SI units: ``t`` (N+1,), ``x = [r, v, m]``, ``u = T`` [N]."""
    sc, N = guidance.scaling, guidance.problem.intervals
    m = np.exp(X[IZ3.z] + sc.ln_m_wet)
    thrust = W[0:3] * sc.A * m[: guidance.n_w]
    if guidance.hold == "zoh":
        thrust = np.hstack([thrust, thrust[:, -1:]])
    return Trajectory(
        t=np.linspace(0.0, o.tf, N + 1),
        x=np.vstack([X[0:3] * sc.L, X[3:6] * sc.V, m]),
        u=thrust,
        state_names=PointMassLander.state_names,
        control_names=PointMassLander.control_names,
        state_units=PointMassLander.state_units,
        control_units=PointMassLander.control_units,
        meta={"hold": guidance.hold, "stage": stage},
    )


def _failure(o: _Outcome, stage: str) -> str:
    """Why the SOCP ``o`` gave no trajectory."""
    if o.status is not Status.INFEASIBLE:
        return f"CVXPY/Clarabel status {o.raw!r} at tf = {o.tf:.6g} s"
    if stage == "P3":
        return f"no landing with zero final velocity exists at tf = {o.tf:.6g} s"
    return f"no landing satisfies every constraint at tf = {o.tf:.6g} s"


def build(
    guidance: ConvexLandingGuidance,
    o: _Outcome,
    x0: np.ndarray,
    q: np.ndarray,
    stage: str,
    search: TfSearch | None,
    solves: int,
    t_start: float,
    trace: list[SocpSolve],
    p3: LcvxResult | None = None,
) -> LcvxResult:
    """The result of the SOCP ``o`` (stage ``"P4"``, ``"P3"`` or ``"P4-within"``)."""
    sc, pr = guidance.scaling, guidance.problem
    failed = not o.status.success or o.X is None or o.W is None or o.value is None
    bare = LcvxResult(
        problem_name=pr.name,
        method="lcvx",
        status=o.status,
        trajectory=None,
        cost=None,
        detail=_failure(o, stage) if failed else "",
        stats=_stats(guidance, o, trace, solves, t_start),
        stage=stage,
        p3=p3,
        tf_search=search,
        solves=solves,
        hold=guidance.hold,
        final_time=o.tf,
        dual_scaling={"L": sc.L, "V": sc.V, "T": sc.T, "A": sc.A, "ln_m_wet": sc.ln_m_wet},
        socps=tuple(trace),
    )
    if failed or o.X is None or o.W is None or o.value is None:
        return bare
    traj = _trajectory(guidance, o, o.X, o.W, stage)
    r, m = traj.x[0:3], traj.x[6]
    acc, sig = o.W[0:3] * sc.A, o.W[3] * sc.A
    gap = float(np.max((sig - np.linalg.norm(acc, axis=0)) / sig))
    fuel = float(m[0] - m[-1])
    dfuel = None
    if o.derivative is not None and o.mode in ("fuel", "within"):
        # J~ = -z~_N so fuel = m_wet (1 - exp(-J~)); d fuel / d tf = m_N dJ~/dtf.
        dfuel = float(m[-1] * o.derivative)
    viol = constraint_violation(pr, traj, x0=x0, target=q, stage=stage, hold=guidance.hold)
    status, detail = o.status, ""
    shown: Trajectory | None = traj
    worst = max(viol.values())
    if worst > _VIOLATION_TOL or (stage != "P3" and gap > _GAP_TOL):
        status = Status.CONSTRAINT_VIOLATED
        detail = (
            f"largest relative constraint violation {worst:.3g}, lossless gap {gap:.3g}; "
            "the trajectory is withheld"
        )
        shown = None
    opts = guidance.options
    return replace(
        bare,
        status=status,
        trajectory=shown,
        cost=float(o.value) * sc.L if stage == "P3" else fuel,
        detail=detail,
        fuel=fuel,
        landing_error=float(np.linalg.norm(r[:, -1] - q)),
        lossless_gap=gap,
        dfuel_dtf=dfuel,
        duals=o.duals,
        acceleration=acc,
        sigma=sig,
        constraint_violation=viol,
        # a held control and a costate from the discrete duals: first order in the step
        accuracy=Accuracy(
            method="lcvx",
            state_order=1,
            costate_order=1,
            control_order=1,
            step=float(o.tf) / pr.intervals,
            solver_tolerance=max(opts.tol_gap_rel, opts.tol_feas),
        ),
    )
