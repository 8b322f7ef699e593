"""What a closed-loop landing returns: its status, its re-plans and the flown trajectory."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from guidance.convex.lcvx.result import LcvxResult
from ocp.trajectory import Trajectory

__all__ = ["ClosedLoopResult", "ClosedLoopStatus", "PlanRecord"]


class ClosedLoopStatus(Enum):
    """Outcome of a closed-loop landing; ``value`` is the message."""

    LANDED = "landed; every re-plan was a minimum-fuel pinpoint landing (P4)"
    LANDED_FALLBACK = (
        "landed after falling back to minimum landing error (P3, then P4 within) or handing "
        "a failed re-plan to the terminal law or descent"
    )
    HARD_LANDING = "reached the ground faster than ClosedLoopOptions.max_touchdown_speed"
    ABORTED = "aborted: neither P4 nor P3 had a solution at a re-plan"
    OUT_OF_PROPELLANT = (
        "the true mass reached the dry mass before touchdown, and the fall from there was not "
        "a soft landing"
    )

    @property
    def success(self) -> bool:
        """True when the vehicle reached the ground under guidance, softly."""
        return self in (ClosedLoopStatus.LANDED, ClosedLoopStatus.LANDED_FALLBACK)


@dataclass(frozen=True)
class PlanRecord:
    """One re-plan of a closed-loop flight.

    Time [s], stage (``P4``, ``P4-within``, ``P3``, ``failed``, then ``terminal`` or
    ``descent``: the terminal law or the descent took over after the failed re-plan),
    horizon [s], predicted fuel [kg] and landing error [m], SOCPs solved and Clarabel time
    [s], and the authority it was planned with:
    ``"margin"`` (the options' margins; the only one without margins) or ``"full"`` (the
    margins released, see `ClosedLoopLanding`).

    Parameters
    ----------
    t : float
        Flight time of the re-plan [s].
    stage : str
        As above.
    horizon : float or None
        The plan's time to go [s].
    fuel : float or None
        Predicted fuel [kg].
    landing_error : float or None
        Predicted landing error [m].
    solves : int
        SOCPs solved.
    solver_time : float
        Clarabel's time [s].
    authority : {"margin", "full"}
        As above.
    """

    t: float
    stage: str
    horizon: float | None
    fuel: float | None
    landing_error: float | None
    solves: int
    solver_time: float
    authority: str = "margin"


@dataclass(frozen=True, kw_only=True, eq=False)
class ClosedLoopResult:
    """A closed-loop landing (SI units).

    Attributes
    ----------
    status : ClosedLoopStatus
    detail : str
        The specific reason (the failing solves' messages for an abort).
    trajectory : Trajectory
        Truth ``x = [r, v, m]`` (7, K) and the true thrust ``u`` (3, K) [N] at the start and end
        of every integration piece (a repeated time marks a command change).
    final_time : float
        Time of the last state [s] (touchdown, plan end, abort or propellant exhaustion).
    landing_error : float
        ``||r(t_f) - q||`` [m] at the last state.
    touchdown_speed : float
        ``||v(t_f)||`` [m/s].
    fuel : float
        True propellant used, ``m(0) - m(t_f)`` [kg].
    plans : tuple of PlanRecord
    socp_solves, solver_time : int, float
        Every SOCP of the run and Clarabel's own time over them [s].
    violations : dict of str -> float
        Largest relative violation of each constraint along the truth trajectory (nominal
        thrust bounds / rho2, glide slope / initial distance, dry mass / m_wet).
    abort_state : ndarray (7,) or None
        The truth state where a flight that did not reach the ground stopped: an abort, the
        dry mass (`ClosedLoopStatus.OUT_OF_PROPELLANT`), a descent still up; None after a
        contact (soft or hard).
    first_plan : LcvxResult or None
        The plan made at t = 0 (its ``fuel`` is the open-loop prediction).
    wall_time : float
        Wall time of the run [s].
    """

    status: ClosedLoopStatus
    detail: str
    trajectory: Trajectory
    final_time: float
    landing_error: float
    touchdown_speed: float
    fuel: float
    plans: tuple[PlanRecord, ...]
    socp_solves: int
    solver_time: float
    violations: dict
    abort_state: np.ndarray | None = None
    first_plan: LcvxResult | None = None
    wall_time: float = 0.0

    @property
    def success(self) -> bool:
        return self.status.success

    @property
    def message(self) -> str:
        return self.status.value + (f": {self.detail}" if self.detail else "")

    @property
    def max_violation(self) -> float:
        return float(max(self.violations.values(), default=0.0))

    @property
    def margin_releases(self) -> int:
        """Number of re-plans that needed the vehicle's full authority (margins released)."""
        return sum(p.authority == "full" for p in self.plans)

    @property
    def fallbacks(self) -> int:
        """Number of re-plans that used P3, plus a hand-over to the terminal law or the descent
        after a failed re-plan."""
        return sum(p.stage in ("P4-within", "P3", "terminal", "descent") for p in self.plans)
