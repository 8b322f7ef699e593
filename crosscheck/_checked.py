"""Checked access to the optional parts of a trajectory and a problem.

`Trajectory.costate` is optional (a direct solution has none until its multipliers are
mapped), and `OptimalControlProblem`'s ``control_lower``, ``control_upper`` and
``path_constraints`` are typed optional although validation fills them in. The checks below
turn a missing costate into the `ProblemDefinitionError` naming the argument, and state the
problem's invariants once.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ocp.accuracy import Accuracy
from ocp.errors import ProblemDefinitionError
from ocp.problem import OptimalControlProblem
from ocp.trajectory import Trajectory

__all__ = ["control_bounds", "costate_of", "path_constraints_of", "path_count", "solved"]


def costate_of(trajectory: Trajectory, name: str = "trajectory") -> np.ndarray:
    """``trajectory.costate`` (n_x, N); `ProblemDefinitionError` naming ``name`` if absent."""
    if trajectory.costate is None:
        raise ProblemDefinitionError(f"{name}.costate", "a costate, shape (n_x, N)", None)
    return trajectory.costate


def control_bounds(problem: OptimalControlProblem) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) control bounds, shape (n_u,), infinite where a side is unbounded."""
    lo, hi = problem.control_lower, problem.control_upper
    # OptimalControlProblem.__post_init__ replaces None by -inf / +inf arrays
    assert lo is not None and hi is not None
    return lo, hi


def path_constraints_of(problem: OptimalControlProblem) -> Any:
    """The path constraints ``g(x, u) <= 0``, a CasADi expression of shape (n_g, 1)."""
    g = problem.path_constraints
    # __post_init__ replaces None by a (0, 1) expression
    assert g is not None
    return g


def path_count(problem: OptimalControlProblem) -> int:
    """n_g, the number of path constraints ``g(x, u) <= 0`` (0 when there are none)."""
    return int(path_constraints_of(problem).shape[0])


def solved(result: Any, name: str = "result") -> tuple[Trajectory, Accuracy]:
    """(trajectory, accuracy) of a solver result; `ProblemDefinitionError` naming ``name`` if
    it has none (a failed solve handed where a solution is needed)."""
    trajectory, accuracy = result.trajectory, result.accuracy
    if trajectory is None or accuracy is None:
        status = getattr(getattr(result, "status", None), "name", None)
        raise ProblemDefinitionError(name, "a solved result (trajectory and accuracy)", status)
    return trajectory, accuracy
