"""The built-in direct methods as objects that own what their answers mean.

Each implements `crosscheck.registry.Method` (what it is, how it is run, its memory) and, being
direct, `crosscheck.registry.DirectMethod`: its dual-to-costate map (``costate``), its coarse
reference solve (``coarse``, ``reference``) and its measured errors (``errors``). These are
cvxpy's ``apply`` / ``invert`` pair for a discretisation: the method that built the discrete
problem inverts it. `Transcription` wraps any `guidance.direct.TranscriptionMethod` subclass,
a user's included; `SuccessiveConvexification` is SCvx / PTR; `Lcvx` is the convex landing.

`method_of(result)` is the typed inverse: the registered direct method that owns a result (by
the result's type, and for a transcription by its `TranscriptionMethod`), which
`crosscheck.certify`, `recover_costate` and `compare` ask for the costate of a direct answer.
Costate convention of every map: minimisation, ``H = L + p^T f``, ``p = dV/dx``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

from crosscheck._owner import method_of
from crosscheck.measure import coarse_transcription
from crosscheck.registry import INTERVALS, MIN_INTERVALS, Role
from guidance.convex._clarabel import ClarabelOptions
from guidance.convex.scp.result import PTROptions, ScpResult, SCvxOptions
from guidance.direct import (
    DirectMultipleShooting,
    DirectResult,
    HermiteSimpson,
    IpoptOptions,
    Radau,
    TranscriptionMethod,
    Trapezoidal,
    solve_direct,
)
from ocp.errors import ProblemDefinitionError
from ocp.landing import PoweredDescentProblem
from ocp.problem import MultiPhaseProblem, OptimalControlProblem

if TYPE_CHECKING:
    from crosscheck.comparison import SolutionErrors
    from crosscheck.costate import RecoveredCostate
    from indirect.pmp import PMPSystem

__all__ = [
    "HERMITE_SIMPSON",
    "LCVX",
    "Lcvx",
    "MULTIPLE_SHOOTING",
    "PTR",
    "RADAU",
    "SCVX",
    "SuccessiveConvexification",
    "TRAPEZOIDAL",
    "Transcription",
    "method_of",
    "problem_size",
]

GIB = 1024.0**3
# a free final time is scanned across its bounds first (`SCvxOptions.tf_scan`: J*(tf) has two
# branches on the platform landing); the scan's solves count as iterations
SCP_TF_SCAN = 6
SCP_MAX_ITERATIONS = 200


def problem_size(problem: Any) -> tuple[int, int, int]:
    """(phases, n_x, n_u) of a problem of any supported type (the largest phase's sizes)."""
    if isinstance(problem, PoweredDescentProblem):
        return 1, 7, 3
    phases = problem.phases if isinstance(problem, MultiPhaseProblem) else (problem,)
    return len(phases), max(p.n_x for p in phases), max(p.n_u for p in phases)


def _bytes(per_interval: float, intervals: int, n_x: int, n_u: int) -> float:
    """Peak bytes of a mesh: ``per_interval`` bytes per interval per (n_x + n_u)^2, + 0.2 GiB.

    The Hermite-Simpson constant is measured on the Mars landing OCP (7 states, 3 controls):
    IPOPT peaked at 418 kB per interval at N = 2000 and 429 kB at N = 500, ~4.2 kB per
    interval per (n_x + n_u)^2 (peak ``ru_maxrss`` of ``solve_direct(mars_min_fuel().to_ocp(60),
    HermiteSimpson(N), IpoptOptions(max_iter=5))``); the others are scaled by their variables
    per interval.
    """
    return per_interval * float(intervals) * float(n_x + n_u) ** 2 + 0.2 * GIB


def _mesh(intervals: int | None, method: Any) -> int:
    n = INTERVALS if intervals is None else intervals
    if isinstance(n, bool) or not isinstance(n, int) or n < method.min_intervals:
        raise ProblemDefinitionError(
            "intervals", f"an integer >= {method.min_intervals} for {method.name}", intervals
        )
    return n


def _as_ocp(problem: Any, guess: Any):
    """``(problem, guess, None)`` as given, except a convex landing: the OCP at LCVX's tf with
    LCVX's trajectory as the start, or ``(None, None, the failed LCVX result)``."""
    if not isinstance(problem, PoweredDescentProblem):
        return problem, guess, None
    # lazy: CVXPY, only when a convex landing is solved
    from guidance.convex.lcvx.solver import solve_lcvx

    convex = solve_lcvx(problem)
    if not convex.success:
        return None, None, convex
    return problem.to_ocp(convex.final_time), convex.trajectory, None


# -- direct methods ---------------------------------------------------------------------------
class _DualMapMethod:
    """The defaults of a `crosscheck.registry.DirectMethod` (no errors of its own, no note).

    The maps themselves are the crosscheck's (they need the PMP system): each method imports
    its map where it is called, so that solving with a method (``lander solve``) does not load
    the certificate's modules and SciPy's statistics and splines (0.4 s); the maps ask
    `crosscheck._owner.method_of`, not this module, for a result's method, so the imports
    point one way.
    """

    role = Role.DIRECT

    def errors(
        self, problem: OptimalControlProblem, solution: RecoveredCostate, pmp: PMPSystem | None
    ) -> SolutionErrors | None:
        """Its measured errors, or None for the generic N/2 Richardson estimate of
        `crosscheck.comparison.solution_errors`."""
        return None

    def note(self, result: Any) -> str:
        """What a progress line adds about ``result`` beyond status, cost and time."""
        return ""

    def memory(self, problem: Any, intervals: int | None = None) -> float:
        """Peak bytes of one solve: `_bytes` of its ``bytes_per_interval`` over every phase."""
        phases, n_x, n_u = problem_size(problem)
        n = INTERVALS if intervals is None else intervals
        return _bytes(self.bytes_per_interval, n * phases, n_x, n_u)  # type: ignore[attr-defined]


@dataclass(frozen=True)
class Transcription(_DualMapMethod):
    """A `guidance.direct.TranscriptionMethod` class as a `Method` (IPOPT through CasADi).

    Parameters
    ----------
    method_class : type of TranscriptionMethod
        The transcription (built-in or a user's subclass); ``method_class(intervals=N)`` must build
        one, and its class constant ``name`` names the method.
    bytes_per_interval : float
        Peak memory per mesh interval per (n_x + n_u)^2 (`_bytes`; default Radau's, the
        largest measured, for a user's transcription).
    settings : dict
        Further fields of ``method_class`` (e.g. Radau's ``degree``).
    """

    method_class: type[TranscriptionMethod]
    bytes_per_interval: float = 6500.0
    settings: dict = field(default_factory=dict)
    accepts: tuple[type, ...] = (OptimalControlProblem, MultiPhaseProblem, PoweredDescentProblem)
    min_intervals: int = MIN_INTERVALS  # its N/2 reference must exist

    def __post_init__(self) -> None:
        if not (
            isinstance(self.method_class, type)
            and issubclass(self.method_class, TranscriptionMethod)
        ):
            raise ProblemDefinitionError(
                "method_class", "a TranscriptionMethod subclass", self.method_class
            )
        if not self.method_class.name:
            raise ProblemDefinitionError(
                f"{self.method_class.__name__}.name", "a non-empty name", ""
            )

    @property
    def name(self) -> str:
        return self.method_class.name

    def transcription(self, intervals: int | None = None, control: str | None = None):
        """The `TranscriptionMethod` on ``intervals`` with the ``control`` representation
        (ignored by a transcription that has no ``control`` field)."""
        method = self.method_class(intervals=_mesh(intervals, self), **self.settings)  # type: ignore[call-arg]
        if control is not None and "control" in getattr(method, "__dataclass_fields__", {}):
            method = replace(method, control=control)  # type: ignore[type-var]
        return method

    def options(self, *, max_iter: int | None = None, tol: float | None = None) -> IpoptOptions:
        given: dict[str, Any] = {"max_iter": max_iter, "tol": tol}
        return IpoptOptions(**{k: v for k, v in given.items() if v is not None})

    def solve(self, problem, *, guess=None, options=None, intervals=None, control=None):
        """`guidance.direct.solve_direct` with this transcription; a convex landing is solved
        as an OCP at LCVX's tf from LCVX's trajectory (its failed LCVX result otherwise)."""
        method = self.transcription(intervals, control)
        problem, guess, failed = _as_ocp(problem, guess)
        if failed is not None:
            return failed
        return solve_direct(problem, method, guess=guess, options=options)

    def owns(self, result) -> bool:
        return isinstance(result, DirectResult) and isinstance(
            getattr(result.transcription, "method", None), self.method_class
        )

    def costate(self, problem, result, *, bang_bang=None, pmp=None, minimiser=None):
        # lazy: the certificate's stack (SciPy stats, splines), not for `lander solve`
        from crosscheck.costate import transcription_costate

        return transcription_costate(
            problem, result, bang_bang=bang_bang, pmp=pmp, minimiser=minimiser
        )

    def coarse(self, problem, result):
        return coarse_transcription(problem, result)

    def reference(self, problem, result, pmp):
        # lazy: the certificate's stack, only when a result is certified
        from crosscheck.certificate import transcription_reference

        return transcription_reference(problem, result, pmp)

    def intervals_of(self, result) -> int:
        return int(result.transcription.method.intervals)

    def note(self, result) -> str:
        # a convex landing's failed LCVX start has no transcription
        method = getattr(getattr(result, "transcription", None), "method", None)
        control = getattr(method, "control", "free")
        return "" if control == "free" else f", {control} control"


@dataclass(frozen=True)
class SuccessiveConvexification(_DualMapMethod):
    """SCvx or PTR (`guidance.convex.SuccessiveConvexification`, FOH) as a `Method`.

    Parameters
    ----------
    algorithm : {"scvx", "ptr"}
        Which trust-region scheme (`SCvxOptions` or `PTROptions`).
    """

    algorithm: str
    accepts: tuple[type, ...] = (OptimalControlProblem, PoweredDescentProblem)
    min_intervals: int = MIN_INTERVALS
    # charged like the Hermite-Simpson NLP of the same mesh (not measured on its own)
    bytes_per_interval: float = 4200.0

    def __post_init__(self) -> None:
        if self.algorithm not in ("scvx", "ptr"):
            raise ProblemDefinitionError("algorithm", "'scvx' or 'ptr'", self.algorithm)

    @property
    def name(self) -> str:
        return self.algorithm

    def options(self, *, max_iter: int | None = None, tol: float | None = None):
        """`SCvxOptions` / `PTROptions` on the default mesh: a free tf scanned first
        (``tf_scan``), at most ``max_iter`` subproblems (default 200). ``tol`` is IPOPT's and
        does not apply: the subproblems are solved by Clarabel to its own tolerances."""
        if max_iter == 0:
            raise ProblemDefinitionError("max_iter", f"K >= 1 for {self.algorithm}", max_iter)
        cls = SCvxOptions if self.algorithm == "scvx" else PTROptions
        limit = SCP_MAX_ITERATIONS if max_iter is None else max_iter
        return cls(intervals=INTERVALS, tf_scan=SCP_TF_SCAN, max_iterations=limit)

    def solve(self, problem, *, guess=None, options=None, intervals=None, control=None):
        """From ``guess`` or the straight line (`guidance.convex.straight_line_guess`); a
        convex landing at LCVX's tf from LCVX's trajectory. ``control`` is FOH, its own."""
        # lazy: CVXPY, only when successive convexification runs
        from guidance.convex.scp.solver import SuccessiveConvexification as Solver

        options = self.options() if options is None else options
        if intervals is not None:
            options = replace(options, intervals=_mesh(intervals, self))
        problem, guess, failed = _as_ocp(problem, guess)
        if failed is not None:
            return failed
        return Solver(problem, options=options).solve(guess)

    def owns(self, result) -> bool:
        return isinstance(result, ScpResult) and result.algorithm == self.algorithm

    def costate(self, problem, result, *, bang_bang=None, pmp=None, minimiser=None):
        # lazy: the certificate's stack (SciPy stats, splines), not for `lander solve`
        from crosscheck.scp import scp_costate

        return scp_costate(problem, result, bang_bang=bang_bang, pmp=pmp, minimiser=minimiser)

    def coarse(self, problem, result):
        from crosscheck.scp import coarse_scp  # lazy: as `costate`

        return coarse_scp(problem, result)

    def reference(self, problem, result, pmp):
        from crosscheck.scp import scp_reference  # lazy: as `costate`

        return scp_reference(problem, result, pmp)

    def errors(self, problem, solution, pmp):
        from crosscheck.scp import scp_errors  # lazy: as `costate`

        return scp_errors(problem, solution, pmp)

    def intervals_of(self, result) -> int:
        return int(result.options.intervals)

    def note(self, result) -> str:
        return f", {result.stats.iterations} iterations"


@dataclass(frozen=True)
class Lcvx:
    """Acikmese-Ploen lossless convexification (`guidance.convex.solve_lcvx`) as a `Method`.

    Its SOCP costate map is `crosscheck.socp_costate`; `crosscheck.crosscheck_landing`
    certifies it on its own finer mesh (LCVX is first order).
    """

    name: str = "lcvx"
    role: Role = Role.DIRECT
    accepts: tuple[type, ...] = (PoweredDescentProblem,)
    min_intervals: int = MIN_INTERVALS
    # charged like a trapezoidal NLP of the log-mass problem (7 states, thrust and slack)
    bytes_per_interval: float = 2500.0

    def options(self, *, max_iter: int | None = None, tol: float | None = None):
        """`guidance.convex.ClarabelOptions` (``tol`` sets its gap and feasibility tolerances)."""
        given: dict[str, Any] = {} if max_iter is None else {"max_iter": max_iter}
        if tol is not None:
            given.update(tol_gap_abs=tol, tol_gap_rel=tol, tol_feas=tol)
        return ClarabelOptions(**given)

    def solve(self, problem, *, guess=None, options=None, intervals=None, control=None):
        """`guidance.convex.solve_lcvx` on ``intervals`` (default: the problem's own mesh)."""
        from guidance.convex.lcvx.solver import solve_lcvx  # lazy: CVXPY, only when LCVX runs

        if intervals is not None:
            problem = replace(problem, intervals=_mesh(intervals, self))
        return solve_lcvx(problem) if options is None else solve_lcvx(problem, options=options)

    def memory(self, problem, intervals=None) -> float:
        n = problem.intervals if intervals is None else intervals
        return _bytes(self.bytes_per_interval, n, 7, 4)


TRAPEZOIDAL = Transcription(Trapezoidal, bytes_per_interval=2500.0)
HERMITE_SIMPSON = Transcription(HermiteSimpson, bytes_per_interval=4200.0)
RADAU = Transcription(Radau, bytes_per_interval=6500.0)
MULTIPLE_SHOOTING = Transcription(DirectMultipleShooting, bytes_per_interval=6500.0)
SCVX = SuccessiveConvexification("scvx")
PTR = SuccessiveConvexification("ptr")
LCVX = Lcvx()
