"""The result protocol shared by every method.

Every ``solve_<what>`` returns a ``<What>Result`` that derives from `SolveResult`: a `Status`,
the trajectory (the last iterate when the solve failed, never NaN placeholders), the cost, and
`SolverStats`. Methods add their own fields (gains, multipliers, mesh) in subclasses.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ocp.accuracy import Accuracy
from ocp.errors import SolveFailedError
from ocp.status import Status
from ocp.trajectory import Trajectory

__all__ = ["Accuracy", "SolverStats", "SolveResult"]


@dataclass(frozen=True, kw_only=True)
class SolverStats:
    """What the backend reported.

    Parameters
    ----------
    backend : str
        ``"ipopt"``, ``"clarabel"``, ``"solve_bvp"``, ``"riccati"``, ...
    raw_status : Any
        The backend's own status code or text, unmodified.
    iterations : int or None
    wall_time : float
        Wall time of the solve call [s] (excluding the build).
    solver_time : float or None
        The backend's own reported solve time [s], where it reports one.
    build_time : float or None
        Time spent building the transcription / canonicalising [s].
    extra : dict
        Anything else (fallbacks tried, number of SOCPs solved, residuals, ...).
    """

    backend: str
    raw_status: Any = None
    iterations: int | None = None
    wall_time: float = 0.0
    solver_time: float | None = None
    build_time: float | None = None
    extra: dict = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True, eq=False)
class SolveResult:
    """Outcome of one solve.

    ``success`` and ``message`` derive from ``status``; ``detail`` adds the specific reason.
    On failure ``trajectory`` is the last iterate (or None when the method never produced one).
    ``accuracy`` says what the answer means (orders, mesh step, solver tolerance, an error
    estimate); every method sets it.

    Parameters
    ----------
    problem_name : str
        The solved problem's ``name``.
    method : str
        The method's name (``"hermite-simpson"``, ``"single-shooting"``, ``"lcvx"``, ...).
    status : Status
        How the solve ended.
    trajectory : Trajectory or None
        The solution, ``x.shape == (n_x, N)``, time on the last axis, in SI units; a costate
        when the method gives one (minimisation, ``H = L + p^T f``, ``p = dV/dx``).
    cost : float or None
        The objective's value (None when the method produced no iterate).
    stats : SolverStats
        What the backend reported.
    detail : str
        The specific reason behind ``status``.
    accuracy : Accuracy or None
        Orders, step, tolerance and error estimate (the certificate's tolerances).

    Attributes
    ----------
    derived : dict
        Solves made *from* this answer, kept with it so that each is made once: the
        crosscheck's reference on half the mesh (``"coarse"``, `crosscheck.measure`). Not part
        of the answer: not compared, not shown, not pickled, and empty in a
        `dataclasses.replace` copy (a changed answer measures its own).
    """

    problem_name: str
    method: str
    status: Status
    trajectory: Trajectory | None
    cost: float | None
    stats: SolverStats
    detail: str = ""
    accuracy: Accuracy | None = None
    derived: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __getstate__(self) -> dict[str, Any]:
        # what was derived from the answer (a second solve) is not part of it: not pickled
        return {**self.__dict__, "derived": {}}

    @property
    def success(self) -> bool:
        return self.status.success

    @property
    def message(self) -> str:
        return self.status.value + (f": {self.detail}" if self.detail else "")

    def raise_if_failed(self) -> SolveResult:
        """Return ``self`` on success, else raise `SolveFailedError` carrying this result.

        Returns
        -------
        SolveResult
            This result, unchanged (so calls chain: ``solve(...).raise_if_failed()``).

        Raises
        ------
        SolveFailedError
            When ``success`` is False.
        """
        if not self.success:
            raise SolveFailedError(self)
        return self
