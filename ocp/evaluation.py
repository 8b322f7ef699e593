"""Evaluating a problem's functions along a `Trajectory` (vectorised over the grid).

Quadrature is the composite trapezoid rule on the trajectory's own grid, so a cost computed
here is second-order accurate in the grid spacing; methods that need more report their own.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ocp.problem import OptimalControlProblem
from ocp.trajectory import Trajectory

__all__ = ["on_grid", "integrate", "trajectory_cost", "path_violation", "NumericFunction"]


def on_grid(fun: ca.Function, traj: Trajectory, problem: OptimalControlProblem) -> np.ndarray:
    """Evaluate ``fun(t, x, u, p)`` (or ``fun(t, x, p)``) at every grid point: shape (rows, N)."""
    n = traj.t.size
    mapped = fun.map(n)
    pv = np.repeat(problem.parameter_values.reshape(-1, 1), n, axis=1)
    if fun.n_in() == 4:
        out = mapped(traj.t[None, :], traj.x, traj.u, pv)
    else:
        out = mapped(traj.t[None, :], traj.x, pv)
    return np.array(out)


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


class NumericFunction:
    """Low-overhead numeric evaluation of a CasADi Function on numpy arrays.

    A plain ``fun(*args)`` call converts to and from ``DM`` and costs ~60 us; evaluating
    through CasADi's preallocated buffer costs ~4 us, which matters in the right-hand side of
    an adaptive integrator called thousands of times. Inputs are dense; each output comes
    back as a dense array of the output's shape (structural zeros filled in).

    Not re-entrant: one instance per thread.
    """

    def __init__(self, fun: ca.Function) -> None:
        self.fun = fun
        self._buffer, self._trigger = fun.buffer()
        self._args = [np.zeros(fun.nnz_in(i)) for i in range(fun.n_in())]
        self._res = [np.zeros(fun.nnz_out(i)) for i in range(fun.n_out())]
        for i, a in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self._res):
            self._buffer.set_res(i, memoryview(r))
        self._dense = []
        for i in range(fun.n_out()):
            sp = fun.sparsity_out(i)
            rows, cols = sp.get_triplet()
            self._dense.append((sp.shape, np.asarray(rows, int), np.asarray(cols, int)))
        for i in range(fun.n_in()):
            if fun.nnz_in(i) != fun.numel_in(i):
                raise ValueError(
                    f"input {i} of {fun.name()} is sparse; NumericFunction needs dense"
                )

    def __call__(self, *args) -> list[np.ndarray]:
        for dst, src in zip(self._args, args):
            dst[:] = np.ravel(src, order="F")
        self._trigger()
        out = []
        for r, (shape, rows, cols) in zip(self._res, self._dense):
            full = np.zeros(shape)
            full[rows, cols] = r
            out.append(full)
        return out
