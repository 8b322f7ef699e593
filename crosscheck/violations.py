"""Feasibility of a solution: how far a `Trajectory` is from satisfying its problem's constraints.

Every constraint an `OptimalControlProblem` can state is measured, one entry per scalar
constraint, at the nodes and (for the constraints that hold along the path) between them::

    initial_state[i]     |x_i(t0) - x0_i|                                 (t0 only)
    control_lower/upper  max(lo_i - u_i, 0), max(u_i - hi_i, 0)           (path)
    path[j]              max(g_j(t, x, u), 0)                              (path)
    terminal[k]          |h_k(tf, x(tf))|  (TargetState: x_i(tf) - value)  (tf only)
    final_time           |t0|, and the distance of tf from its bounds (free) or value (fixed)

Between two nodes the trajectory is sampled at ``samples`` interior points per interval
(equally spaced), through the method's interpolant when one is given (``t -> (x, u)``), else
the trajectory's own (linear) interpolation. A repeated instant (a switch or phase boundary
stored twice) is not an interval.

Each entry states its violation absolute (in the constraint's units) and relative to a scale,
and the scale is stated too:

* a state component: ``s_i = max_t |x_i(t)|`` over the nodes (1 if the state is identically 0);
* a control bound: the box's span ``hi_i - lo_i``, or ``max_t |u_i|`` for a half-infinite box;
* a path or terminal constraint ``c(t, z)`` (z the state, or state and control): the size of its
  first-order variation over the trajectory's own range, ``max_t sum_i |dc/dz_i| s_i``
  (``s_i = max_t |z_i|``, Jacobian by CasADi AD), so ``x - l <= 0`` is measured against
  ``max |x|`` and ``||T|| - rho2 <= 0`` against ``max ||T||``; a constraint with no variation in
  z falls back to ``max_t |c|``, then to 1;
* the final time: its upper bound (its value for a fixed final time).

No tolerance is applied here: the certificate decides what is small enough from the accuracy
of the method that produced the trajectory.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ocp.errors import ProblemDefinitionError
from ocp.evaluation import evaluate_on_grid
from ocp.problem import OptimalControlProblem
from ocp.trajectory import Trajectory

__all__ = ["ConstraintViolation", "Feasibility", "feasibility"]

Interpolant = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class ConstraintViolation:
    """The violation of one scalar constraint (>= 0; 0 when satisfied).

    Attributes
    ----------
    name : str
        ``initial_state[<state>]``, ``control_lower[<control>]``, ``control_upper[<control>]``,
        ``path[<path constraint name>]``, ``terminal[<terminal name>]`` or ``final_time``.
    kind : str
        ``"initial"``, ``"control"``, ``"path"``, ``"terminal"`` or ``"time"``.
    nodes : float
        Largest violation at the nodes, in the constraint's units.
    between : float
        Largest violation between the nodes (0 for a constraint that holds at one instant).
    scale : float
        The scale of the relative values (see the module docstring), > 0.
    time : float
        Time [s] of the worst violation (nodes or between); t0 or tf for point constraints.
    detail : str
        How the scale was set.
    """

    name: str
    kind: str
    nodes: float
    between: float
    scale: float
    time: float
    detail: str = ""

    @property
    def absolute(self) -> float:
        """The worst violation, nodes or between, in the constraint's units."""
        return max(self.nodes, self.between)

    @property
    def relative(self) -> float:
        """``absolute / scale``."""
        return self.absolute / self.scale

    @property
    def relative_nodes(self) -> float:
        return self.nodes / self.scale

    @property
    def relative_between(self) -> float:
        return self.between / self.scale

    def as_dict(self) -> dict:
        """The entry as a JSON-ready dict (the fields and ``relative``).

        Returns
        -------
        dict
        """
        return {
            "name": self.name,
            "kind": self.kind,
            "nodes": float(self.nodes),
            "between": float(self.between),
            "scale": float(self.scale),
            "relative": float(self.relative),
            "time": float(self.time),
            "detail": self.detail,
        }


@dataclass(frozen=True)
class Feasibility:
    """Every constraint's violation along one trajectory (no verdict: see `crosscheck.certify`).

    Parameters
    ----------
    problem_name : str
        The problem's name.
    entries : tuple of ConstraintViolation
        One per scalar constraint.
    samples : int
        Points per interval sampled between the nodes.
    """

    problem_name: str
    entries: tuple[ConstraintViolation, ...]
    samples: int

    def entry(self, name: str) -> ConstraintViolation:
        """The entry called ``name``.

        Parameters
        ----------
        name : str
            E.g. ``"path[x <= l]"`` (see `ConstraintViolation`).

        Returns
        -------
        ConstraintViolation

        Raises
        ------
        KeyError
            No entry has that name.
        """
        for e in self.entries:
            if e.name == name:
                return e
        raise KeyError(name)

    def of_kind(self, kind: str) -> tuple[ConstraintViolation, ...]:
        """The entries of one kind.

        Parameters
        ----------
        kind : {"initial", "control", "path", "terminal", "time"}

        Returns
        -------
        tuple of ConstraintViolation
        """
        return tuple(e for e in self.entries if e.kind == kind)

    @property
    def worst(self) -> ConstraintViolation | None:
        """The entry with the largest relative violation (None for an unconstrained problem)."""
        return max(self.entries, key=lambda e: e.relative, default=None)

    @property
    def max_relative(self) -> float:
        return 0.0 if not self.entries else float(max(e.relative for e in self.entries))

    def as_dict(self) -> dict:
        """The record as a JSON-ready dict.

        Returns
        -------
        dict
            ``problem``, ``samples``, ``max_relative`` and the ``entries`` as dicts.
        """
        return {
            "problem": self.problem_name,
            "samples": self.samples,
            "max_relative": self.max_relative,
            "entries": [e.as_dict() for e in self.entries],
        }


def feasibility(
    problem: OptimalControlProblem,
    trajectory: Trajectory,
    *,
    interpolant: Interpolant | None = None,
    samples: int = 3,
) -> Feasibility:
    """Measure every constraint violation of ``trajectory`` (see the module docstring).

    Parameters
    ----------
    problem : OptimalControlProblem
    trajectory : Trajectory
        ``x`` (n_x, N), ``u`` (n_u, N) on the time grid ``t`` (N,) [s].
    interpolant : callable, optional
        ``interpolant(t) -> (x, u)`` for times ``t`` of shape (M,), returning arrays (n_x, M) and
        (n_u, M): the method's own between-node representation (a collocation polynomial, a
        spline). Default: the trajectory's own evaluation (its `Trajectory.dense`
        interpolant when the producing method attached one, else linear).
    samples : int
        Interior sample points per interval (>= 0; 0 measures the nodes only).

    Returns
    -------
    Feasibility
        One `ConstraintViolation` per scalar constraint.

    Raises
    ------
    ProblemDefinitionError
        Sizes of the trajectory not those of the problem, a bad ``samples``, or an interpolant
        returning the wrong shapes.
    """
    if not isinstance(problem, OptimalControlProblem):
        raise ProblemDefinitionError("problem", "an OptimalControlProblem", problem)
    check_sizes(problem, trajectory)
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 0:
        raise ProblemDefinitionError("samples", "an integer >= 0", samples)
    t, x, u = trajectory.t, trajectory.x, trajectory.u
    t_mid = _interior_times(t, int(samples))
    x_mid, u_mid = _between(trajectory, interpolant, t_mid, problem)
    s_x = _magnitude(x)
    s_u = _magnitude(u)
    entries = [
        *_initial(problem, trajectory, s_x),
        *_control(problem, trajectory, t_mid, u_mid),
        *_path(problem, trajectory, t_mid, x_mid, u_mid, s_x, s_u),
        *_terminal(problem, trajectory, s_x),
        _final_time(problem, trajectory),
    ]
    return Feasibility(problem.name, tuple(entries), int(samples))


# -- sampling -------------------------------------------------------------------------------
def check_sizes(problem: OptimalControlProblem, trajectory: Trajectory) -> None:
    """Raise `ProblemDefinitionError` unless ``trajectory`` has ``problem``'s state and control
    sizes."""
    if trajectory.n_x != problem.n_x or trajectory.n_u != problem.n_u:
        raise ProblemDefinitionError(
            "trajectory",
            f"{problem.n_x} states and {problem.n_u} controls",
            (trajectory.n_x, trajectory.n_u),
        )


def _interior_times(t: np.ndarray, samples: int) -> np.ndarray:
    """``samples`` equally spaced interior points of every interval of positive length."""
    if samples == 0:
        return np.zeros(0)
    a, b = t[:-1], t[1:]
    keep = b > a
    frac = np.arange(1, samples + 1) / (samples + 1)
    return (a[keep, None] + (b - a)[keep, None] * frac[None, :]).ravel()


def _between(traj: Trajectory, interpolant, t_mid: np.ndarray, problem) -> tuple:
    if t_mid.size == 0:
        return np.zeros((problem.n_x, 0)), np.zeros((problem.n_u, 0))
    if interpolant is None:
        return traj(t_mid), traj.control_at(t_mid)
    x_mid, u_mid = interpolant(t_mid)
    x_mid = np.asarray(x_mid, dtype=float).reshape(problem.n_x, -1)
    u_mid = np.asarray(u_mid, dtype=float).reshape(problem.n_u, -1)
    if x_mid.shape[1] != t_mid.size or u_mid.shape[1] != t_mid.size:
        raise ProblemDefinitionError(
            "interpolant",
            f"arrays of shapes ({problem.n_x}, {t_mid.size}) and ({problem.n_u}, {t_mid.size})",
            (x_mid.shape, u_mid.shape),
        )
    return x_mid, u_mid


def _magnitude(values: np.ndarray) -> np.ndarray:
    """Per-row scale ``max_t |v|``, 1 for a row that is identically 0."""
    if values.size == 0:
        return np.ones(values.shape[0])
    m = np.max(np.abs(values), axis=1)
    return np.where(m > 0, m, 1.0)


def _worst(t_nodes, v_nodes, t_mid, v_mid) -> tuple[float, float, float]:
    """(max at nodes, max between, time of the overall worst) of a violation >= 0."""
    k = int(np.argmax(v_nodes))
    at_nodes, when = float(v_nodes[k]), float(t_nodes[k])
    between = 0.0
    if v_mid.size:
        j = int(np.argmax(v_mid))
        between = float(v_mid[j])
        if between > at_nodes:
            when = float(t_mid[j])
    return at_nodes, between, when


# -- the constraints ------------------------------------------------------------------------
def _state_names(problem) -> tuple[str, ...]:
    return problem.state_names or tuple(f"x{i}" for i in range(problem.n_x))


def _initial(problem, traj, s_x) -> list[ConstraintViolation]:
    err = np.abs(traj.x[:, 0] - problem.initial_state)
    return [
        ConstraintViolation(
            f"initial_state[{name}]",
            "initial",
            float(err[i]),
            0.0,
            float(s_x[i]),
            traj.t0,
            f"scale max_t |{name}|",
        )
        for i, name in enumerate(_state_names(problem))
    ]


def _control(problem, traj, t_mid, u_mid) -> list[ConstraintViolation]:
    names = problem.control_names or tuple(f"u{i}" for i in range(problem.n_u))
    lo, hi = problem.control_lower, problem.control_upper
    out = []
    for i, name in enumerate(names):
        span = hi[i] - lo[i]
        if np.isfinite(span) and span > 0:
            scale, how = float(span), "scale: the box's span"
        else:
            scale, how = float(_magnitude(traj.u[i : i + 1])[0]), f"scale max_t |{name}|"
        for side, bound, sign in (("lower", lo[i], -1.0), ("upper", hi[i], 1.0)):
            if not np.isfinite(bound):
                continue
            v_nodes = np.maximum(sign * (traj.u[i] - bound), 0.0)
            v_mid = np.maximum(sign * (u_mid[i] - bound), 0.0)
            nodes, between, when = _worst(traj.t, v_nodes, t_mid, v_mid)
            out.append(
                ConstraintViolation(
                    f"control_{side}[{name}]", "control", nodes, between, scale, when, how
                )
            )
    return out


def _first_order_scale(jac: np.ndarray, z_scale: np.ndarray) -> np.ndarray:
    """``max_t sum_i |dc_j/dz_i| s_i`` from Jacobians of shape (rows, N, n_z)."""
    return np.max(np.abs(jac) @ z_scale, axis=1)


def _path(problem, traj, t_mid, x_mid, u_mid, s_x, s_u) -> list[ConstraintViolation]:
    n_g = problem.path_constraints.shape[0]
    if n_g == 0:
        return []
    names = problem.path_constraint_names or tuple(f"g{j}" for j in range(n_g))
    pv = problem.parameter_values
    g = problem.functions.g
    g_nodes = evaluate_on_grid(g, traj.t, traj.x, traj.u, pv)[0]
    g_mid = evaluate_on_grid(g, t_mid, x_mid, u_mid, pv)[0] if t_mid.size else np.zeros((n_g, 0))
    z = ca.vertcat(problem.state, problem.control)
    jac_fun = _jacobian_function(problem, problem.path_constraints, z, with_control=True)
    jac = evaluate_on_grid(jac_fun, traj.t, traj.x, traj.u, pv)[0]
    scale = _first_order_scale(_stack_columns(jac, n_g, z.shape[0]), np.concatenate([s_x, s_u]))
    out = []
    for j, name in enumerate(names):
        sc, how = _fallback(scale[j], g_nodes[j], "scale max_t sum |dg/dz| max|z|")
        nodes, between, when = _worst(
            traj.t, np.maximum(g_nodes[j], 0.0), t_mid, np.maximum(g_mid[j], 0.0)
        )
        out.append(ConstraintViolation(f"path[{name}]", "path", nodes, between, sc, when, how))
    return out


def _terminal(problem, traj, s_x) -> list[ConstraintViolation]:
    h_expr = problem.terminal_expression
    n_h = h_expr.shape[0]
    if n_h == 0:
        return []
    pv = problem.parameter_values
    tf, xf = traj.tf, traj.x[:, -1]
    h = np.abs(np.array(problem.functions.h(tf, xf, pv)).ravel())
    jac_fun = _jacobian_function(problem, h_expr, problem.state, with_control=False)
    jac = np.abs(np.array(jac_fun(tf, xf, pv))).reshape(n_h, problem.n_x)
    scale = jac @ s_x
    out = []
    for k, name in enumerate(problem.terminal_names):
        sc, how = _fallback(scale[k], h[k : k + 1], "scale sum |dh/dx| max_t|x|")
        out.append(
            ConstraintViolation(f"terminal[{name}]", "terminal", float(h[k]), 0.0, sc, tf, how)
        )
    return out


def _final_time(problem, traj) -> ConstraintViolation:
    tf_spec = problem.final_time
    lo, hi = tf_spec.bounds
    tf = traj.tf
    miss = max(lo - tf, tf - hi, 0.0)
    kind = "bounds" if tf_spec.is_free else "value"
    # the phase clock starts at zero: a shifted grid is a different problem
    start = abs(traj.t0)
    return ConstraintViolation(
        "final_time",
        "time",
        float(max(miss, start)),
        0.0,
        float(hi),
        tf if miss >= start else traj.t0,
        f"|t0| and the distance of tf from its {kind}; scale: the upper bound",
    )


# -- helpers --------------------------------------------------------------------------------
def _jacobian_function(problem, expr, z, *, with_control: bool) -> ca.Function:
    t, x, u, p = problem.time, problem.state, problem.control, problem.parameters
    ins = [t, x, u, p] if with_control else [t, x, p]
    return ca.Function("constraint_jacobian", ins, [ca.densify(ca.jacobian(expr, z))])


def _stack_columns(jac: np.ndarray, rows: int, n_z: int) -> np.ndarray:
    """(rows, n_z * N) column blocks of a mapped Jacobian -> (rows, N, n_z)."""
    n = jac.shape[1] // n_z
    return jac.reshape(rows, n, n_z)


def _fallback(scale: float, values: np.ndarray, how: str) -> tuple[float, str]:
    if scale > 0 and np.isfinite(scale):
        return float(scale), how
    m = float(np.max(np.abs(values))) if np.size(values) else 0.0
    if m > 0:
        return m, "scale max_t |c| (no first-order variation)"
    return 1.0, "scale 1 (constraint identically 0)"
