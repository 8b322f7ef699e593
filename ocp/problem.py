"""The problem vocabulary: what an optimal control problem *is*, never how it is solved.

An `OptimalControlProblem` holds CasADi expressions in its own symbols (state, control, and
optionally time and parameters) plus numeric data (initial state, bounds, final time). Every
numeric form a solver needs (f, L, phi, h, g as CasADi Functions with the fixed signature
``(t, x, u, p)``) is derived from those expressions in `ProblemFunctions`.

Problem statement (minimisation)::

    J = phi(tf, x(tf)) + integral_0^tf L(t, x, u) dt
    dx/dt = f(t, x, u),  x(0) = x0
    h(tf, x(tf)) = 0                       (terminal manifold, or a target state)
    u_lower <= u <= u_upper                (control box)
    g(t, x, u) <= 0                        (path constraints)
    tf fixed, or free in [tf_lo, tf_hi]
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from functools import cached_property
from typing import Any, TypeAlias

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ocp import _expressions as _exprs
from ocp import _pickling
from ocp._validate import integer, labels, real, real_array, text
from ocp.errors import ProblemDefinitionError

__all__ = [
    "FixedTime",
    "FreeTime",
    "TargetState",
    "TerminalManifold",
    "OptimalControlProblem",
    "MultiPhaseProblem",
    "ProblemFunctions",
    "QuadraticWeights",
]

#: A CasADi symbolic matrix (casadi ships no type information: Any to the type checker).
Symbolic: TypeAlias = "ca.SX | ca.MX"


def _finite_float(name: str, value) -> float:
    return real(name, value, "a finite real number")


@dataclass(frozen=True)
class FixedTime:
    """A fixed final time ``tf`` [s] (> 0).

    Parameters
    ----------
    tf : float
        The final time [s], finite and positive.
    """

    tf: float

    def __post_init__(self) -> None:
        tf = real("final_time.tf", self.tf, "a finite number of seconds > 0")
        if tf <= 0:
            raise ProblemDefinitionError("final_time.tf", "tf > 0 [s]", self.tf)
        object.__setattr__(self, "tf", tf)

    @property
    def guess(self) -> float:
        return self.tf

    @property
    def bounds(self) -> tuple[float, float]:
        return (self.tf, self.tf)

    @property
    def is_free(self) -> bool:
        return False


@dataclass(frozen=True, kw_only=True)
class FreeTime:
    """A free final time, always bounded: ``0 < lo <= guess <= hi`` [s].

    Parameters
    ----------
    guess : float
        The first estimate of tf [s] (every solver starts from it).
    bounds : tuple of float
        ``(lo, hi)`` [s], required (a free final time is never unbounded).
    """

    guess: float
    # required; None (the default) raises a ProblemDefinitionError that names it
    bounds: tuple[float, float] = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if self.bounds is None:
            raise ProblemDefinitionError(
                "final_time.bounds", "bounds (lo, hi) for a free final time", None
            )
        if not isinstance(self.bounds, (tuple, list, np.ndarray)) or len(self.bounds) != 2:
            raise ProblemDefinitionError("final_time.bounds", "a pair (lo, hi) [s]", self.bounds)
        lo, hi = self.bounds
        lo = real("final_time.bounds", lo, "a pair of finite numbers (lo, hi) [s]")
        hi = real("final_time.bounds", hi, "a pair of finite numbers (lo, hi) [s]")
        guess = _finite_float("final_time.guess", self.guess)
        if lo <= 0:
            raise ProblemDefinitionError("final_time.bounds", "lo > 0 [s]", self.bounds)
        if lo > hi:
            raise ProblemDefinitionError("final_time.bounds", "lo <= hi", self.bounds)
        if not lo <= guess <= hi:
            raise ProblemDefinitionError("final_time.guess", f"a value in [{lo}, {hi}]", self.guess)
        object.__setattr__(self, "bounds", (lo, hi))
        object.__setattr__(self, "guess", guess)

    @property
    def is_free(self) -> bool:
        return True


@dataclass(frozen=True, kw_only=True)
class TargetState:
    """Terminal target ``x_i(tf) = value_i`` for the listed state indices (others free).

    Parameters
    ----------
    indices : tuple of int
        Distinct state indices, at least one.
    values : tuple of float
        One target per index, in the state's units.
    """

    indices: tuple[int, ...]
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        what = "a tuple of distinct state indices (integers >= 0)"
        if isinstance(self.indices, (str, bytes)) or not isinstance(
            self.indices, (tuple, list, np.ndarray)
        ):
            raise ProblemDefinitionError("terminal.indices", what, self.indices)
        idx = tuple(integer("terminal.indices", i, 0, what) for i in self.indices)
        if not idx:
            raise ProblemDefinitionError("terminal.indices", what, self.indices)
        vals = tuple(float(v) for v in real_array("terminal.values", self.values))
        if len(idx) != len(vals):
            raise ProblemDefinitionError(
                "terminal.values", f"{len(idx)} values (one per index)", f"{len(vals)} values"
            )
        if len(set(idx)) != len(idx):
            raise ProblemDefinitionError("terminal.indices", "distinct indices", self.indices)
        object.__setattr__(self, "indices", idx)
        object.__setattr__(self, "values", vals)


@dataclass(frozen=True, kw_only=True, eq=False)
class TerminalManifold:
    """Terminal manifold ``h(tf, x(tf)) = 0``, an expression in the problem's state (and time).

    ``names`` label the components of h (and of its multipliers ``nu``).

    Parameters
    ----------
    expression : casadi.SX or casadi.MX, shape (n_h, 1)
        ``h(tf, x(tf))`` in the problem's ``state`` (and ``time``) symbols; at least one row.
    names : tuple of str
        One label per row, or empty (the default: no labels).
    """

    expression: Symbolic
    names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        h = self.expression
        if not isinstance(h, (ca.SX, ca.MX)) or (h.numel() and h.shape[1] != 1):
            raise ProblemDefinitionError(
                "terminal.expression", "a column CasADi expression h(tf, x(tf))", h
            )
        if h.numel() == 0:
            raise ProblemDefinitionError(
                "terminal.expression", "at least one condition (or terminal=None)", h.shape
            )
        object.__setattr__(self, "names", labels("terminal.names", self.names, h.shape[0]))

    def __reduce__(self) -> tuple[Any, ...]:
        # on its own: its expression alone (inside a problem, the problem packs it with the
        # problem's symbols instead, see `OptimalControlProblem.__reduce__`)
        return (_restore_manifold, (_pickling.pack([[self.expression]]), self.names))


def _restore_manifold(text: str, names: tuple[str, ...]) -> TerminalManifold:
    [[expression]] = _pickling.unpack(text, 1)
    return _pickling.restore(TerminalManifold, {"expression": expression, "names": names})


@dataclass(frozen=True, kw_only=True, eq=False)
class QuadraticWeights:
    """Weights of a quadratic cost, kept with the problem whose cost they define.

    ``L = x^T Q x + u^T R u`` (about a reference when the problem tracks one) and
    ``phi = x(tf)^T Qf x(tf)``, in the library's convention of no 1/2 factors. Informative:
    every solver reads the problem's cost expressions, never these; studies and checks read
    them to split a cost into its parts (e.g. the control effort ``integral u^T R u dt``).

    Parameters
    ----------
    Q : array_like, shape (n_x, n_x)
        State weight.
    R : array_like, shape (n_u, n_u)
        Control weight.
    Qf : array_like, shape (n_x, n_x), optional
        Terminal weight (default zeros: no terminal quadratic cost).

    Raises
    ------
    ProblemDefinitionError
        A weight that is not a finite square matrix (its size is checked against the problem's
        n_x and n_u when the problem is built).
    """

    Q: np.ndarray
    R: np.ndarray
    Qf: np.ndarray | None = None

    def __post_init__(self) -> None:
        for key in ("Q", "R", "Qf"):
            value = getattr(self, key)
            if value is None:
                continue
            try:
                W = np.array(value, dtype=float)
            except (TypeError, ValueError):
                raise ProblemDefinitionError(
                    f"quadratic_weights.{key}", "a matrix", value
                ) from None
            if W.ndim != 2 or W.shape[0] != W.shape[1] or not np.all(np.isfinite(W)):
                raise ProblemDefinitionError(
                    f"quadratic_weights.{key}", "a finite square matrix", W.shape
                )
            W.setflags(write=False)
            object.__setattr__(self, key, W)
        if self.Qf is None:
            Qf = np.zeros_like(self.Q)
            Qf.setflags(write=False)
            object.__setattr__(self, "Qf", Qf)

    def __setstate__(self, state: dict[str, Any]) -> None:
        # pickle does not keep numpy's write flag: read-only again, as __post_init__ left them
        for name, value in state.items():
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, name, value)

    def check(self, n_x: int, n_u: int) -> None:
        """Raise `ProblemDefinitionError` unless Q, Qf are (n_x, n_x) and R is (n_u, n_u).

        Parameters
        ----------
        n_x, n_u : int
            The problem's numbers of states and controls.
        """
        for key, n in (("Q", n_x), ("R", n_u), ("Qf", n_x)):
            shape = np.shape(getattr(self, key))
            if shape != (n, n):
                raise ProblemDefinitionError(f"quadratic_weights.{key}", f"shape ({n}, {n})", shape)


@dataclass(frozen=True, kw_only=True, eq=False)
class OptimalControlProblem:
    """A single-phase optimal control problem (see the module docstring for the statement).

    Parameters
    ----------
    name : str
        Short identifier (catalogue name for built-in problems).
    state, control : casadi.SX or casadi.MX
        Column vectors of pure symbols, shapes (n_x, 1) and (n_u, 1).
    dynamics : casadi expression, shape (n_x, 1)
        ``f(t, x, u)`` in the symbols ``time``, ``state``, ``control``, ``parameters``.
    initial_state : array_like, shape (n_x,)
        ``x(0)``, finite.
    final_time : FixedTime or FreeTime
    running_cost : casadi expression or float
        ``L(t, x, u)``, scalar (default 0).
    terminal_cost : casadi expression or float
        ``phi(tf, x(tf))``, scalar, may not depend on the control (default 0).
    terminal : TargetState, TerminalManifold or None
        Terminal condition; ``None`` leaves x(tf) free.
    control_lower, control_upper : array_like, shape (n_u,)
        Control box (``-inf`` / ``inf`` allowed); lower <= upper.
    path_constraints : casadi expression, shape (n_g, 1), optional
        ``g(t, x, u) <= 0``.
    path_constraint_names : tuple of str
        One label per row of ``path_constraints``, or empty (the default: no labels).
    time, parameters : casadi symbol, optional
        Time symbol (for non-autonomous problems) and parameter vector with its
        ``parameter_values``.
    parameter_values : array_like, shape (n_p,), optional
        The numeric values of ``parameters`` every solver uses (default empty).
    state_names, control_names, state_units, control_units : tuple of str
    description : str
    meta : dict
        Free-form descriptive labels (e.g. the plant's name); no solver reads it.
    quadratic_weights : QuadraticWeights, optional
        The weights of a cost that is a quadratic form (informative, see `QuadraticWeights`).

    Attributes
    ----------
    derived : dict
        What solvers derive from the problem, built once and kept with it (problems are
        immutable): its PMP systems (`indirect.pmp_system`), the structural keys of its NLPs,
        its LQ matrices (`indirect.riccati.lq_data`), the certificate's pointwise-minimality
        NLPs. Not part of the problem: not compared, not pickled (rebuilt on use), empty in a
        `dataclasses.replace` copy.
    """

    name: str
    state: Symbolic
    control: Symbolic
    dynamics: Symbolic
    initial_state: np.ndarray
    final_time: FixedTime | FreeTime
    running_cost: Symbolic | float = 0.0
    terminal_cost: Symbolic | float = 0.0
    terminal: TargetState | TerminalManifold | None = None
    # The fields below default to None and are normalised in __post_init__ (an infinite
    # box, no constraint, a fresh time symbol, no parameters), so they are typed as what a
    # reader finds after construction.
    control_lower: np.ndarray = None  # type: ignore[assignment]
    control_upper: np.ndarray = None  # type: ignore[assignment]
    path_constraints: Symbolic = None
    path_constraint_names: tuple[str, ...] = ()
    time: Symbolic = None
    parameters: Symbolic = None
    parameter_values: np.ndarray = None  # type: ignore[assignment]
    state_names: tuple[str, ...] = ()
    control_names: tuple[str, ...] = ()
    state_units: tuple[str, ...] = ()
    control_units: tuple[str, ...] = ()
    description: str = ""
    meta: dict = field(default_factory=dict)
    quadratic_weights: QuadraticWeights | None = None
    derived: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("name", text("name", self.name))
        set_("description", text("description", self.description))
        if not isinstance(self.meta, dict):
            raise ProblemDefinitionError("meta", "a dict", self.meta)
        if self.quadratic_weights is not None and not isinstance(
            self.quadratic_weights, QuadraticWeights
        ):
            raise ProblemDefinitionError(
                "quadratic_weights", "a QuadraticWeights or None", self.quadratic_weights
            )
        self._check_symbols()
        self._check_expressions()
        n_x, n_u = self.n_x, self.n_u
        if self.quadratic_weights is not None:
            self.quadratic_weights.check(n_x, n_u)
        set_("initial_state", real_array("initial_state", self.initial_state, n_x))
        if not isinstance(self.final_time, (FixedTime, FreeTime)):
            raise ProblemDefinitionError(
                "final_time",
                "FixedTime(tf) or FreeTime(guess=..., bounds=(lo, hi))",
                self.final_time,
            )
        self._check_bounds()
        self._check_terminal()
        g = self.path_constraints
        set_(
            "path_constraint_names",
            labels("path_constraint_names", self.path_constraint_names, g.shape[0]),
        )
        for key, n in (
            ("state_names", n_x),
            ("state_units", n_x),
            ("control_names", n_u),
            ("control_units", n_u),
        ):
            set_(key, labels(key, getattr(self, key), n))

    def _check_symbols(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        sym = _exprs.problem_kind(self.state, self.control, self.dynamics)
        _exprs.symbols("state", self.state, sym, min_size=1)
        _exprs.symbols("control", self.control, sym, min_size=1)
        _exprs.disjoint("control", self.control, {"state": self.state})
        set_("time", sym.sym("t") if self.time is None else self.time)
        _exprs.symbols("time", self.time, sym, scalar=True)
        _exprs.disjoint("time", self.time, {"state": self.state, "control": self.control})
        set_("parameters", sym(0, 1) if self.parameters is None else self.parameters)
        _exprs.symbols("parameters", self.parameters, sym)
        _exprs.disjoint(
            "parameters",
            self.parameters,
            {"state": self.state, "control": self.control, "time": self.time},
        )
        pv = np.zeros(0) if self.parameter_values is None else self.parameter_values
        set_("parameter_values", real_array("parameter_values", pv, self.n_p))

    def _check_expressions(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        sym = type(self.state)
        t, x, u, p = self.time, self.state, self.control, self.parameters
        full = {"time": t, "state": x, "control": u, "parameters": p}
        end = {"time": t, "state": x, "parameters": p}
        set_(
            "dynamics", _exprs.expression("dynamics", self.dynamics, sym, full, shape=(self.n_x, 1))
        )
        set_(
            "running_cost",
            _exprs.expression("running_cost", self.running_cost, sym, full, shape=(1, 1)),
        )
        if isinstance(self.terminal_cost, (ca.SX, ca.MX)) and type(self.terminal_cost) is sym:
            if ca.depends_on(self.terminal_cost, u):
                raise ProblemDefinitionError(
                    "terminal_cost",
                    "an expression of (tf, x(tf)) only",
                    "dependence on the control",
                )
        set_(
            "terminal_cost",
            _exprs.expression("terminal_cost", self.terminal_cost, sym, end, shape=(1, 1)),
        )
        g = sym(0, 1) if self.path_constraints is None else self.path_constraints
        set_("path_constraints", _exprs.expression("path_constraints", g, sym, full))

    def _check_bounds(self) -> None:
        n_u = self.n_u
        lo = -np.inf * np.ones(n_u) if self.control_lower is None else self.control_lower
        hi = np.inf * np.ones(n_u) if self.control_upper is None else self.control_upper
        lo = real_array("control_lower", lo, n_u, allow_inf=True)
        hi = real_array("control_upper", hi, n_u, allow_inf=True)
        if np.any(lo == np.inf):
            raise ProblemDefinitionError(
                "control_lower", "finite values or -inf (no +inf lower bound)", lo.tolist()
            )
        if np.any(hi == -np.inf):
            raise ProblemDefinitionError(
                "control_upper", "finite values or +inf (no -inf upper bound)", hi.tolist()
            )
        if np.any(lo > hi):
            raise ProblemDefinitionError(
                "control_lower", f"control_lower <= control_upper = {hi.tolist()}", lo.tolist()
            )
        object.__setattr__(self, "control_lower", lo)
        object.__setattr__(self, "control_upper", hi)

    def _check_terminal(self) -> None:
        sym, n_x = type(self.state), self.n_x
        if isinstance(self.terminal, TargetState):
            if any(not 0 <= i < n_x for i in self.terminal.indices):
                raise ProblemDefinitionError(
                    "terminal.indices", f"indices in [0, {n_x})", self.terminal.indices
                )
        elif isinstance(self.terminal, TerminalManifold):
            h = self.terminal.expression
            if ca.depends_on(h, self.control) if type(h) is sym else False:
                raise ProblemDefinitionError(
                    "terminal.expression",
                    "an expression of (tf, x(tf)) only",
                    "dependence on the control",
                )
            end = {"time": self.time, "state": self.state, "parameters": self.parameters}
            _exprs.expression("terminal.expression", h, sym, end)
        elif self.terminal is not None:
            raise ProblemDefinitionError(
                "terminal", "TargetState, TerminalManifold or None", self.terminal
            )

    # -- sizes and structure --------------------------------------------------------------
    @property
    def n_x(self) -> int:
        return self.state.shape[0]

    @property
    def n_u(self) -> int:
        return self.control.shape[0]

    @property
    def n_p(self) -> int:
        return self.parameters.shape[0]

    @property
    def terminal_expression(self) -> Symbolic:
        """``h(tf, x)`` as one column expression (a target state becomes ``x_i - value_i``)."""
        sym = type(self.state)
        if self.terminal is None:
            return sym(0, 1)
        if isinstance(self.terminal, TargetState):
            idx = list(self.terminal.indices)
            return self.state[idx] - ca.DM(self.terminal.values)
        return self.terminal.expression

    @property
    def terminal_names(self) -> tuple[str, ...]:
        if isinstance(self.terminal, TargetState):
            names = self.state_names or tuple(f"x{i}" for i in range(self.n_x))
            return tuple(f"{names[i]}(tf)" for i in self.terminal.indices)
        if isinstance(self.terminal, TerminalManifold) and self.terminal.names:
            return self.terminal.names
        return tuple(f"h{i}" for i in range(self.terminal_expression.shape[0]))

    @property
    def is_autonomous(self) -> bool:
        """True when neither f nor L depends explicitly on time."""
        return not (
            ca.depends_on(self.dynamics, self.time) or ca.depends_on(self.running_cost, self.time)
        )

    @cached_property
    def functions(self) -> ProblemFunctions:
        """CasADi Functions derived from the expressions (built once per problem object)."""
        return ProblemFunctions(self)

    # -- pickling -------------------------------------------------------------------------
    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle by the fields, the CasADi ones serialised together (`ocp._pickling`).

        One `casadi.StringSerializer` packs the symbols (state, control, time, parameters)
        and every expression in them, so that after unpickling the expressions depend on the
        unpickled symbols themselves. `functions` and every solver's cache are not pickled:
        they are rebuilt lazily from the fields, to the same CasADi Functions.
        """
        expressions, plain = _problem_parts(self)
        return (_restore_problem, (_pickling.pack([expressions]), plain))

    def with_initial_state(self, x0: ArrayLike) -> OptimalControlProblem:
        """A copy with a new initial state (``dataclasses.replace``; validated again).

        Parameters
        ----------
        x0 : array_like, shape (n_x,)
            The new ``x(0)``.

        Returns
        -------
        OptimalControlProblem
            Everything else unchanged.
        """
        from dataclasses import replace

        return replace(self, initial_state=np.asarray(x0))


class ProblemFunctions:
    """Numeric CasADi Functions of a problem, all with inputs ``(t, x, u, p)`` or ``(t, x, p)``.

    Parameters
    ----------
    problem : OptimalControlProblem
        The problem whose expressions become these Functions.

    Attributes
    ----------
    f : Function (t, x, u, p) -> (n_x, 1)       dynamics
    L : Function (t, x, u, p) -> scalar         running cost
    phi : Function (t, x, p) -> scalar          terminal cost at (tf, x(tf))
    h : Function (t, x, p) -> (n_h, 1)          terminal manifold
    g : Function (t, x, u, p) -> (n_g, 1)       path constraints (<= 0)
    """

    def __init__(self, problem: OptimalControlProblem) -> None:
        t, x, u, p = problem.time, problem.state, problem.control, problem.parameters
        self.f = ca.Function("f", [t, x, u, p], [problem.dynamics], ["t", "x", "u", "p"], ["f"])
        self.L = ca.Function("L", [t, x, u, p], [problem.running_cost], ["t", "x", "u", "p"], ["L"])
        self.phi = ca.Function("phi", [t, x, p], [problem.terminal_cost], ["t", "x", "p"], ["phi"])
        self.h = ca.Function("h", [t, x, p], [problem.terminal_expression], ["t", "x", "p"], ["h"])
        self.g = ca.Function(
            "g", [t, x, u, p], [problem.path_constraints], ["t", "x", "u", "p"], ["g"]
        )


@dataclass(frozen=True, kw_only=True, eq=False)
class MultiPhaseProblem:
    """Phases solved in sequence with a state handoff.

    Phase ``k+1`` starts from the final state of phase ``k`` (its own ``initial_state`` is a
    placeholder replaced at solve time) and starts its clock at zero; the mission time is the
    sum of the phase durations. This is the seed report's ascent -> landing mission, where each
    phase is optimal for its own cost given the handoff state.

    Parameters
    ----------
    name : str
        Short identifier.
    phases : tuple of OptimalControlProblem
        At least one, all with the same number of states.
    description : str
        One line for listings.
    """

    name: str
    phases: tuple[OptimalControlProblem, ...]
    description: str = ""

    def __post_init__(self) -> None:
        phases = tuple(self.phases)
        if len(phases) < 1:
            raise ProblemDefinitionError("phases", "at least one phase", len(phases))
        for k, ph in enumerate(phases):
            if not isinstance(ph, OptimalControlProblem):
                raise ProblemDefinitionError(f"phases[{k}]", "an OptimalControlProblem", ph)
            if k and ph.n_x != phases[0].n_x:
                raise ProblemDefinitionError(
                    f"phases[{k}].state", f"{phases[0].n_x} states (same as phase 0)", ph.n_x
                )
        object.__setattr__(self, "phases", phases)

    def __reduce__(self) -> tuple[Any, ...]:
        # the phases' CasADi fields through one serializer: phases that share symbols (one
        # model, several costs) still share them after the round trip
        parts = [_problem_parts(ph) for ph in self.phases]
        text = _pickling.pack([expressions for expressions, _ in parts])
        plains = [plain for _, plain in parts]
        return (_restore_multiphase, (self.name, self.description, text, plains))


# The CasADi fields of an `OptimalControlProblem`, in the order they are packed (a
# `TerminalManifold`'s expression follows them).
_CASADI_FIELDS = (
    "state",
    "control",
    "time",
    "parameters",
    "dynamics",
    "running_cost",
    "terminal_cost",
    "path_constraints",
)


def _problem_parts(problem: OptimalControlProblem) -> tuple[list[Any], dict[str, Any]]:
    """(the CasADi expressions, every other field) of a problem; a `TerminalManifold` is
    split into its expression (packed last) and its names (kept as ``terminal``)."""
    expressions = [getattr(problem, name) for name in _CASADI_FIELDS]
    # `derived` (what solvers built from the problem) is rebuilt on use, never pickled
    plain = {f.name: getattr(problem, f.name) for f in fields(problem) if f.init}
    for name in _CASADI_FIELDS:
        del plain[name]
    if isinstance(problem.terminal, TerminalManifold):
        expressions.append(problem.terminal.expression)
        plain["terminal"] = _ManifoldNames(problem.terminal.names)
    return expressions, plain


@dataclass(frozen=True)
class _ManifoldNames:
    """A pickled problem's `TerminalManifold` without its expression (packed with the rest)."""

    names: tuple[str, ...]


def _unpack_problems(text: str, plains: list[dict[str, Any]]) -> list[OptimalControlProblem]:
    """The problems packed as ``text`` (one group of expressions each) with their fields."""
    problems = []
    for expressions, plain in zip(_pickling.unpack(text, len(plains)), plains):
        values = dict(plain, **dict(zip(_CASADI_FIELDS, expressions)))
        terminal = plain["terminal"]
        if isinstance(terminal, _ManifoldNames):
            values["terminal"] = _pickling.restore(
                TerminalManifold, {"expression": expressions[-1], "names": terminal.names}
            )
        problems.append(_pickling.restore(OptimalControlProblem, {**values, "derived": {}}))
    return problems


def _restore_problem(text: str, plain: dict[str, Any]) -> OptimalControlProblem:
    return _unpack_problems(text, [plain])[0]


def _restore_multiphase(
    name: str, description: str, text: str, plains: list[dict[str, Any]]
) -> MultiPhaseProblem:
    phases = tuple(_unpack_problems(text, plains))
    return _pickling.restore(
        MultiPhaseProblem, {"name": name, "phases": phases, "description": description}
    )
