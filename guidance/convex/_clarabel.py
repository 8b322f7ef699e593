"""The one place where CVXPY/Clarabel outcomes become a `Status`.

CVXPY does not keep Clarabel's own status object; it maps Clarabel's codes one-to-one onto its
status strings (``Solved`` -> ``optimal``, ``AlmostSolved`` -> ``optimal_inaccurate``,
``PrimalInfeasible`` -> ``infeasible``, ``AlmostPrimalInfeasible`` -> ``infeasible_inaccurate``,
``DualInfeasible`` -> ``unbounded``, ``AlmostDualInfeasible`` -> ``unbounded_inaccurate``,
``MaxIterations``/``MaxTime`` -> ``user_limit``, ``NumericalError``/``InsufficientProgress`` ->
a raised ``cvxpy.error.SolverError``). The CVXPY string is therefore the raw status we keep.
"""

from __future__ import annotations

from ocp.errors import SolverError
from ocp.status import Status

__all__ = ["status_from_cvxpy", "SOLVER_ERROR"]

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
