"""The error hierarchy of lander-guidance.

Bad input is an exception raised before any solve; not converging is *data* (a result with a
failure status), never an exception. The only exceptions a solve itself raises are
`SolverError` (a backend failure we cannot interpret) and, on request,
`SolveFailedError` from ``result.raise_if_failed()``.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "LanderGuidanceError",
    "ProblemDefinitionError",
    "SolverError",
    "SolveFailedError",
]


class LanderGuidanceError(Exception):
    """Base class of every exception this library raises on purpose."""


class ProblemDefinitionError(LanderGuidanceError, ValueError):
    """A problem, model or method was given an invalid value.

    The message names the field, what was expected and what was received, so that a user can
    fix the call without reading the source.

    Parameters
    ----------
    field : str
        Name of the offending argument (dotted for nested data, e.g. ``"final_time.bounds"``).
    expected : str
        What a valid value looks like.
    received : Any
        The value that was given (shown with ``repr``; long arrays are abbreviated).
    """

    def __init__(self, field: str, expected: str, received: Any) -> None:
        self.field = field
        self.expected = expected
        self.received = received
        text = repr(received)
        if len(text) > 200:
            text = text[:197] + "..."
        super().__init__(f"{field}: expected {expected}, received {text}")

    def __reduce__(self):
        # Sent between processes (a worker of `lander crosscheck --jobs`) by its arguments:
        # Exception's default rebuilds from the message alone, which this __init__ refuses.
        return (type(self), (self.field, self.expected, _picklable(self.received)))


class SolverError(LanderGuidanceError, RuntimeError):
    """A backend failed in a way that cannot be mapped to a `Status`.

    Parameters
    ----------
    backend : str
        The backend's name (``"ipopt"``, ``"clarabel"``, ``"solve_bvp"``, ...).
    raw_status : Any
        The backend's own status or exception text.
    detail : str
        What was being done, appended to the message (default none).
    """

    def __init__(self, backend: str, raw_status: Any, detail: str = "") -> None:
        self.backend = backend
        self.raw_status = raw_status
        msg = f"{backend} failed with raw status {raw_status!r}"
        self.detail = detail
        super().__init__(msg + (f": {detail}" if detail else ""))

    def __reduce__(self):
        return (type(self), (self.backend, _picklable(self.raw_status), self.detail))


class _Shown:
    """Stands in for a value that cannot be pickled: its repr, unchanged."""

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text


def _picklable(value: Any) -> Any:
    import pickle

    try:
        pickle.dumps(value)
    except Exception:  # any reason (a lambda, a live solver): the repr the message showed
        return _Shown(repr(value))
    return value


class SolveFailedError(LanderGuidanceError, RuntimeError):
    """Raised by ``result.raise_if_failed()`` when the result is not a success.

    The failed result (with its last iterate) is attached as ``.result``.

    Parameters
    ----------
    result : SolveResult
        The failed result; the message names its ``method``, ``problem_name`` and ``message``.
    """

    def __init__(self, result: Any) -> None:
        self.result = result
        super().__init__(
            f"{getattr(result, 'method', 'solve')} on {getattr(result, 'problem_name', '?')}: "
            f"{result.message}"
        )
