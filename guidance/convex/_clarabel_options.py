"""Clarabel's settings as the convex methods take them (no CVXPY import).

`ClarabelOptions` lives apart from the SOCP builders so that the result types that carry it
(`guidance.convex.ScpResult`, `LcvxResult`) can be imported, type-checked and dispatched on
without loading CVXPY: `crosscheck` registers their costate maps by type at import time.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ocp.errors import ProblemDefinitionError
from ocp.limits import check_time_limit

__all__ = ["ClarabelOptions"]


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
