"""The indirect shooting methods and their solver options (the problem-independent settings).

`SingleShooting` and `IndirectMultipleShooting` carry only the discretisation (the number of
shooting segments); `ShootingOptions` carries the Newton and integration tolerances, the
homotopy and the time limit, and is passed as ``options=`` to `indirect.solve_shooting`,
`indirect.ShootingSolver` and `indirect.solve_mission`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ocp.errors import ProblemDefinitionError
from ocp.limits import check_time_limit

__all__ = ["ShootingOptions", "SingleShooting", "IndirectMultipleShooting"]

_INTEGRATORS = ("DOP853", "RK45", "Radau", "LSODA", "BDF", "cvodes")


@dataclass(frozen=True, kw_only=True)
class ShootingOptions:
    """Options shared by the shooting methods (typos fail at construction).

    Parameters
    ----------
    tolerance : float
        Convergence test on the shooting residual, ``||r||_inf <= tolerance``.
    max_iterations : int
        Limit on Newton steps per start (and per homotopy stage, at most 30 there).
    integrator : str
        `scipy.integrate.solve_ivp` method, or ``"cvodes"``: CasADi's CVODES (compiled) for
        every propagation without switching events (smooth or smoothed laws, the homotopy
        stages), DOP853 where switching events must be located and for the returned
        trajectory. Caveat: on a problem without bang-bang channels the whole Newton
        iteration then runs on CVODES while the returned trajectory is re-integrated by
        DOP853, so H(tf) and the terminal residual evaluated on that trajectory agree with
        ``residual`` only to the CVODES global error (~1e-7 at rtol = 1e-10 on Part III-B).
    rtol, atol : float
        Integration tolerances (on states, costates and sensitivities).
    max_switches : int
        Switching events allowed per propagation before it is declared chattering.
    smoothing : float
        eps > 0 replaces bang-bang channels by ``mid - half tanh(S / eps)`` (homotopy).
    costate_scale : float
        Standard deviation of the normal draws of lam(0) in random starts.
    path_tolerance : float
        A path constraint counts as violated when ``max g > path_tolerance``.
    samples : int
        Uniform samples of the returned trajectory (switching times are added).
    stall_iterations : int
        Abandon a start whose residual has not halved over this many Newton steps (0: never).
        Saves time on hopeless starts; too small a value gives up on starts that need a long
        globalisation phase.
    homotopy : tuple of float
        Decreasing smoothing parameters eps_1 > eps_2 > ... > 0 [units of the switching
        function]: each start is first solved with the smoothed law ``tanh(S / eps_k)`` for
        every k in turn, each stage warm-starting the next, and finally with the exact law
        (or with ``smoothing`` if that is > 0). The smoothed residual has non-zero
        sensitivities where the exact one has none (no switch inside [0, tf]), which is
        what lets a random start find the switching structure.
    time_limit : float or None
        Wall-time limit of one `ShootingSolver.solve` call [s] (None: no limit), checked
        between Newton steps and inside every integration (the right-hand side of
        ``solve_ivp``). Reaching it returns `Status.TIME_LIMIT` with the best iterate so far;
        no new start is begun after it, and sampling the returned iterate is allowed a
        further 5 % of the limit (a partial trajectory if that is not enough).
    """

    tolerance: float = 1e-8
    max_iterations: int = 200
    integrator: str = "DOP853"
    rtol: float = 1e-10
    atol: float = 1e-10
    max_switches: int = 50
    smoothing: float = 0.0
    costate_scale: float = 1.0
    path_tolerance: float = 1e-6
    samples: int = 401
    stall_iterations: int = 0
    homotopy: tuple[float, ...] = ()
    time_limit: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "time_limit", check_time_limit("options.time_limit", self.time_limit)
        )
        if not isinstance(self.integrator, str):
            raise ProblemDefinitionError(
                "options.integrator", f"one of {', '.join(_INTEGRATORS)}", self.integrator
            )
        for name in ("tolerance", "rtol", "atol", "costate_scale", "path_tolerance"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (
                isinstance(value, (int, float)) and np.isfinite(value) and value > 0
            ):
                raise ProblemDefinitionError(f"options.{name}", "a finite number > 0", value)
        if (
            isinstance(self.smoothing, bool)
            or not isinstance(self.smoothing, (int, float))
            or not (np.isfinite(self.smoothing) and self.smoothing >= 0)
        ):
            raise ProblemDefinitionError("options.smoothing", "a finite eps >= 0", self.smoothing)
        for name, low in (
            ("max_iterations", 1),
            ("max_switches", 0),
            ("samples", 2),
            ("stall_iterations", 0),
        ):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < low:
                raise ProblemDefinitionError(f"options.{name}", f"an integer >= {low}", value)
        try:
            if isinstance(self.homotopy, (str, bytes)) or any(
                isinstance(e, (bool, str, complex)) for e in self.homotopy
            ):
                raise TypeError
            hom = tuple(float(e) for e in self.homotopy)
        except (TypeError, ValueError):
            raise ProblemDefinitionError(
                "options.homotopy", "a tuple of decreasing eps > 0", self.homotopy
            ) from None
        if any(not (np.isfinite(e) and e > 0) for e in hom) or any(
            b >= a for a, b in zip(hom, hom[1:])
        ):
            raise ProblemDefinitionError(
                "options.homotopy", "a tuple of decreasing eps > 0", self.homotopy
            )
        if hom and self.smoothing > 0 and hom[-1] <= self.smoothing:
            raise ProblemDefinitionError(
                "options.homotopy", f"values above smoothing = {self.smoothing}", self.homotopy
            )
        object.__setattr__(self, "homotopy", hom)
        if self.integrator not in _INTEGRATORS:
            raise ProblemDefinitionError(
                "options.integrator", f"one of {', '.join(_INTEGRATORS)}", self.integrator
            )


@dataclass(frozen=True, kw_only=True)
class SingleShooting:
    """Indirect single shooting: unknowns ``[lam(0); nu; tf]`` (one segment, no parameter)."""

    @property
    def name(self) -> str:
        """The method's label in results and reports."""
        return "single-shooting"

    @property
    def segments(self) -> int:
        """Shooting segments of ``[0, tf]``: one."""
        return 1


@dataclass(frozen=True, kw_only=True)
class IndirectMultipleShooting:
    """Indirect multiple shooting on ``segments`` equal intervals of ``[0, tf]``.

    Unknowns ``[lam(0); z_1..z_{K-1}; nu; tf]``; residuals are the continuity defects
    ``z(t_k^-) - z_k`` and the transversality residual. Better conditioned than single
    shooting on long or unstable horizons (the canonical system of an LQ problem is
    exponentially dichotomous). Not to be confused with the direct transcription
    `guidance.direct.DirectMultipleShooting`, which discretises the controls.

    Parameters
    ----------
    segments : int, default 4
        K >= 2 equal shooting segments.
    """

    segments: int = 4

    def __post_init__(self) -> None:
        if not isinstance(self.segments, int) or isinstance(self.segments, bool):
            raise ProblemDefinitionError("segments", "an integer >= 2", self.segments)
        if self.segments < 2:
            raise ProblemDefinitionError("segments", "an integer >= 2", self.segments)

    @property
    def name(self) -> str:
        """The method's label in results and reports."""
        return f"multiple-shooting({self.segments})"


#: Either shooting method (what `solve_shooting` and `solve_mission` accept as ``method``).
ShootingMethod = SingleShooting | IndirectMultipleShooting
