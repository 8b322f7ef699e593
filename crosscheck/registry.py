"""The solver registry: every method by name, and the protocol a method implements.

This module is light (no solver, no CasADi): the command line lists and validates method
names from it before anything heavy is imported. The method objects themselves are in
`crosscheck.methods` (direct: the transcriptions, SCvx / PTR, LCVX) and
`crosscheck.indirect_methods` (Riccati, shooting, collocation), each imported on its first
lookup; a user's method joins them through `register`, and an installed package's through the
entry-point group ``lander_guidance.methods`` (an entry point names a `Method` object or a
`guidance.direct.TranscriptionMethod` subclass).
"""

from __future__ import annotations

import contextlib
import enum
import importlib
from collections.abc import Iterator
from typing import Any, Protocol, runtime_checkable

from ocp.errors import ProblemDefinitionError

__all__ = [
    "DirectMethod",
    "ENTRY_POINT_GROUP",
    "Kind",
    "METHODS",
    "MIN_INTERVALS",
    "Method",
    "MethodRegistry",
    "Role",
    "kind_of",
    "register",
]

ENTRY_POINT_GROUP = "lander_guidance.methods"
INTERVALS = 100  # the default mesh of a method that has one
# The fewest mesh intervals N of a direct (transcription, LCVX, SCP) solution that can be
# certified: its errors are measured against the same method on N // 2 intervals, and that
# reference needs two at least (a `PoweredDescentProblem` refuses one; one interval is a single
# polynomial piece, nowhere near the range where the 2^-q ratios hold). An odd N is accepted:
# its reference's step is more than twice as long, so the Richardson estimates, taken at ratio
# 2, only overstate its error. Shooting and collocation start from a Hermite-Simpson solve on
# their mesh, so it is theirs too.
MIN_INTERVALS = 4


class Kind(enum.StrEnum):
    """What a problem is to the crosscheck: which indirect method certifies its answers.

    The one vocabulary of "kind": the catalogue's, the command line's and
    `crosscheck.crosscheck_ocp`'s.

    ``LQ``: linear dynamics, quadratic cost: the Riccati sweep, no start needed.
    ``NONLINEAR``: smooth, the control interior or box-projected: collocation from the
    direct trajectory. ``BANG_BANG``: a control entering H affinely, switching between its
    bounds: shooting from the direct costate. ``FREE_TIME``: a free final time: shooting
    likewise. ``MULTI_ARC``: singular or state-constrained arcs: multi-arc shooting on the arc
    structure read off the direct duals. ``MISSION``: a multi-phase problem, each phase shot
    (bang-bang when a control enters H affinely, else free-time). ``CONVEX``: a convex powered
    descent, LCVX against the NLP (`crosscheck.crosscheck_landing`).
    """

    LQ = "lq"
    NONLINEAR = "nonlinear"
    BANG_BANG = "bang-bang"
    FREE_TIME = "free-time"
    MULTI_ARC = "multi-arc"
    MISSION = "mission"
    CONVEX = "convex"


def kind_of(value: Kind | str, field: str = "kind") -> Kind:
    """``value`` as a `Kind`; `ProblemDefinitionError` naming ``field`` otherwise."""
    try:
        return Kind(value)
    except ValueError:
        raise ProblemDefinitionError(field, f"one of {', '.join(Kind)}", value) from None


class Role(enum.Enum):
    """What a method's answer is, for the crosscheck.

    ``DIRECT``: a discretisation whose costate comes from its multipliers (through its own
    dual map), certified by the PMP conditions and compared with an indirect answer.
    ``INDIRECT``: a PMP boundary-value solve whose costate is part of its answer.
    """

    DIRECT = "direct"
    INDIRECT = "indirect"


@runtime_checkable
class Method(Protocol):
    """The protocol every solver family implements (see the module docstring).

    Attributes
    ----------
    name : str
        Its label in results, reports, `METHODS` and ``--method``.
    role : Role
        Direct (costate from multipliers) or indirect (costate in the answer).
    accepts : tuple of type
        The problem types ``solve`` takes.
    min_intervals : int
        The fewest mesh intervals it carries an answer on (1 for a method without a mesh).
    """

    # read-only: a dataclass field or a property satisfies each
    @property
    def name(self) -> str: ...
    @property
    def role(self) -> Role: ...
    @property
    def accepts(self) -> tuple[type, ...]: ...
    @property
    def min_intervals(self) -> int: ...

    def options(self, *, max_iter: int | None = None, tol: float | None = None) -> Any:
        """Its solver options.

        Parameters
        ----------
        max_iter : int, optional
            The iteration bound (IPOPT's ``max_iter``; SCP's subproblems); None: its default.
        tol : float, optional
            The convergence tolerance where the method has one; None: its default.

        Returns
        -------
        object or None
            Its options object (`guidance.direct.IpoptOptions`, `guidance.convex.SCvxOptions`,
            ...), or None for a method without options.
        """
        ...

    def solve(
        self,
        problem: Any,
        *,
        guess: Any = None,
        options: Any = None,
        intervals: int | None = None,
        control: str | None = None,
    ) -> Any:
        """Solve ``problem``; non-convergence is a result with a status, never an exception.

        Parameters
        ----------
        problem : OptimalControlProblem, MultiPhaseProblem or PoweredDescentProblem
            One of the types in ``accepts``.
        guess : Trajectory or result, optional
            Where to start (a method that needs a start and gets none makes its own).
        options : object, optional
            As `options` returns; None: its defaults.
        intervals : int, optional
            The mesh (at least ``min_intervals``); None: its default.
        control : str, optional
            The control representation of a method that has several (``"free"``,
            ``"linear"``); ignored by one that has not.

        Returns
        -------
        SolveResult
            Its result, with ``status``, ``trajectory`` (the last iterate on failure) and
            ``accuracy``.
        """
        ...

    def memory(self, problem: Any, intervals: int | None = None) -> float:
        """The bytes one solve needs (for the memory guard).

        Parameters
        ----------
        problem : object
            As for `solve`.
        intervals : int, optional
            The mesh; None: its default.

        Returns
        -------
        float
            The estimated peak memory [bytes].
        """
        ...


@runtime_checkable
class DirectMethod(Method, Protocol):
    """A method whose costate comes from its multipliers: it owns their meaning.

    `crosscheck.certify`, `recover_costate` and `compare` ask the method that owns a result
    (`crosscheck.methods.method_of`) for these; nothing inspects the result to guess.
    """

    def owns(self, result: Any) -> bool:
        """Whether ``result`` is an answer of this method.

        Parameters
        ----------
        result : object
            Any result.

        Returns
        -------
        bool
            True when this method's dual map applies to it.
        """
        ...

    def costate(
        self, problem: Any, result: Any, *, bang_bang: bool | None = None, pmp: Any = None,
        minimiser: Any = None,
    ) -> Any:  # fmt: skip
        """The costate of ``result`` from its multipliers: the method's dual map.

        Parameters
        ----------
        problem : OptimalControlProblem
            The problem ``result`` solved.
        result : object
            A result this method `owns`.
        bang_bang : bool, optional
            Whether a control switches inside intervals (every order drops to 1); default:
            whether H is affine in some control channel.
        pmp : PMPSystem, optional
            The problem's PMP system (needed when the control set is not a box).
        minimiser : callable, optional
            ``minimiser(t, x, lam, params) -> u``, to build ``pmp`` when it is not given.

        Returns
        -------
        RecoveredCostate
            The solution with its costate (minimisation, ``H = L + p^T f``, ``p = dV/dx``),
            nu, path impulses and accuracy.
        """
        ...

    def coarse(self, problem: Any, result: Any) -> Any:
        """The same method on half the intervals, started from ``result``.

        Parameters
        ----------
        problem : OptimalControlProblem
            The problem ``result`` solved.
        result : object
            A result this method `owns`.

        Returns
        -------
        result or None
            The N/2 solve (None when the mesh cannot be halved).
        """
        ...

    def reference(self, problem: Any, result: Any, pmp: Any) -> Any:
        """The certificate's reference residuals, measured on `coarse`.

        Parameters
        ----------
        problem : OptimalControlProblem
            The problem ``result`` solved.
        result : object
            A result this method `owns`.
        pmp : PMPSystem
            The PMP system the certificate uses.

        Returns
        -------
        crosscheck.certificate.Reference or None
            The N/2 solve's PMP residuals (None if that solve fails).
        """
        ...

    def errors(self, problem: Any, solution: Any, pmp: Any) -> Any:
        """Its measured errors, where it measures them its own way.

        Parameters
        ----------
        problem : OptimalControlProblem
            The problem the solution solves.
        solution : RecoveredCostate
            Its recovered costate (`costate`).
        pmp : PMPSystem or None
            The PMP system of the comparison.

        Returns
        -------
        crosscheck.comparison.SolutionErrors or None
            The errors, or None for the generic N/2 Richardson estimate.
        """
        ...

    def intervals_of(self, result: Any) -> int:
        """The mesh of ``result``.

        Parameters
        ----------
        result : object
            A result this method `owns`.

        Returns
        -------
        int
            Its mesh intervals N.
        """
        ...

    def note(self, result: Any) -> str:
        """What a progress line adds about ``result``.

        Parameters
        ----------
        result : object
            A result of this method.

        Returns
        -------
        str
            E.g. ``", 12 iterations"`` or ``", linear control"``; empty for nothing.
        """
        ...


# Where the wrapper of a transcription class lives, named as the built-in methods are and
# imported on first use likewise: it imports CasADi, and `crosscheck.methods` builds on this
# module (its methods implement the protocols above).
_TRANSCRIPTION = "crosscheck.methods:Transcription"


def _resolve(spec: str) -> Any:
    """The object a ``"module:attribute"`` spec names (importing the module)."""
    module, _, attribute = spec.partition(":")
    return getattr(importlib.import_module(module), attribute)


def transcription_method(method_class: type) -> Any:
    """``crosscheck.methods.Transcription(method_class)``: a
    `guidance.direct.TranscriptionMethod` subclass as a registered `Method`."""
    return _resolve(_TRANSCRIPTION)(method_class)


class MethodRegistry:
    """Methods by name, in registration order: the one table every caller loops over.

    The built-in methods are named with where they live (``"module:attribute"``, as entry
    points are) and imported on first use, so that listing names (``lander solve --help``)
    loads no solver; installed plug-ins (entry points of ``lander_guidance.methods``) are read
    on the first lookup. `register` adds a user's method at run time.
    """

    def __init__(self, builtin: dict[str, str]) -> None:
        self._specs: dict[str, str] = dict(builtin)
        self._methods: dict[str, Any] = {}
        self._plugins_read = False

    def register(self, method: Any, *, replace: bool = False) -> Any:
        """Add ``method`` and return what was registered.

        Parameters
        ----------
        method : Method or type
            An object implementing `Method`, or a `guidance.direct.TranscriptionMethod`
            subclass (wrapped in `crosscheck.methods.Transcription`).
        replace : bool
            Whether it may take the name of a registered method (default: that raises).

        Returns
        -------
        Method
            The registered object.
        """
        if isinstance(method, type):
            # the wrapper of a transcription class imports CasADi: only when one is given
            method = transcription_method(method)
        if not isinstance(method, Method):
            raise ProblemDefinitionError(
                "method", "an object implementing crosscheck.registry.Method", type(method).__name__
            )
        if method.name in self.names() and not replace:
            raise ProblemDefinitionError("method.name", "a name not yet registered", method.name)
        self._specs.pop(method.name, None)
        self._methods[method.name] = method
        return method

    def unregister(self, name: str) -> None:
        """Remove a method.

        Parameters
        ----------
        name : str
            The registered name (a test's or a session's own registration).
        """
        self._read_plugins()
        self._specs.pop(name, None)
        self._methods.pop(name, None)

    @contextlib.contextmanager
    def temporary(self) -> Iterator[MethodRegistry]:
        """A scope whose registrations are undone when it ends (tests, notebooks).

        Yields
        ------
        MethodRegistry
            This registry; what is registered or removed inside is restored on exit.
        """
        saved = (dict(self._specs), dict(self._methods), self._plugins_read)
        try:
            yield self
        finally:
            self._specs, self._methods, self._plugins_read = (
                dict(saved[0]),
                dict(saved[1]),
                saved[2],
            )

    def _read_plugins(self) -> None:
        if self._plugins_read:
            return
        self._plugins_read = True
        # stdlib, lazy: reading installed metadata costs ~35 ms, paid on the first lookup only
        from importlib import metadata

        for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
            if ep.name not in self._methods and ep.name not in self._specs:
                self._specs[ep.name] = ep.value

    def _load(self, name: str) -> Any:
        spec = self._specs.pop(name)
        module, _, attribute = spec.partition(":")
        obj = _resolve(spec)
        if isinstance(obj, type):
            obj = transcription_method(obj)  # as `register`: CasADi only now
        if not isinstance(obj, Method) or obj.name != name:
            raise ProblemDefinitionError(
                f"method {name!r}", f"a Method named {name!r} at {module}:{attribute}", obj
            )
        self._methods[name] = obj
        return obj

    def __getitem__(self, name: str) -> Any:
        if name in self._methods:
            return self._methods[name]
        self._read_plugins()
        if name not in self._specs:
            raise ProblemDefinitionError("method", f"one of {', '.join(self.names())}", name)
        return self._load(name)

    def __contains__(self, name: object) -> bool:
        return name in self.names()

    def __iter__(self) -> Iterator[Any]:
        return iter([self[name] for name in self.names()])

    def names(self, role: Role | None = None) -> tuple[str, ...]:
        """Registered names (of one ``role``: that loads them), built-in ones first."""
        self._read_plugins()
        names = tuple(dict.fromkeys([*self._methods, *self._specs]))
        if role is None:
            return names
        return tuple(n for n in names if self[n].role is role)

    def crosscheckable(self) -> tuple[str, ...]:
        """The direct methods `crosscheck.crosscheck_ocp` certifies: those with a dual map
        (``costate``)."""
        return tuple(m.name for m in self if isinstance(m, DirectMethod))


_BUILTIN = "crosscheck.methods"
_INDIRECT = "crosscheck.indirect_methods"
METHODS = MethodRegistry(
    {
        "trapezoidal": f"{_BUILTIN}:TRAPEZOIDAL",
        "hermite-simpson": f"{_BUILTIN}:HERMITE_SIMPSON",
        "radau": f"{_BUILTIN}:RADAU",
        "multiple-shooting": f"{_BUILTIN}:MULTIPLE_SHOOTING",
        "scvx": f"{_BUILTIN}:SCVX",
        "ptr": f"{_BUILTIN}:PTR",
        "lcvx": f"{_BUILTIN}:LCVX",
        "riccati": f"{_INDIRECT}:RICCATI",
        "shooting": f"{_INDIRECT}:SHOOTING",
        "collocation": f"{_INDIRECT}:COLLOCATION",
        "multi-arc": f"{_INDIRECT}:MULTI_ARC",
    }
)
register = METHODS.register
