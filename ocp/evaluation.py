"""Evaluating a problem's functions along a `Trajectory` (vectorised over the grid).

Quadrature is the composite trapezoid rule on the trajectory's own grid, so a cost computed
here is second-order accurate in the grid spacing; methods that need more report their own.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ocp.problem import OptimalControlProblem
from ocp.trajectory import Trajectory

__all__ = ["on_grid", "integrate", "trajectory_cost", "path_violation"]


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
