"""`IpoptOptions` (typos fail at construction) and the one map of IPOPT codes to `Status`."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

from ocp.errors import ProblemDefinitionError, SolverError
from ocp.limits import check_time_limit
from ocp.status import Status

__all__ = ["IpoptOptions", "status_from_ipopt"]

_MU_STRATEGIES = ("monotone", "adaptive")


@dataclass(frozen=True, kw_only=True)
class IpoptOptions:
    """Options passed to IPOPT (through CasADi's ``nlpsol``).

    Parameters
    ----------
    tol : float
        IPOPT ``tol``: convergence tolerance on the scaled KKT error (> 0).
    acceptable_tol : float
        IPOPT ``acceptable_tol`` (a solve that only meets it is `Status.SOLVED_INACCURATE`).
    max_iter : int
        IPOPT ``max_iter`` (>= 0).
    mu_strategy : {"monotone", "adaptive"}
        Barrier update strategy.
    print_level : int
        IPOPT ``print_level`` in [0, 12] (0 = silent).
    time_limit : float or None
        Wall-time limit of one IPOPT solve [s] (IPOPT ``max_wall_time``); reaching it gives
        `Status.TIME_LIMIT` with the last iterate. The fallback ladder starts no new attempt
        once the limit has passed since the solve began, so a solve with fallbacks ends within
        the limit plus at most one attempt's limit.
    fallback : bool
        When True, a failed solve (numerical error or non-convergence, not infeasibility or
        an iteration limit) is retried along a ladder: ``mu_strategy="adaptive"``, then a
        relaxed solve (tol 1e-5) whose iterate and multipliers warm-start a strict one. Every
        attempt is recorded in `DirectResult.attempts`.
    extra : dict
        Raw IPOPT options (names without the ``ipopt.`` prefix), passed as given.
    """

    tol: float = 1e-8
    acceptable_tol: float = 1e-6
    max_iter: int = 3000
    mu_strategy: str = "monotone"
    print_level: int = 0
    time_limit: float | None = None
    fallback: bool = True
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        for key in ("tol", "acceptable_tol"):
            value = getattr(self, key)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not (math.isfinite(value) and value > 0)
            ):
                raise ProblemDefinitionError(f"options.{key}", "a finite number > 0", value)
        if (
            isinstance(self.max_iter, bool)
            or not isinstance(self.max_iter, int)
            or self.max_iter < 0
        ):
            raise ProblemDefinitionError("options.max_iter", "an integer >= 0", self.max_iter)
        if self.mu_strategy not in _MU_STRATEGIES:
            raise ProblemDefinitionError(
                "options.mu_strategy", f"one of {_MU_STRATEGIES}", self.mu_strategy
            )
        if (
            isinstance(self.print_level, bool)
            or not isinstance(self.print_level, int)
            or not 0 <= self.print_level <= 12
        ):
            raise ProblemDefinitionError(
                "options.print_level", "an integer in [0, 12]", self.print_level
            )
        object.__setattr__(
            self, "time_limit", check_time_limit("options.time_limit", self.time_limit)
        )
        if not isinstance(self.fallback, bool):
            raise ProblemDefinitionError("options.fallback", "True or False", self.fallback)
        if not isinstance(self.extra, dict) or not all(isinstance(k, str) for k in self.extra):
            raise ProblemDefinitionError(
                "options.extra", "a dict of IPOPT option names", self.extra
            )

    def replace(self, **changes: Any) -> IpoptOptions:
        """A copy with the given fields changed (validated again).

        Parameters
        ----------
        **changes
            Field names and their new values.

        Returns
        -------
        IpoptOptions
        """
        return replace(self, **changes)

    def casadi(self, *, warm: bool = False) -> dict:
        """The ``nlpsol`` options dict (silent, exact Hessian by CasADi AD).

        Parameters
        ----------
        warm : bool
            Add IPOPT's warm-start settings (start from the given primal-dual point, small
            bound pushes, ``mu_init = 1e-6``).

        Returns
        -------
        dict
            ``{"ipopt": {...}, ...}`` for ``casadi.nlpsol``; ``extra`` overrides last.
        """
        ipopt = {
            "tol": float(self.tol),
            "acceptable_tol": float(self.acceptable_tol),
            "max_iter": int(self.max_iter),
            "mu_strategy": self.mu_strategy,
            "print_level": int(self.print_level),
            "sb": "yes",
            "hessian_approximation": "exact",
        }
        if self.time_limit is not None:
            ipopt["max_wall_time"] = float(self.time_limit)
        if warm:
            ipopt.update(
                warm_start_init_point="yes",
                warm_start_bound_push=1e-9,
                warm_start_slack_bound_push=1e-9,
                warm_start_mult_bound_push=1e-9,
                mu_init=1e-6,
            )
        ipopt.update(self.extra)
        return {"ipopt": ipopt, "print_time": False, "record_time": True, "error_on_fail": False}

    def key(self, warm: bool = False) -> tuple:
        """Hashable identity of the IPOPT settings (computed once; the options are frozen).

        Parameters
        ----------
        warm : bool
            Whether the warm-start settings are added.

        Returns
        -------
        tuple
            The fields (``fallback`` excluded) and ``warm``: a solver-cache key.
        """
        try:
            base = self.__dict__["_key"]
        except KeyError:
            d = asdict(self)
            d["extra"] = tuple(sorted(self.extra.items()))
            d.pop("fallback")
            base = tuple(sorted(d.items()))
            object.__setattr__(self, "_key", base)
        return (base, warm)


# The one place IPOPT's return codes (CasADi ``stats()["return_status"]``) become a `Status`.
_IPOPT_STATUS: dict[str, Status] = {
    "Solve_Succeeded": Status.SOLVED,
    "Solved_To_Acceptable_Level": Status.SOLVED_INACCURATE,
    "Infeasible_Problem_Detected": Status.INFEASIBLE,
    "Search_Direction_Becomes_Too_Small": Status.NOT_CONVERGED,
    "Diverging_Iterates": Status.UNBOUNDED,
    "User_Requested_Stop": Status.USER_LIMIT,
    "Feasible_Point_Found": Status.NOT_CONVERGED,
    "Maximum_Iterations_Exceeded": Status.MAX_ITERATIONS,
    "Restoration_Failed": Status.NUMERICAL_ERROR,
    "Error_In_Step_Computation": Status.NUMERICAL_ERROR,
    "Maximum_CpuTime_Exceeded": Status.TIME_LIMIT,
    "Maximum_WallTime_Exceeded": Status.TIME_LIMIT,
    "Not_Enough_Degrees_Of_Freedom": Status.NUMERICAL_ERROR,
    "Invalid_Problem_Definition": Status.NUMERICAL_ERROR,
    "Invalid_Number_Detected": Status.NUMERICAL_ERROR,
    "Unrecoverable_Exception": Status.NUMERICAL_ERROR,
    "NonIpopt_Exception_Thrown": Status.NUMERICAL_ERROR,
    "Insufficient_Memory": Status.NUMERICAL_ERROR,
    "Internal_Error": Status.NUMERICAL_ERROR,
}


def status_from_ipopt(return_status: str) -> Status:
    """Map IPOPT's return status string to a `Status`.

    Parameters
    ----------
    return_status : str
        IPOPT's ``return_status`` (``"Solve_Succeeded"``, ``"Maximum_Iterations_Exceeded"``,
        ...).

    Returns
    -------
    Status

    Raises
    ------
    SolverError
        For a code that is not IPOPT's (``Invalid_Option`` included: `IpoptOptions` validates
        the options it knows, so an invalid one comes from ``extra`` and is a usage error that
        no status describes).
    """
    try:
        return _IPOPT_STATUS[return_status]
    except KeyError:
        raise SolverError("ipopt", return_status, "unknown IPOPT return status") from None
