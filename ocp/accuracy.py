"""What an answer means: the accuracy record every solver result carries.

A method sets it when it returns; the certificate and the comparison read it, so nothing
downstream guesses a method's order from its name.

Orders are the rates at which the solution converges on a smooth problem as the mesh step h
goes to zero (``error = O(h^order)``); ``inf`` marks a solution that is exact up to
``solver_tolerance`` (an adaptive integration of the extremal, a Riccati sweep).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from ocp.errors import ProblemDefinitionError

__all__ = ["Accuracy"]


@dataclass(frozen=True, kw_only=True)
class Accuracy:
    """The accuracy of one solution.

    Parameters
    ----------
    method : str
        The method that produced it (``"hermite-simpson"``, ``"shooting"``, ...).
    state_order, costate_order, control_order : float
        Convergence orders of the states, the costate and the controls at the points where the
        solution reports them (``inf``: exact up to ``solver_tolerance``). For a direct method
        these are the class constants of its transcription.
    step : float
        Largest mesh step [s] (0 for an adaptive method, whose step the integrator chooses).
    solver_tolerance : float
        The solver's own relative tolerance (IPOPT ``tol``, the integrator's ``rtol``,
        solve_bvp's residual tolerance, Clarabel's gap tolerance).
    error_estimate : float or None
        A measured relative error of the solution where the method has one (solve_bvp's largest
        RMS collocation residual, a coarse/fine difference), else None.
    error_source : str
        Where ``error_estimate`` comes from, in words.
    """

    method: str
    state_order: float
    costate_order: float
    control_order: float
    step: float
    solver_tolerance: float
    error_estimate: float | None = None
    error_source: str = ""

    def __post_init__(self) -> None:
        for name in ("state_order", "costate_order", "control_order"):
            v = float(getattr(self, name))
            if not v > 0:
                raise ProblemDefinitionError(f"Accuracy.{name}", "a positive order", v)
            object.__setattr__(self, name, v)
        for name in ("step", "solver_tolerance"):
            v = float(getattr(self, name))
            if not (v >= 0 and math.isfinite(v)):
                raise ProblemDefinitionError(f"Accuracy.{name}", "a finite number >= 0", v)
            object.__setattr__(self, name, v)

    @property
    def adaptive(self) -> bool:
        """True when the solution is exact up to ``solver_tolerance`` (every order infinite)."""
        return all(
            math.isinf(q) for q in (self.state_order, self.costate_order, self.control_order)
        )

    def as_dict(self) -> dict:
        """The fields by name, for JSON output.

        Returns
        -------
        dict
            ``{field: value}`` of every field (``error_estimate`` None when unmeasured).
        """
        return {k: (None if v is None else v) for k, v in asdict(self).items()}
