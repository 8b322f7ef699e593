"""Clarabel through CVXPY as LCVX and SCP both use it: its settings and its outcomes.

`ClarabelOptions` are the Clarabel settings of every convex solve (the ``options`` of
`ConvexLandingGuidance` and `solve_lcvx`, `ClosedLoopOptions.options`, `SCvxOptions.clarabel`
/ `PTROptions.clarabel`), and `status_from_cvxpy` is the one place where CVXPY/Clarabel
outcomes become a `Status`.

CVXPY does not keep Clarabel's own status object; it maps Clarabel's codes one-to-one onto its
status strings (``Solved`` -> ``optimal``, ``AlmostSolved`` -> ``optimal_inaccurate``,
``PrimalInfeasible`` -> ``infeasible``, ``AlmostPrimalInfeasible`` -> ``infeasible_inaccurate``,
``DualInfeasible`` -> ``unbounded``, ``AlmostDualInfeasible`` -> ``unbounded_inaccurate``,
``MaxIterations``/``MaxTime`` -> ``user_limit``, ``NumericalError``/``InsufficientProgress`` ->
a raised ``cvxpy.error.SolverError``). The CVXPY string is therefore the raw status we keep.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ocp.errors import ProblemDefinitionError, SolverError
from ocp.limits import check_time_limit
from ocp.status import Status

__all__ = ["ClarabelOptions", "status_from_cvxpy", "SOLVER_ERROR"]


@dataclass(frozen=True, kw_only=True)
class ClarabelOptions:
    """Clarabel settings passed through CVXPY (unknown names fail at construction).

    ``tol_*`` are Clarabel's own tolerances on the *scaled* problem. ``time_limit`` [s]
    (None: no limit) bounds each SOCP solve (Clarabel ``time_limit``; reaching it gives
    `Status.TIME_LIMIT`). A tf search is a bounded number of such solves (``max_solves``).

    Parameters
    ----------
    tol_gap_abs, tol_gap_rel : float
        Clarabel's absolute and relative duality-gap tolerances (default 1e-9).
    tol_feas : float
        Clarabel's feasibility tolerance (default 1e-9).
    max_iter : int
        Interior-point iterations per SOCP (default 200).
    time_limit : float, optional
        Seconds per SOCP solve (default none).
    """

    tol_gap_abs: float = 1e-9
    tol_gap_rel: float = 1e-9
    tol_feas: float = 1e-9
    max_iter: int = 200
    time_limit: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "time_limit", check_time_limit("options.time_limit", self.time_limit)
        )
        for f in fields(self):
            if f.name == "time_limit":
                continue
            v = getattr(self, f.name)
            if isinstance(v, bool) or not (
                isinstance(v, (int, float)) and np.isfinite(v) and v > 0
            ):
                raise ProblemDefinitionError(f"options.{f.name}", "a finite positive number", v)
        if not isinstance(self.max_iter, int):
            raise ProblemDefinitionError("options.max_iter", "an integer > 0", self.max_iter)

    def as_kwargs(self) -> dict:
        """The keyword arguments of ``cvxpy.Problem.solve(solver="CLARABEL", ...)``.

        Returns
        -------
        dict
            The fields (``time_limit`` only when set) and ``presolve_enable=False``.
        """
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        if out["time_limit"] is None:
            del out["time_limit"]
        out["max_iter"] = int(out["max_iter"])
        out["presolve_enable"] = False  # keeps Clarabel's in-place data update possible
        return out


#: Raw status recorded when CVXPY raised ``SolverError`` (Clarabel NumericalError and the like).
SOLVER_ERROR = "solver_error"

_MAP = {
    "optimal": Status.SOLVED,
    "optimal_inaccurate": Status.SOLVED_INACCURATE,
    "infeasible": Status.INFEASIBLE,
    "infeasible_inaccurate": Status.INFEASIBLE,
    "unbounded": Status.UNBOUNDED,
    "unbounded_inaccurate": Status.UNBOUNDED,
    SOLVER_ERROR: Status.NUMERICAL_ERROR,
}


def status_from_cvxpy(
    raw: str | None, iterations: int | None = None, max_iter: int | None = None
) -> Status:
    """Map a CVXPY status string (Clarabel backend) to `Status`.

    ``user_limit`` is `Status.MAX_ITERATIONS` when the iteration count reached ``max_iter``,
    otherwise `Status.TIME_LIMIT` (Clarabel's ``MaxTime``, from ``time_limit``). Anything else
    raises `SolverError`.
    """
    if raw == "user_limit":
        if iterations is not None and max_iter is not None and iterations >= max_iter:
            return Status.MAX_ITERATIONS
        return Status.TIME_LIMIT
    status = _MAP.get(raw) if raw is not None else None
    if status is None:
        raise SolverError("clarabel", raw, "unrecognised CVXPY status")
    return status
