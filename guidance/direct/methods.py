"""Transcription methods: small immutable objects that declare what they are and discretize.

Every method maps the horizon ``[0, tf]`` onto the normalized time ``s = t / tf in [0, 1]`` cut
into ``intervals`` intervals: equal ones of normalized length ``1 / N`` (physical length
``h = tf / N``) by default, or, with ``breakpoints = (s_1, ..., s_K)``, a mesh that has a node
at each ``s_j`` and is uniform between them (`mesh_nodes`; e.g. the junction times of a
bang-singular-bang control read off a first solve, so that no interval straddles a switch:
mesh refinement as part of the direct method, Betts 2010, Sec. 4.7). Each method provides

* ``state_grid`` -- normalized times of the state points (first 0, last 1),
* ``control_grid`` -- normalized times of the control points,
* ``path_points`` -- which (state, control) columns the path constraints are imposed at,
* ``_discretize`` -- the defect blocks and the quadrature of the running cost.

Declared orders (class constants of each method, `TranscriptionMethod`): ``order``, the rate at
which the states and the optimal cost converge on smooth problems, ``|J_N - J*| = O(N^-order)``;
``costate_order``, the rate of the costate its `costate_map` recovers from the NLP multipliers
(max error on the map's grid); ``control_order``, that of its controls there. The first two are
measured in ``tests/guidance/direct/test_convergence.py``. Each method owns its dual-to-costate
map (`costate_map`, derivation in its docstring); `DirectResult.costate_trajectory` and
`crosscheck.recover_costate` both go through it.

References
----------
J. T. Betts, *Practical Methods for Optimal Control and Estimation Using Nonlinear
Programming*, 2nd ed., SIAM 2010, Sec. 4.5 (trapezoidal and Hermite-Simpson, separated form).
D. Garg et al., "A unified framework for the numerical solution of optimal control problems
using pseudospectral methods", Automatica 46 (2010) 1843-1851 (Legendre-Gauss-Radau).
H. G. Bock, K. J. Plitt, "A multiple shooting algorithm for direct solution of optimal control
problems", IFAC 1984 (multiple shooting).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import casadi as ca
import numpy as np

from guidance.direct._control import CONTROLS, _check_control, _linear_hold
from guidance.direct._mesh import _check_int, mesh_nodes
from ocp.accuracy import Accuracy
from ocp.errors import ProblemDefinitionError
from ocp.evaluation import on_grid
from ocp.problem import OptimalControlProblem
from ocp.trajectory import Trajectory

if TYPE_CHECKING:
    from guidance.direct.result import DirectResult

#: ``(t, x, u, p)`` of a costate map: times (K,), states (n_x, K), controls (n_u, K),
#: costates (n_x, K)
_Map = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]

__all__ = [
    "CONTROLS",
    "HermiteSimpson",
    "DirectMultipleShooting",
    "Radau",
    "TranscriptionMethod",
    "Trapezoidal",
    "mesh_nodes",
]


def _steps(tf, mesh: np.ndarray):
    """Physical interval lengths ``tf * diff(mesh)`` as a (1, N) CasADi row."""
    return tf * ca.DM(np.diff(mesh)).T


def _cols(expr, row):
    """``expr`` (n, N) with column k scaled by ``row[k]`` (CasADi does not broadcast)."""
    return expr * ca.repmat(row, expr.shape[0], 1)


def _node_jacobians(
    problem: OptimalControlProblem, t: np.ndarray, x: np.ndarray, u: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``f_x^T`` (N, n, n) and ``L_x`` (N, n) at each node, by CasADi AD."""
    ts, xs, us, ps = problem.time, problem.state, problem.control, problem.parameters
    fx_T = ca.Function("fx_T", [ts, xs, us, ps], [ca.jacobian(problem.dynamics, xs).T])
    Lx = ca.Function("Lx", [ts, xs, us, ps], [ca.gradient(problem.running_cost, xs)])
    n = problem.n_x
    nodes = Trajectory(t=t, x=x, u=u)
    FX = on_grid(fx_T, nodes, problem).reshape(n, t.size, n).transpose(1, 0, 2)
    return FX, on_grid(Lx, nodes, problem).T


def _node_costate(problem, result, every: int, c: float, eta_weight: float):
    """The node map shared by trapezoidal (``c = 1/2``) and Hermite-Simpson (``c = 1/6``).

    ``p(t_k) = -[mu_k + eta_k/2 + c h (f_x,k^T mu_k - L_x,k) + w h f_x,k^T eta_k]`` (k < N),
    ``p(t_N) = -[mu_{N-1} - eta_{N-1}/2 - c h (f_x,N^T mu_{N-1} - L_x,N) + w h f_x,N^T eta]``
    with ``eta = 0, w = 0`` for the trapezoid and ``w = 1/8`` for Hermite-Simpson.
    """
    tr, mult = _trajectory(result), result.multipliers
    t, x, u = tr.t[::every], tr.x[:, ::every], tr.u[:, ::every]
    lam = mult["defects"].values
    eta = mult["defects_hermite"].values if "defects_hermite" in mult else np.zeros_like(lam)
    N = lam.shape[1]
    h = np.diff(t)
    FX, LX = _node_jacobians(problem, t, x, u)
    P = np.zeros((problem.n_x, t.size))
    for k in range(N):
        P[:, k] = -(lam[:, k] + eta[:, k] / 2 + c * h[k] * (FX[k] @ lam[:, k] - LX[k])
                    + eta_weight * h[k] * (FX[k] @ eta[:, k]))  # fmt: skip
    k = N - 1
    P[:, N] = -(lam[:, k] - eta[:, k] / 2 - c * h[k] * (FX[N] @ lam[:, k] - LX[N])
                + eta_weight * h[k] * (FX[N] @ eta[:, k]))  # fmt: skip
    return t, x, u, P


def _trajectory(result: DirectResult) -> Trajectory:
    """The result's trajectory (a costate map of a result without one is a usage error)."""
    if result.trajectory is None:
        raise ValueError("this result carries no trajectory")
    return result.trajectory


def _after_impulses(result, t: np.ndarray, P: np.ndarray) -> np.ndarray:
    """``P`` with each interior path impulse subtracted at its point (``p+ = p- - J``)."""
    (t_j, J_j), _ = result.path_impulses()
    if not t_j.size:
        return P
    k = np.searchsorted(t, t_j - 1e-12 * max(1.0, float(t[-1])))
    P = P.copy()
    np.subtract.at(P.T, k, J_j.T)
    return P


def _on(fun: ca.Function, t, X, U, P):
    """``fun(t, x, u, params)`` evaluated column by column (CasADi ``map``; P is broadcast)."""
    return fun.map(X.shape[1])(t, X, U, P)


class TranscriptionMethod(ABC):
    """Public abstract base of every transcription: subclass it to add one.

    A subclass is a frozen dataclass with an ``intervals`` field (and any other parameters of
    its own, such as Radau's ``degree``) and declares, as *class constants* (never constructor
    fields, so that a method cannot be told it is more accurate than it is):

    ``name``
        its label in results and reports;
    ``order``
        the convergence order of the states and of the optimal cost, ``O(h^order)``;
    ``costate_order``
        the order of the costate its `costate_map` recovers, at the map's grid;
    ``control_order``
        the order of its controls at that grid as the pointwise PMP conditions see them.

    It implements `discretize` (defect blocks and cost quadrature) and `costate_map` (the
    NLP multipliers to the PMP costate, with the derivation in its docstring). Grids are
    normalized times ``s = t / tf`` in [0, 1]; defaults put states and controls at the
    ``intervals + 1`` mesh nodes (`mesh`: uniform, or with a node at each of the method's
    ``breakpoints`` when it has that field).
    """

    intervals: int
    name: ClassVar[str] = ""
    order: ClassVar[int] = 0
    costate_order: ClassVar[int] = 0
    control_order: ClassVar[int] = 0

    @property
    def switch_at_nodes(self) -> bool:
        """True when the control is a variable only at the mesh nodes (linear between them),
        so a bang-bang switch can only sit on a node: on nested meshes (N, N/2) that node is
        at the same normalised time, and the N/2 difference cannot see the switch's error
        (`crosscheck.comparison.solution_errors` then floors it at one interval)."""
        return getattr(self, "control", "linear") == "linear"

    def __post_init__(self) -> None:
        object.__setattr__(self, "intervals", _check_int("intervals", self.intervals, 1))
        if "breakpoints" in getattr(self, "__dataclass_fields__", {}):
            # the subclass's own fields (getattr: the base class declares neither)
            bp = tuple(float(b) for b in np.ravel(getattr(self, "breakpoints", ())))
            dn = tuple(float(w) for w in np.ravel(getattr(self, "density", ())))
            object.__setattr__(self, "breakpoints", bp)
            object.__setattr__(self, "density", dn)
            mesh_nodes(self.intervals, bp, dn)  # validates

    # grids --------------------------------------------------------------------------------
    @property
    def mesh(self) -> np.ndarray:
        """Normalized interval boundaries (N + 1,): `mesh_nodes` of ``breakpoints``."""
        return mesh_nodes(
            self.intervals, getattr(self, "breakpoints", ()), getattr(self, "density", ())
        )

    @property
    def state_grid(self) -> np.ndarray:
        return self.mesh

    @property
    def control_grid(self) -> np.ndarray:
        return self.state_grid

    @property
    def path_points(self) -> tuple[np.ndarray, np.ndarray]:
        """(state column indices, control column indices) where g(t, x, u) <= 0 is imposed."""
        n = self.state_grid.size
        return np.arange(n), np.arange(n)

    def output_controls(self, U: np.ndarray) -> np.ndarray:
        """Controls at the state points (identity when both grids coincide).

        Parameters
        ----------
        U : ndarray
            The control variables, time on the last axis.

        Returns
        -------
        ndarray, shape (n_u, number of state points)
        """
        return U

    def path_controls(self, U: Any) -> Any:
        """The control columns `path_points` indexes, from the control variables ``U``.

        ``U`` (n_u, n_up) is a NumPy array or a CasADi expression. The default is ``U``
        itself; a method whose controls at some path points are functions of the variables
        (Hermite-Simpson's linear midpoint control) returns them at every state point.

        Parameters
        ----------
        U : ndarray or casadi.MX
            The control variables.

        Returns
        -------
        ndarray or casadi.MX
            The controls at the path points.
        """
        return U

    def _defect_weights(self) -> np.ndarray:
        """Quadrature weight (per unit interval) of each ``defects`` column: lam ~ -w p."""
        return np.ones(self.intervals)

    def key(self) -> tuple:
        """The method's hashable identity (class name and field values; a cache key).

        Returns
        -------
        tuple
        """
        names = getattr(self, "__dataclass_fields__", {})  # every subclass is a dataclass
        return (type(self).__name__, *(getattr(self, f) for f in names))

    def accuracy(self, final_time: float, solver_tolerance: float) -> Accuracy:
        """The accuracy record of a solution by this method over ``[0, final_time]``.

        Parameters
        ----------
        final_time : float
            tf [s]; the step is tf times the largest normalized mesh interval.
        solver_tolerance : float
            IPOPT's ``tol``.

        Returns
        -------
        Accuracy
            The class's orders, the largest step [s] and the tolerance.
        """
        return Accuracy(
            method=self.name,
            state_order=self.order,
            costate_order=self.costate_order,
            control_order=self.control_order,
            step=float(final_time) * float(np.max(np.diff(self.mesh))),
            solver_tolerance=solver_tolerance,
        )

    @abstractmethod
    def discretize(
        self, f: ca.Function, L: ca.Function, tf: Any, X: Any, U: Any, P: Any, tgrid: Any
    ) -> tuple[list[tuple[str, Any, np.ndarray]], Any]:
        """Defect blocks ``[(name, expr, tau), ...]`` (block ``"defects"`` first) and the cost
        quadrature, from the CasADi functions ``f(t, x, u, params)``, ``L(t, x, u, params)``.

        Parameters
        ----------
        f, L : casadi.Function
            ``f(t, x, u, params)`` and ``L(t, x, u, params)`` (`ProblemFunctions`).
        tf : casadi.MX
            The final time (an NLP parameter when fixed, a variable when free).
        X, U : casadi.MX
            The state and control variables, time on the last axis.
        P : casadi.MX
            The problem's parameter values (an NLP parameter).
        tgrid : casadi.MX
            The times of the state points, shape (1, n_points).

        Returns
        -------
        blocks : list of (str, casadi.MX, ndarray)
            ``(name, defects, tau)``: each defect block (block ``"defects"`` first) with the
            normalized times its columns belong to.
        quadrature : casadi.MX
            The running cost's quadrature.
        """

    @abstractmethod
    def costate_map(self, problem: OptimalControlProblem, result: DirectResult) -> _Map:
        """``(t, x, u, p)``: the solution on the map's grid with the costate from the duals.

        Convention: minimisation, ``H = L + p^T f``, ``p = dV/dx``; at a point carrying a
        path-constraint multiplier, p is the value just *after* its jump (``p+ = p- - J``,
        `DirectResult.path_impulses`), the side `crosscheck.certify` reads.

        Parameters
        ----------
        problem : OptimalControlProblem
            The transcribed problem.
        result : DirectResult
            A solution of this transcription, with its multipliers.

        Returns
        -------
        t : ndarray, shape (M,)
            The map's grid [s].
        x : ndarray, shape (n_x, M)
        u : ndarray, shape (n_u, M)
        p : ndarray, shape (n_x, M)
            The costate (minimisation, ``H = L + p^T f``, ``p = dV/dx``), after any jump.
        """


@dataclass(frozen=True)
class Trapezoidal(TranscriptionMethod):
    """Trapezoidal collocation: states and controls at the N + 1 mesh nodes.

    Defect per interval k (n_x values)::

        x_{k+1} - x_k - h/2 (f_k + f_{k+1}) = 0

    cost ``h/2 sum (L_k + L_{k+1})``. Second order. ``h = h_k`` is the interval's own length
    on a mesh with ``breakpoints`` (`mesh_nodes`).

    Parameters
    ----------
    intervals : int
        N, the number of intervals (default 100).
    breakpoints : tuple of float
        Normalized times in (0, 1) that must be mesh nodes (`mesh_nodes`; default none:
        a uniform mesh).
    density : tuple of float
        Relative node density of each piece between breakpoints (default equal).
    """

    intervals: int = 100
    breakpoints: tuple[float, ...] = ()
    density: tuple[float, ...] = ()
    name: ClassVar[str] = "trapezoidal"
    order: ClassVar[int] = 2
    costate_order: ClassVar[int] = 2
    # node controls are stationary against the mean of the two neighbouring interval
    # multipliers, not the node costate: first order (stationarity residual ratio 1.9 between
    # 50 and 100 intervals on the LQ descent)
    control_order: ClassVar[int] = 1

    def discretize(self, f: ca.Function, L: ca.Function, tf: Any, X: Any, U: Any, P: Any,
                   tgrid: Any) -> tuple[list[tuple[str, Any, np.ndarray]], Any]:  # fmt: skip
        """The method's defects and cost quadrature (see `TranscriptionMethod.discretize`).

        Parameters
        ----------
        f, L : casadi.Function
            ``f(t, x, u, params)`` and ``L(t, x, u, params)`` (`ProblemFunctions`).
        tf : casadi.MX
            The final time (an NLP parameter when fixed, a variable when free).
        X, U : casadi.MX
            The state and control variables, time on the last axis.
        P : casadi.MX
            The problem's parameter values (an NLP parameter).
        tgrid : casadi.MX
            The times of the state points, shape (1, n_points).

        Returns
        -------
        blocks : list of (str, casadi.MX, ndarray)
            ``(name, defects, tau)``: each defect block (block ``"defects"`` first) with the
            normalized times its columns belong to.
        quadrature : casadi.MX
            The running cost's quadrature.
        """
        h = _steps(tf, self.mesh)
        F = _on(f, tgrid, X, U, P)
        Lv = _on(L, tgrid, X, U, P)
        d = X[:, 1:] - X[:, :-1] - _cols(F[:, :-1] + F[:, 1:], h / 2)
        quad = ca.sum2(h / 2 * (Lv[:, :-1] + Lv[:, 1:]))
        mid = (self.state_grid[:-1] + self.state_grid[1:]) / 2
        return [("defects", d, mid)], quad

    def costate_map(self, problem: OptimalControlProblem, result: DirectResult) -> _Map:
        """Node costates from the defect multipliers (second order, like the states).

        Defects ``x_{k+1} - x_k - h/2 (f_k + f_{k+1})``, cost ``h/2 sum (L_k + L_{k+1})``.
        Stationarity of the Lagrangian in x_k couples the two intervals around node k; its
        "left" half is ``l_k = lam_k + h/2 (f_x,k^T lam_k - L_x,k)`` and ``p(t_k) = -l_k``
        (k < N), ``p(t_N) = -(lam_{N-1} - h/2 (f_x,N^T lam_{N-1} - L_x,N))``.

        Parameters
        ----------
        problem : OptimalControlProblem
            The transcribed problem.
        result : DirectResult
            A solution of this transcription, with its multipliers.

        Returns
        -------
        t : ndarray, shape (M,)
            The map's grid [s].
        x : ndarray, shape (n_x, M)
        u : ndarray, shape (n_u, M)
        p : ndarray, shape (n_x, M)
            The costate (minimisation, ``H = L + p^T f``, ``p = dV/dx``), after any jump.
        """
        return _node_costate(problem, result, 1, 0.5, 0.0)


@dataclass(frozen=True)
class HermiteSimpson(TranscriptionMethod):
    """Hermite-Simpson collocation in separated form (Betts 2010, Sec. 4.5).

    States and controls at the nodes and at the interval midpoints (2N + 1 points; the
    midpoint control is a free variable). Two defect blocks per interval::

        Simpson:  x_{k+1} - x_k - h/6 (f_k + 4 f_m + f_{k+1}) = 0
        Hermite:  x_m - (x_k + x_{k+1})/2 - h/8 (f_k - f_{k+1}) = 0

    cost by Simpson's rule ``h/6 sum (L_k + 4 L_m + L_{k+1})``. Fourth order. ``h = h_k`` is
    the interval's own length on a mesh with ``breakpoints`` (`mesh_nodes`).

    ``control`` is how the control is represented: ``"free"`` (default) a variable at every
    node and every midpoint, as in Betts 2010, Sec. 4.5; ``"linear"`` a variable at the N + 1
    nodes only, the midpoint control being ``u_m = (u_k + u_k+1) / 2`` (a continuous
    piecewise-linear control; path constraints still hold at every point).

    Parameters
    ----------
    intervals : int
        N, the number of intervals (default 100; 2N + 1 state points).
    breakpoints : tuple of float
        Normalized times in (0, 1) that must be mesh nodes (`mesh_nodes`; default none:
        a uniform mesh).
    density : tuple of float
        Relative node density of each piece between breakpoints (default equal).
    control : {"free", "linear"}
        The control representation above (default ``"free"``).

    Notes
    -----
    On a *singular* arc (H affine in u, the control fixed only through the state) the free
    midpoint controls decouple from the node ones: nothing penalises an odd-even pattern, and
    the NLP exploits the discretisation with it. On the COPS Goddard rocket at N = 100 the
    free thrust chatters between its bounds (3.5 and 0) along the singular arc and h(tf) is
    2.7e-6 *above* the exact optimum (an artefact), the same on a mesh with nodes at the
    junctions; with ``control="linear"`` the thrust is the smooth singular one and h(tf) is
    3.9e-8 below it (5.6e-7, 3.9e-8, 1.1e-8 at N = 50, 100, 200;
    tests/crosscheck/test_singular_direct.py). On the scalar LQ problem the two agree to
    rounding in their orders (cost and costate 4, controls 2, measured). A continuous control
    cannot jump at a node, so a bang-bang switch is smeared over the interval around it:
    keep ``"free"`` for bang-bang problems.

    Known limitation: on the seed ascent (bang-bang thrust and a *singular* torque channel that
    no cost term determines) IPOPT converges at 100-120 intervals but stalls from ~150 on
    (MAX_ITERATIONS, heavy inertia regularization); with the torque fixed to zero it converges
    at 200 in 22 iterations, and Radau, trapezoidal and multiple shooting are unaffected at
    200-400 intervals. Prefer Radau for fine meshes of problems with singular arcs.
    """

    intervals: int = 100
    breakpoints: tuple[float, ...] = ()
    density: tuple[float, ...] = ()
    control: str = "free"
    name: ClassVar[str] = "hermite-simpson"
    order: ClassVar[int] = 4
    costate_order: ClassVar[int] = 4
    # the node controls are stationary against a local average of the interval multipliers,
    # which matches the (fourth-order) node costate only to second order
    control_order: ClassVar[int] = 2

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_control(self.control)

    @property
    def state_grid(self) -> np.ndarray:
        m = self.mesh
        grid = np.empty(2 * m.size - 1)
        grid[0::2], grid[1::2] = m, (m[:-1] + m[1:]) / 2
        return grid

    @property
    def control_grid(self) -> np.ndarray:
        return self.mesh if self.control == "linear" else self.state_grid

    def output_controls(self, U: Any) -> Any:
        """Controls at the state points: the midpoint one is ``(u_k + u_k+1)/2`` if linear.

        Parameters
        ----------
        U : ndarray or casadi.MX
            The control variables, shape (n_u, 2N + 1) (free) or (n_u, N + 1) (linear).

        Returns
        -------
        ndarray or casadi.MX, shape (n_u, 2N + 1)
        """
        return U if self.control == "free" else _linear_hold(U, self.mesh, self.state_grid)

    def path_controls(self, U: Any) -> Any:
        """The controls at every state point (`output_controls`): path constraints hold there.

        Parameters
        ----------
        U : ndarray or casadi.MX
            The control variables.

        Returns
        -------
        ndarray or casadi.MX, shape (n_u, 2N + 1)
        """
        return self.output_controls(U)

    def discretize(self, f: ca.Function, L: ca.Function, tf: Any, X: Any, U: Any, P: Any,
                   tgrid: Any) -> tuple[list[tuple[str, Any, np.ndarray]], Any]:  # fmt: skip
        """The method's defects and cost quadrature (see `TranscriptionMethod.discretize`).

        Parameters
        ----------
        f, L : casadi.Function
            ``f(t, x, u, params)`` and ``L(t, x, u, params)`` (`ProblemFunctions`).
        tf : casadi.MX
            The final time (an NLP parameter when fixed, a variable when free).
        X, U : casadi.MX
            The state and control variables, time on the last axis.
        P : casadi.MX
            The problem's parameter values (an NLP parameter).
        tgrid : casadi.MX
            The times of the state points, shape (1, n_points).

        Returns
        -------
        blocks : list of (str, casadi.MX, ndarray)
            ``(name, defects, tau)``: each defect block (block ``"defects"`` first) with the
            normalized times its columns belong to.
        quadrature : casadi.MX
            The running cost's quadrature.
        """
        h = _steps(tf, self.mesh)
        U = self.output_controls(U)
        F = _on(f, tgrid, X, U, P)
        Lv = _on(L, tgrid, X, U, P)
        n = 2 * self.intervals + 1
        k0, km, k1 = slice(0, n - 1, 2), slice(1, n, 2), slice(2, n, 2)
        simpson = X[:, k1] - X[:, k0] - _cols(F[:, k0] + 4 * F[:, km] + F[:, k1], h / 6)
        hermite = X[:, km] - (X[:, k0] + X[:, k1]) / 2 - _cols(F[:, k0] - F[:, k1], h / 8)
        quad = ca.sum2(h / 6 * (Lv[:, k0] + 4 * Lv[:, km] + Lv[:, k1]))
        mid = self.state_grid[1::2]
        return [("defects", simpson, mid), ("defects_hermite", hermite, mid)], quad

    def costate_map(self, problem: OptimalControlProblem, result: DirectResult) -> _Map:
        """Node costates from the Simpson and Hermite multipliers (fourth order at the nodes).

        The raw ``-mu_k`` of the Simpson defect is only a second-order estimate of p at the
        midpoints (the Hermite multipliers ``eta_k`` are O(h)). With the Hermite defect
        ``= Psi - Phi/2`` in terms of the Lobatto IIIA stage and step equations, stationarity
        in x_k gives ``p(t_k) = -[mu_k + eta_k/2 + h/6 (f_x,k^T mu_k - L_x,k) + h/8 f_x,k^T
        eta_k]`` (k < N) and ``p(t_N) = -[mu_{N-1} - eta_{N-1}/2 - h/6 (f_x,N^T mu_{N-1} -
        L_x,N) + h/8 f_x,N^T eta_{N-1}]``: the order of the states, measured against
        2 S(t) x(t). Reference: W. W. Hager, "Runge-Kutta methods in optimal control and the
        transformed adjoint system", Numer. Math. 87 (2000) (Hermite-Simpson is Lobatto IIIA).

        Parameters
        ----------
        problem : OptimalControlProblem
            The transcribed problem.
        result : DirectResult
            A solution of this transcription, with its multipliers.

        Returns
        -------
        t : ndarray, shape (M,)
            The map's grid [s].
        x : ndarray, shape (n_x, M)
        u : ndarray, shape (n_u, M)
        p : ndarray, shape (n_x, M)
            The costate (minimisation, ``H = L + p^T f``, ``p = dV/dx``), after any jump.
        """
        return _node_costate(problem, result, 2, 1.0 / 6.0, 1.0 / 8.0)


def _radau_tables(degree: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """LGR points c (d,), differentiation matrix D (d, d+1), weights w (d,), extrapolation e (d,).

    ``c`` are the Legendre-Gauss-Radau points on (0, 1] (the segment end included). With
    ``tau = [0, c]`` and ``l_r`` the Lagrange basis on tau, ``D[j, r] = l_r'(c_j)``;
    ``w_j = int_0^1 lhat_j`` with ``lhat`` the basis on c alone (Radau quadrature, exact to
    degree 2d - 2); ``e_j = lhat_j(0)`` extrapolates the control polynomial to the segment start.
    """
    c = np.array(ca.collocation_points(degree, "radau"))
    tau = np.concatenate([[0.0], c])
    D = np.zeros((degree, degree + 1))
    for r in range(degree + 1):
        others = np.delete(tau, r)
        poly = np.poly1d(others, r=True) / np.prod(tau[r] - others)
        D[:, r] = poly.deriv()(c)
    w = np.zeros(degree)
    e = np.zeros(degree)
    for j in range(degree):
        others = np.delete(c, j)
        poly = np.poly1d(others, r=True) / np.prod(c[j] - others)
        integ = poly.integ()
        w[j] = integ(1.0) - integ(0.0)
        e[j] = poly(0.0)
    return c, D, w, e


@dataclass(frozen=True)
class Radau(TranscriptionMethod):
    """Legendre-Gauss-Radau collocation on N segments of ``degree`` d points each.

    On segment k (normalized length 1/N) the state is the degree-d polynomial through the
    segment start and the d LGR points c_j in (0, 1]; the control lives at the c_j only.
    Defects at every collocation point (n_x values each)::

        sum_r D[j, r] x_{k, r} - h f(t_{k,j}, x_{k,j}, u_{k,j}) = 0,   j = 1..d

    cost ``h sum_k sum_j w_j L_{k,j}``. The cost converges at order 2d - 1 (Radau IIA
    superconvergence at the mesh points). Path constraints and control bounds hold at the
    collocation points (x(0) is fixed, u(0) is not a variable: the trajectory reports the
    first segment's control polynomial extrapolated to t = 0, clipped to the box). On a mesh
    with ``breakpoints`` (`mesh_nodes`) segment k has its own length ``h = h_k``.

    ``control``: ``"free"`` (default) a control variable at every collocation point;
    ``"linear"`` variables at the N + 1 mesh nodes (u(0) included), interpolated linearly at
    the collocation points (a continuous piecewise-linear control). The linear control is
    O(h^2) from a smooth optimal one and the cost is stationary in it, so it caps the cost
    order at 4 and the control order at 2 (`order`, `control_order`; measured on the scalar
    LQ problem: cost 4.0 for d = 3, costate 3). Use it on singular arcs: there the free
    controls of a segment are fixed by nothing but the state, and on the COPS Goddard rocket
    at N = 100 they chatter between the thrust bounds with h(tf) 6.0e-6 above the exact
    optimum; linear: 3.6e-8 below it (5.5e-7, 3.6e-8, 1.1e-8 at N = 50, 100, 200). A
    continuous control smears a bang-bang switch over a segment: keep ``"free"`` there.

    Parameters
    ----------
    intervals : int
        N, the number of segments (default 20).
    degree : int
        d, the LGR points per segment (default 3).
    breakpoints : tuple of float
        Normalized times in (0, 1) that must be mesh nodes (`mesh_nodes`; default none:
        a uniform mesh).
    density : tuple of float
        Relative node density of each piece between breakpoints (default equal).
    control : {"free", "linear"}
        The control representation above (default ``"free"``).
    """

    intervals: int = 20
    degree: int = 3
    breakpoints: tuple[float, ...] = ()
    density: tuple[float, ...] = ()
    control: str = "free"
    name: ClassVar[str] = "radau"

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "degree", _check_int("degree", self.degree, 1, 12))
        _check_control(self.control)

    @property
    def order(self) -> int:  # type: ignore[override]
        # a piecewise-linear control is O(h^2) from the optimal one, and the cost is
        # stationary in the control: O(h^4) caps the cost (measured on the scalar LQ: 4.0
        # for d = 3, 3.0 for d = 2; tests/guidance/direct/test_convergence.py)
        return 2 * self.degree - 1 if self.control == "free" else min(2 * self.degree - 1, 4)

    @property
    def costate_order(self) -> int:  # type: ignore[override]
        return self.degree

    @property
    def control_order(self) -> int:  # type: ignore[override]
        return self.degree if self.control == "free" else min(self.degree, 2)

    def _tables(self):
        return _radau_tables(self.degree)

    def _defect_weights(self) -> np.ndarray:
        return np.tile(self._tables()[2], self.intervals)

    @property
    def state_grid(self) -> np.ndarray:
        c = self._tables()[0]
        m = self.mesh
        return np.concatenate([[0.0], (m[:-1, None] + np.diff(m)[:, None] * c[None, :]).ravel()])

    @property
    def control_grid(self) -> np.ndarray:
        return self.mesh if self.control == "linear" else self.state_grid[1:]

    @property
    def path_points(self) -> tuple[np.ndarray, np.ndarray]:
        m = self.intervals * self.degree
        # free: U holds the collocation points' controls; linear: `path_controls` gives
        # every state point's, t = 0 first
        first = 1 if self.control == "linear" else 0
        return np.arange(1, m + 1), np.arange(first, first + m)

    def output_controls(self, U: Any) -> Any:
        """Controls at the state points; at t = 0 the first segment's polynomial is extrapolated
        (``control="free"``), or the node values interpolated linearly (``"linear"``).

        Parameters
        ----------
        U : ndarray or casadi.MX
            The control variables, shape (n_u, N d) (free) or (n_u, N + 1) (linear).

        Returns
        -------
        ndarray or casadi.MX, shape (n_u, N d + 1)
        """
        if self.control == "linear":
            return _linear_hold(U, self.mesh, self.state_grid)
        e = self._tables()[3]
        u0 = U[:, : self.degree] @ e
        return np.column_stack([u0, U])

    def path_controls(self, U: Any) -> Any:
        """The controls at the collocation points (interpolated there when ``"linear"``).

        Parameters
        ----------
        U : ndarray or casadi.MX
            The control variables.

        Returns
        -------
        ndarray or casadi.MX
            ``U`` itself for ``control="free"``; for ``"linear"`` the interpolated controls
            at every state point.
        """
        return self.output_controls(U) if self.control == "linear" else U

    def discretize(self, f: ca.Function, L: ca.Function, tf: Any, X: Any, U: Any, P: Any,
                   tgrid: Any) -> tuple[list[tuple[str, Any, np.ndarray]], Any]:  # fmt: skip
        """The method's defects and cost quadrature (see `TranscriptionMethod.discretize`).

        Parameters
        ----------
        f, L : casadi.Function
            ``f(t, x, u, params)`` and ``L(t, x, u, params)`` (`ProblemFunctions`).
        tf : casadi.MX
            The final time (an NLP parameter when fixed, a variable when free).
        X, U : casadi.MX
            The state and control variables, time on the last axis.
        P : casadi.MX
            The problem's parameter values (an NLP parameter).
        tgrid : casadi.MX
            The times of the state points, shape (1, n_points).

        Returns
        -------
        blocks : list of (str, casadi.MX, ndarray)
            ``(name, defects, tau)``: each defect block (block ``"defects"`` first) with the
            normalized times its columns belong to.
        quadrature : casadi.MX
            The running cost's quadrature.
        """
        N, d = self.intervals, self.degree
        _, D, w, _ = self._tables()
        dm = np.diff(self.mesh)
        Xc = X[:, 1:]
        if self.control == "linear":  # the collocation points' controls from the node values
            U = _linear_hold(U, self.mesh, self.state_grid[1:])
        F = _on(f, tgrid[:, 1:], Xc, U, P)
        Lv = _on(L, tgrid[:, 1:], Xc, U, P)
        blocks = []
        for k in range(N):
            seg = X[:, k * d : k * d + d + 1]
            blocks.append(ca.mtimes(seg, ca.DM(D.T)) - tf * dm[k] * F[:, k * d : (k + 1) * d])
        defects = ca.horzcat(*blocks)
        quad = tf * ca.mtimes(Lv, ca.DM(np.repeat(dm, d) * np.tile(w, N)))
        return [("defects", defects, self.state_grid[1:])], quad

    def costate_map(self, problem: OptimalControlProblem, result: DirectResult) -> _Map:
        """Costates at t0 and the collocation points (order = degree there, measured).

        Defect j of segment k is ``sum_r D[j, r] x_{k,r} - h f_{k,j}``; stationarity in
        ``x_{k,j}`` makes ``-lam_{k,j} / (h w_j)`` the costate at ``t_{k,j}`` (w_j the LGR
        weights on the unit segment; `guidance.direct` returns the multipliers per unit
        normalized time, so the map reads ``-lam / w_j``); ``p(0) = -lam_initial``. A path
        multiplier at a collocation point enters that point's stationarity with the defect
        multiplier of the same point, so ``-lam / w_j`` there is the value *before* the
        point's jump; the map returns the value after it (``p+ = p- - J``).

        Parameters
        ----------
        problem : OptimalControlProblem
            The transcribed problem.
        result : DirectResult
            A solution of this transcription, with its multipliers.

        Returns
        -------
        t : ndarray, shape (M,)
            The map's grid [s].
        x : ndarray, shape (n_x, M)
        u : ndarray, shape (n_u, M)
        p : ndarray, shape (n_x, M)
            The costate (minimisation, ``H = L + p^T f``, ``p = dV/dx``), after any jump.
        """
        tr, mult = _trajectory(result), result.multipliers
        block = mult["defects"]
        t_c = block.t
        if tr.t.size != t_c.size + 1 or not np.allclose(tr.t[1:], t_c):
            raise ProblemDefinitionError("result.trajectory", "t0 plus the Radau points", tr.t.size)
        p_c = -block.values / self._defect_weights()[None, :]
        P = np.column_stack([-mult["initial"].values[:, 0], p_c])
        return tr.t, tr.x, tr.u, _after_impulses(result, tr.t, P)


@dataclass(frozen=True)
class DirectMultipleShooting(TranscriptionMethod):
    """Direct multiple shooting with RK4 and ``substeps`` steps per interval.

    States at the N + 1 nodes; the control is piecewise linear between its node values (so
    the control parametrization does not cap the order at 1 or 2). The running cost is
    integrated with the state as ``dq/dt = L``. Continuity defect per interval::

        x_{k+1} - Phi_h(t_k, x_k; u_k, u_{k+1}) = 0

    with ``Phi_h`` the RK4 flow over h = tf/N (the interval's own length on a mesh with
    ``breakpoints``, `mesh_nodes`). Fourth order.

    Parameters
    ----------
    intervals : int
        N, the number of shooting intervals (default 50).
    substeps : int
        RK4 steps per interval (default 2).
    breakpoints : tuple of float
        Normalized times in (0, 1) that must be mesh nodes (`mesh_nodes`; default none:
        a uniform mesh).
    density : tuple of float
        Relative node density of each piece between breakpoints (default equal).
    """

    intervals: int = 50
    substeps: int = 2
    breakpoints: tuple[float, ...] = ()
    density: tuple[float, ...] = ()
    name: ClassVar[str] = "multiple-shooting"
    order: ClassVar[int] = 4
    costate_order: ClassVar[int] = 4
    # a node control shapes the two intervals around it (linear hold), symmetrically: second
    # order (stationarity residual ratio 3.9 between 50 and 100 intervals, LQ descent)
    control_order: ClassVar[int] = 2

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "substeps", _check_int("substeps", self.substeps, 1))

    def _step_function(self, f, L):
        n_x, n_u, n_p = f.size1_in(1), f.size1_in(2), f.size1_in(3)
        t0, h = ca.SX.sym("t0"), ca.SX.sym("h")
        x0 = ca.SX.sym("x0", n_x)
        ua, ub = ca.SX.sym("ua", n_u), ca.SX.sym("ub", n_u)
        p = ca.SX.sym("p", n_p)
        M = self.substeps
        dt = h / M

        def rhs(s, x):  # s: time since t0
            u = ua + (ub - ua) * (s / h)
            return f(t0 + s, x, u, p), L(t0 + s, x, u, p)

        x, q = x0, 0
        for i in range(M):
            s = i * dt
            k1, l1 = rhs(s, x)
            k2, l2 = rhs(s + dt / 2, x + dt / 2 * k1)
            k3, l3 = rhs(s + dt / 2, x + dt / 2 * k2)
            k4, l4 = rhs(s + dt, x + dt * k3)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            q = q + dt / 6 * (l1 + 2 * l2 + 2 * l3 + l4)
        return ca.Function("rk4", [t0, h, x0, ua, ub, p], [x, q])

    def discretize(self, f: ca.Function, L: ca.Function, tf: Any, X: Any, U: Any, P: Any,
                   tgrid: Any) -> tuple[list[tuple[str, Any, np.ndarray]], Any]:  # fmt: skip
        """The method's defects and cost quadrature (see `TranscriptionMethod.discretize`).

        Parameters
        ----------
        f, L : casadi.Function
            ``f(t, x, u, params)`` and ``L(t, x, u, params)`` (`ProblemFunctions`).
        tf : casadi.MX
            The final time (an NLP parameter when fixed, a variable when free).
        X, U : casadi.MX
            The state and control variables, time on the last axis.
        P : casadi.MX
            The problem's parameter values (an NLP parameter).
        tgrid : casadi.MX
            The times of the state points, shape (1, n_points).

        Returns
        -------
        blocks : list of (str, casadi.MX, ndarray)
            ``(name, defects, tau)``: each defect block (block ``"defects"`` first) with the
            normalized times its columns belong to.
        quadrature : casadi.MX
            The running cost's quadrature.
        """
        N = self.intervals
        h = _steps(tf, self.mesh)
        step = self._step_function(f, L).map(N)
        Xn, Q = step(tgrid[:, :-1], h, X[:, :-1], U[:, :-1], U[:, 1:], P)
        return [("defects", X[:, 1:] - Xn, self.state_grid[1:])], ca.sum2(Q)

    def costate_map(self, problem: OptimalControlProblem, result: DirectResult) -> _Map:
        """Node costates: ``p(t_{k+1}) = -lam_k``, ``p(0) = -lam_initial`` (order 4, RK4).

        The multiplier of the continuity defect ``x_{k+1} - Phi_h(x_k, u_k)`` is the costate
        at the interval's end node, just *before* a path multiplier at that node adds its
        jump; the map returns the value after it (``p+ = p- - J``).

        Parameters
        ----------
        problem : OptimalControlProblem
            The transcribed problem.
        result : DirectResult
            A solution of this transcription, with its multipliers.

        Returns
        -------
        t : ndarray, shape (M,)
            The map's grid [s].
        x : ndarray, shape (n_x, M)
        u : ndarray, shape (n_u, M)
        p : ndarray, shape (n_x, M)
            The costate (minimisation, ``H = L + p^T f``, ``p = dV/dx``), after any jump.
        """
        tr, mult = _trajectory(result), result.multipliers
        P = np.column_stack([-mult["initial"].values[:, 0], -mult["defects"].values])
        return tr.t, tr.x, tr.u, _after_impulses(result, tr.t, P)
