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

from dataclasses import dataclass, field
from functools import cached_property

import casadi as ca
import numpy as np

from ocp.errors import ProblemDefinitionError

__all__ = [
    "FixedTime",
    "FreeTime",
    "TargetState",
    "TerminalManifold",
    "OptimalControlProblem",
    "MultiPhaseProblem",
    "ProblemFunctions",
]

Symbolic = ca.SX | ca.MX


def _finite_float(name: str, value: float) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ProblemDefinitionError(name, "a real number", value) from None
    if not np.isfinite(out):
        raise ProblemDefinitionError(name, "a finite number", value)
    return out


def _vector(name: str, value, size: int | None = None, *, allow_inf: bool = False) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ProblemDefinitionError(name, "an array of real numbers", value) from None
    if size is not None and arr.size != size:
        raise ProblemDefinitionError(name, f"{size} values", f"{arr.size} values")
    bad = np.isnan(arr) if allow_inf else ~np.isfinite(arr)
    if np.any(bad):
        raise ProblemDefinitionError(
            name, "no NaN" if allow_inf else "finite values (no NaN or inf)", value
        )
    return arr


def _check_symbols(name: str, expr, inputs) -> None:
    """Raise unless ``expr`` is an expression of ``inputs`` only (no stray symbols)."""
    try:
        ca.Function("check", inputs, [expr])
    except RuntimeError:
        names = sorted({str(s) for s in ca.symvar(expr)})
        raise ProblemDefinitionError(
            name,
            "an expression in the problem's own symbols (time, state, control, parameters)",
            f"an expression with free symbols among {names}",
        ) from None


@dataclass(frozen=True)
class FixedTime:
    """A fixed final time ``tf`` [s] (> 0)."""

    tf: float

    def __post_init__(self) -> None:
        tf = _finite_float("final_time.tf", self.tf)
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
    """A free final time, always bounded: ``0 < lo <= guess <= hi`` [s]."""

    guess: float
    bounds: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.bounds is None:
            raise ProblemDefinitionError(
                "final_time.bounds", "bounds (lo, hi) for a free final time", None
            )
        try:
            lo, hi = self.bounds
        except (TypeError, ValueError):
            raise ProblemDefinitionError(
                "final_time.bounds", "a pair (lo, hi)", self.bounds
            ) from None
        lo = _finite_float("final_time.bounds", lo)
        hi = _finite_float("final_time.bounds", hi)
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
    """Terminal target ``x_i(tf) = value_i`` for the listed state indices (others free)."""

    indices: tuple[int, ...]
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        idx = tuple(int(i) for i in self.indices)
        vals = tuple(float(v) for v in _vector("terminal.values", self.values))
        if len(idx) != len(vals):
            raise ProblemDefinitionError("terminal.values", f"{len(idx)} values", len(vals))
        if len(set(idx)) != len(idx):
            raise ProblemDefinitionError("terminal.indices", "distinct indices", self.indices)
        object.__setattr__(self, "indices", idx)
        object.__setattr__(self, "values", vals)


@dataclass(frozen=True, kw_only=True, eq=False)
class TerminalManifold:
    """Terminal manifold ``h(tf, x(tf)) = 0``, an expression in the problem's state (and time).

    ``names`` label the components of h (and of its multipliers ``nu``).
    """

    expression: Symbolic
    names: tuple[str, ...] = ()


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
    time, parameters : casadi symbol, optional
        Time symbol (for non-autonomous problems) and parameter vector with its
        ``parameter_values``.
    state_names, control_names, state_units, control_units : tuple of str
    description : str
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
    control_lower: np.ndarray | None = None
    control_upper: np.ndarray | None = None
    path_constraints: Symbolic | None = None
    path_constraint_names: tuple[str, ...] = ()
    time: Symbolic | None = None
    parameters: Symbolic | None = None
    parameter_values: np.ndarray | None = None
    state_names: tuple[str, ...] = ()
    control_names: tuple[str, ...] = ()
    state_units: tuple[str, ...] = ()
    control_units: tuple[str, ...] = ()
    description: str = ""
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        sym = type(self.state)
        if sym not in (ca.SX, ca.MX) or not self.state.is_valid_input():
            raise ProblemDefinitionError("state", "a column of CasADi symbols", self.state)
        if type(self.control) is not sym or not self.control.is_valid_input():
            raise ProblemDefinitionError(
                "control", f"a column of CasADi {sym.__name__} symbols", self.control
            )
        if self.state.shape[1] != 1 or self.state.shape[0] < 1:
            raise ProblemDefinitionError("state", "shape (n_x, 1) with n_x >= 1", self.state.shape)
        if self.control.shape[1] != 1:
            raise ProblemDefinitionError("control", "shape (n_u, 1)", self.control.shape)
        n_x, n_u = self.state.shape[0], self.control.shape[0]
        set_("time", sym.sym("t") if self.time is None else self.time)
        if self.time.shape != (1, 1) or not self.time.is_valid_input():
            raise ProblemDefinitionError("time", "a scalar CasADi symbol", self.time)
        set_("parameters", sym(0, 1) if self.parameters is None else self.parameters)
        n_p = self.parameters.shape[0]
        pv = np.zeros(0) if self.parameter_values is None else self.parameter_values
        set_("parameter_values", _vector("parameter_values", pv, n_p))

        dyn = sym(self.dynamics) if not isinstance(self.dynamics, sym) else self.dynamics
        if dyn.shape != (n_x, 1):
            raise ProblemDefinitionError("dynamics", f"shape ({n_x}, 1)", dyn.shape)
        set_("dynamics", dyn)
        for key in ("running_cost", "terminal_cost"):
            expr = getattr(self, key)
            expr = sym(expr) if not isinstance(expr, sym) else expr
            if expr.shape != (1, 1):
                raise ProblemDefinitionError(key, "a scalar expression", expr.shape)
            set_(key, expr)
        if ca.depends_on(self.terminal_cost, self.control):
            raise ProblemDefinitionError(
                "terminal_cost", "an expression of (tf, x(tf)) only", "dependence on the control"
            )

        t, x, u, p = self.time, self.state, self.control, self.parameters
        _check_symbols("dynamics", self.dynamics, [t, x, u, p])
        _check_symbols("running_cost", self.running_cost, [t, x, u, p])
        _check_symbols("terminal_cost", self.terminal_cost, [t, x, p])

        set_("initial_state", _vector("initial_state", self.initial_state, n_x))
        if not isinstance(self.final_time, (FixedTime, FreeTime)):
            raise ProblemDefinitionError(
                "final_time",
                "FixedTime(tf) or FreeTime(guess=..., bounds=(lo, hi))",
                self.final_time,
            )
        lo = -np.inf * np.ones(n_u) if self.control_lower is None else self.control_lower
        hi = np.inf * np.ones(n_u) if self.control_upper is None else self.control_upper
        lo = _vector("control_lower", lo, n_u, allow_inf=True)
        hi = _vector("control_upper", hi, n_u, allow_inf=True)
        if np.any(lo > hi):
            raise ProblemDefinitionError(
                "control_lower", f"control_lower <= control_upper = {hi.tolist()}", lo.tolist()
            )
        set_("control_lower", lo)
        set_("control_upper", hi)

        if isinstance(self.terminal, TargetState):
            if any(not 0 <= i < n_x for i in self.terminal.indices):
                raise ProblemDefinitionError(
                    "terminal.indices", f"indices in [0, {n_x})", self.terminal.indices
                )
        elif isinstance(self.terminal, TerminalManifold):
            h = self.terminal.expression
            if not isinstance(h, sym) or h.shape[1] != 1:
                raise ProblemDefinitionError("terminal.expression", "a column expression", h)
            if ca.depends_on(h, self.control):
                raise ProblemDefinitionError(
                    "terminal.expression",
                    "an expression of (tf, x(tf)) only",
                    "dependence on the control",
                )
        elif self.terminal is not None:
            raise ProblemDefinitionError(
                "terminal", "TargetState, TerminalManifold or None", self.terminal
            )

        if isinstance(self.terminal, TerminalManifold):
            _check_symbols("terminal.expression", self.terminal.expression, [t, x, p])
        g = sym(0, 1) if self.path_constraints is None else self.path_constraints
        g = sym(g) if not isinstance(g, sym) else g
        _check_symbols("path_constraints", g, [t, x, u, p])
        if g.shape[1] != 1:
            raise ProblemDefinitionError("path_constraints", "a column expression", g.shape)
        set_("path_constraints", g)
        if self.path_constraint_names and len(self.path_constraint_names) != g.shape[0]:
            raise ProblemDefinitionError(
                "path_constraint_names", f"{g.shape[0]} names", self.path_constraint_names
            )
        for key, n in (
            ("state_names", n_x),
            ("state_units", n_x),
            ("control_names", n_u),
            ("control_units", n_u),
        ):
            val = tuple(getattr(self, key))
            if val and len(val) != n:
                raise ProblemDefinitionError(key, f"{n} labels", val)
            set_(key, val)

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

    def with_initial_state(self, x0) -> OptimalControlProblem:
        """A copy with a new initial state (``dataclasses.replace``; validated again)."""
        from dataclasses import replace

        return replace(self, initial_state=np.asarray(x0, dtype=float))


class ProblemFunctions:
    """Numeric CasADi Functions of a problem, all with inputs ``(t, x, u, p)`` or ``(t, x, p)``.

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
