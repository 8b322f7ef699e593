"""Wall-time limits: one keyword, ``time_limit`` [s], on every iterative solver.

A solver given ``time_limit=T`` starts a `Deadline` when its solve starts and checks it where
it iterates *and* inside the long inner loops a single iteration can spend unbounded time in
(the right-hand side of an integration, the callbacks of ``solve_bvp``). Reaching it ends the
solve with `ocp.status.Status.TIME_LIMIT` and the last iterate, like any other non-convergence:
never an exception that crosses the public API.
"""

from __future__ import annotations

import math
import numbers
import time

from ocp.errors import ProblemDefinitionError

__all__ = ["Deadline", "TimeLimitReached", "check_time_limit"]


class TimeLimitReached(Exception):
    """Raised *inside* a solver when its `Deadline` has passed (caught by the solver itself)."""


def check_time_limit(name: str, value: object) -> float | None:
    """Validate a ``time_limit`` option: None (no limit) or a finite number > 0 [s].

    Parameters
    ----------
    name : str
        The option's name, for the error (``"options.time_limit"``).
    value : object
        The value given.

    Returns
    -------
    float or None
        The limit in seconds as a float, or None for no limit.

    Raises
    ------
    ProblemDefinitionError
        Naming ``name`` for a bool, a string, a non-finite or a non-positive value.
    """
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ProblemDefinitionError(name, "None or a finite number of seconds > 0", value)
    out = float(value)
    if not (math.isfinite(out) and out > 0):
        raise ProblemDefinitionError(name, "None or a finite number of seconds > 0", value)
    return out


class Deadline:
    """A point in wall-clock time (``time.perf_counter``) after which a solve stops.

    Parameters
    ----------
    limit : float or None
        Seconds from now; None never expires.
    """

    __slots__ = ("limit", "start", "end")

    def __init__(self, limit: float | None) -> None:
        self.limit = limit
        self.start = time.perf_counter()
        self.end = math.inf if limit is None else self.start + limit

    @property
    def expired(self) -> bool:
        return self.end != math.inf and time.perf_counter() >= self.end

    @property
    def remaining(self) -> float:
        """Seconds left (inf without a limit, never negative)."""
        return max(0.0, self.end - time.perf_counter())

    def check(self) -> None:
        """Raise `TimeLimitReached` once the deadline has passed."""
        if self.end != math.inf and time.perf_counter() >= self.end:
            raise TimeLimitReached(f"the time limit of {self.limit:g} s was reached")

    def message(self) -> str:
        """The result detail of a solve stopped by this deadline.

        Returns
        -------
        str
            ``"the time limit of <limit> s was reached"``.
        """
        return f"the time limit of {self.limit:g} s was reached"
