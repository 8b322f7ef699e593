"""Evaluating a problem's functions along a `Trajectory` (vectorised over the grid).

Quadrature is the composite trapezoid rule on the trajectory's own grid, so a cost computed
here is second-order accurate in the grid spacing; methods that need more report their own.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from ocp.problem import OptimalControlProblem
from ocp.trajectory import Trajectory

__all__ = [
    "on_grid",
    "evaluate_on_grid",
    "GridFunction",
    "integrate",
    "trajectory_cost",
    "path_violation",
    "path_impulses_on_grid",
    "NumericFunction",
]


class GridFunction:
    """A CasADi Function evaluated column-wise over a grid, one vectorised call per grid.

    The mapped Function (`casadi.Function.map`, serial) is built once per grid size and kept,
    so a solver that evaluates the same Function on meshes of a few sizes (solve_bvp's) pays
    for the map only once per size.

    Parameters
    ----------
    fun : casadi.Function
        Each input a column (rows, 1); the grid runs along a new second axis.

    Notes
    -----
    ``__call__(*args)`` takes, per input, a (rows, N) array (one column per grid point), a
    1-D array of N values for a one-row input, or a constant of the input's size (passed as
    one column, which CasADi's map broadcasts). N is read from the first argument. It returns
    one dense (rows_out, N) array per output.
    """

    def __init__(self, fun: ca.Function) -> None:
        self.fun = fun
        self._rows = [fun.size1_in(k) for k in range(fun.n_in())]
        self._maps: dict[int, ca.Function] = {}

    def mapped(self, n: int) -> ca.Function:
        """The Function mapped over ``n`` columns (built on first use, then kept)."""
        out = self._maps.get(n)
        if out is None:
            out = self._maps[n] = self.fun.map(n, "serial")
        return out

    def __call__(self, *args) -> list[np.ndarray]:
        first = np.asarray(args[0])
        n = first.shape[-1] if first.ndim == 2 else (first.size if first.ndim == 1 else 1)
        cols = [self._column(k, a, n) for k, a in enumerate(args)]
        out = self.mapped(n)(*cols)
        out = out if isinstance(out, (list, tuple)) else [out]
        return [o.full() for o in out]

    def _column(self, k: int, a, n: int) -> np.ndarray:
        arr = np.asarray(a, dtype=float)
        rows = self._rows[k]
        if arr.ndim == 2 and arr.shape == (rows, n):
            return np.asfortranarray(arr)  # CasADi's own (column-major) layout: no reshuffle
        if arr.ndim == 1 and rows == 1 and arr.size == n:
            return arr[None, :]
        return arr.reshape(rows, 1)


def evaluate_on_grid(fun: ca.Function, *args) -> list[np.ndarray]:
    """Evaluate a CasADi Function column-wise over a grid in one vectorised call.

    Parameters
    ----------
    fun : casadi.Function
    *args : array_like
        Per input of ``fun``: a (rows, N) array (one column per grid point), a 1-D array of
        N values for a one-row input, or a constant (broadcast). N is read from the first.

    Returns
    -------
    list of ndarray
        One (rows_out, N) array per output of ``fun``.

    See Also
    --------
    GridFunction : the same evaluation with the mapped Function kept for repeated calls.
    """
    return GridFunction(fun)(*args)


def on_grid(fun: ca.Function, traj: Trajectory, problem: OptimalControlProblem) -> np.ndarray:
    """Evaluate ``fun(t, x, u, params)`` (or ``fun(t, x, p)``) at every grid point: shape (rows, N).

    Parameters
    ----------
    fun : casadi.Function
        A function of the problem's ``(t, x, u, p)`` or ``(t, x, p)``, e.g. ``problem.functions.L``.
    traj : Trajectory
    problem : OptimalControlProblem
        Supplies the parameter values ``p``.

    Returns
    -------
    ndarray, shape (rows, N)
        The first output of ``fun`` at each of the N grid points.
    """
    pv = problem.parameter_values
    if fun.n_in() == 4:
        return evaluate_on_grid(fun, traj.t, traj.x, traj.u, pv)[0]
    return evaluate_on_grid(fun, traj.t, traj.x, pv)[0]


def integrate(t: np.ndarray, values: np.ndarray) -> float:
    """Trapezoid rule of ``values`` (N,) over ``t`` (N,)."""
    return float(np.trapezoid(np.asarray(values, float).ravel(), np.asarray(t, float)))


def trajectory_cost(problem: OptimalControlProblem, traj: Trajectory) -> float:
    """``phi(tf, x(tf)) + integral L dt`` along ``traj`` (trapezoid on its grid)."""
    fun = problem.functions
    running = integrate(traj.t, on_grid(fun.L, traj, problem)[0])
    terminal = float(fun.phi(traj.tf, traj.x[:, -1], problem.parameter_values))
    return running + terminal


def path_violation(problem: OptimalControlProblem, traj: Trajectory) -> np.ndarray:
    """Largest value of each path constraint g <= 0 along ``traj`` (positive = violated)."""
    if problem.path_constraints.shape[0] == 0:
        return np.zeros(0)
    return on_grid(problem.functions.g, traj, problem).max(axis=1)


def path_impulses_on_grid(problem: OptimalControlProblem, traj: Trajectory,
                          multipliers: np.ndarray, points=None) -> np.ndarray:  # fmt: skip
    """The costate impulses ``J_k = (dg/dx)(t_k)^T y_k`` of path-constraint multipliers.

    A multiplier ``y_k`` (n_g,) adjoined at point k adds ``(dg/dx)_k^T y_k`` to the
    stationarity in x_k, so the discrete costate jumps there by ``-J_k`` (the direct
    adjoining of a state constraint): the form shared by the direct transcriptions'
    `guidance.direct.DirectResult.path_impulses` and SCP's `crosscheck.scp_impulses`.

    Parameters
    ----------
    problem : OptimalControlProblem
    traj : Trajectory
        The solution; ``dg/dx`` (CasADi AD) is evaluated at its points.
    multipliers : ndarray, shape (n_g, K)
        One column per point of ``points``.
    points : array_like of int, shape (K,), optional
        Indices into ``traj.t`` (default: every point, K = N).

    Returns
    -------
    ndarray, shape (n_x, K)
    """
    x = problem.state
    gx_T = ca.Function("gx_T", [problem.time, x, problem.control, problem.parameters],
                       [ca.jacobian(problem.path_constraints, x).T])  # fmt: skip
    # (n_x, N n_g): point k's (n_x, n_g) block in columns k n_g .. (k + 1) n_g
    G = on_grid(gx_T, traj, problem).reshape(problem.n_x, traj.t.size, -1)
    if points is not None:
        G = G[:, np.asarray(points), :]
    return np.einsum("ikj,jk->ik", G, multipliers)


class NumericFunction:
    """Low-overhead numeric evaluation of a CasADi Function on numpy arrays.

    A plain ``fun(*args)`` call converts to and from ``DM`` and costs ~60 us; evaluating
    through CasADi's preallocated buffer costs ~2-4 us, which matters in the right-hand side
    of an adaptive integrator called thousands of times. The outputs are densified once,
    symbolically (an SX Function stays SX), so the buffer already holds each output's dense
    column-major layout and no structural zero is scattered per call.

    Parameters
    ----------
    fun : casadi.Function
        Dense inputs (a sparse input raises ValueError: the buffer is written densely).

    Notes
    -----
    Not re-entrant: one instance per thread.
    """

    def __init__(self, fun: ca.Function) -> None:
        for i in range(fun.n_in()):
            if fun.nnz_in(i) != fun.numel_in(i):
                raise ValueError(
                    f"input {i} of {fun.name()} is sparse; NumericFunction needs dense"
                )
        ins = fun.sx_in() if fun.is_a("SXFunction") else fun.mx_in()
        dense = ca.Function(fun.name() + "_dense", ins, [ca.densify(o) for o in fun.call(ins)])
        self.fun = fun
        self._buffer, self._trigger = dense.buffer()
        self._args = [np.zeros(dense.nnz_in(i)) for i in range(dense.n_in())]
        self._res = [np.zeros(dense.nnz_out(i)) for i in range(dense.n_out())]
        self._shapes = [dense.size_out(i) for i in range(dense.n_out())]
        for i, a in enumerate(self._args):
            self._buffer.set_arg(i, a.data)  # the array's own buffer: no copy
        for i, r in enumerate(self._res):
            self._buffer.set_res(i, r.data)

    def __call__(self, *args) -> list[np.ndarray]:
        """Every output as a fresh dense array of its shape (rows, cols)."""
        self._evaluate(args)
        return [r.reshape(shape, order="F").copy() for r, shape in zip(self._res, self._shapes)]

    def column(self, *args) -> np.ndarray:
        """The first output as a fresh flat array (rows * cols,): a vector field's value."""
        self._evaluate(args)
        return self._res[0].copy()

    def bind(self, *fixed) -> Callable[[float, np.ndarray], np.ndarray]:
        """A fast ``g(t, y)`` -> first output (flat) for a Function of ``(t, y, *fixed)``.

        The fixed arguments are written on each call (the buffers are shared by every bound
        function of this object), without the per-argument dispatch of `__call__`.
        """
        a_t, a_y = self._args[0], self._args[1]
        out, trigger = self._res[0], self._trigger
        rest = list(zip(self._args[2:], [np.ravel(np.asarray(a, float), order="F") for a in fixed]))

        def g(t: float, y: np.ndarray) -> np.ndarray:
            a_t[0] = t
            a_y[:] = y
            for buf, a in rest:
                buf[:] = a
            trigger()
            return out.copy()

        return g

    def _evaluate(self, args) -> None:
        for dst, src in zip(self._args, args):
            dst[:] = np.ravel(src, order="F") if np.ndim(src) else src
        self._trigger()
